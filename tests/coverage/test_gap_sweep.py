"""The gap sweep's bounding-box test (a path is skipped without measuring when its box lies
beyond the limit from the gap's)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from btheta_daemon.coverage.gap_sweep import _box, _box_gap


@settings(max_examples=50, deadline=None)
@given(st.integers(min_value=0, max_value=2**32 - 1))
def test_no_two_points_lie_nearer_than_their_boxes_gap(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a = rng.uniform(-2.0, 2.0, (int(rng.integers(1, 20)), 2))
    b = rng.uniform(-2.0, 2.0, (int(rng.integers(1, 20)), 2)) + rng.uniform(-3.0, 3.0, 2)
    gap = _box_gap(_box(a), _box(b))
    assert gap >= 0.0
    nearest = float(np.min(np.hypot(a[:, None, 0] - b[None, :, 0],
                                    a[:, None, 1] - b[None, :, 1])))
    assert nearest >= gap
    # A box gap is a gap along x or y between a point of each set.
    assert gap == 0.0 or any(math_gap == gap for math_gap in (
        float(a[:, 0].min() - b[:, 0].max()), float(b[:, 0].min() - a[:, 0].max()),
        float(a[:, 1].min() - b[:, 1].max()), float(b[:, 1].min() - a[:, 1].max())))
