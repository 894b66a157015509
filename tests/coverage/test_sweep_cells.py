"""The even-odd polygon test behind the obstacle side of a closed loop (sweep_cells.py)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from hypothesis import given, settings
from hypothesis import strategies as st

from btheta_daemon.coverage.sweep_cells import points_in_polygon


def _plain_inside(px: np.ndarray, py: np.ndarray, poly: np.ndarray) -> npt.NDArray[np.bool_]:
    """Every point against every edge (the ray towards +x crosses it)."""
    x, y = px.ravel()[None, :], py.ravel()[None, :]
    xa, ya = poly[:, 0], poly[:, 1]
    xb, yb = np.roll(xa, -1), np.roll(ya, -1)
    keep = ya != yb
    x0, y0, x1, y1 = (v[keep][:, None] for v in (xa, ya, xb, yb))
    crosses = (y < y0) != (y < y1)
    xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    inside: npt.NDArray[np.bool_] = (np.count_nonzero(crosses & (x < xc), axis=0) % 2 == 1
                                     ).reshape(px.shape)
    return inside


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=0, max_value=2**32 - 1), st.integers(min_value=3, max_value=200),
       st.sampled_from(["star", "snapped", "tangled"]), st.sampled_from([0.34, 0.034]))
def test_the_scanline_test_is_the_edge_by_edge_test(seed: int, n: int, shape: str,
                                                     cell: float) -> None:
    """On a lattice of cell centres (as mark_obstacle_cells asks) and at loose points,
    vertices on the lattice included (a ray through a vertex)."""
    rng = np.random.default_rng(seed)
    angle = np.sort(rng.uniform(0.0, 2 * np.pi, n))
    radius = rng.uniform(0.5, 3.0, n)
    poly = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
    if shape == "snapped":
        poly = np.round(poly / cell) * cell
    elif shape == "tangled":
        poly = rng.uniform(-3.0, 3.0, (n, 2))
    ii, jj = np.meshgrid(np.arange(-12, 13), np.arange(-11, 14))
    px, py = 0.1 * (seed % 3) + ii * cell, jj * cell
    assert (points_in_polygon(px, py, poly) == _plain_inside(px, py, poly)).all()
    loose = np.vstack([rng.uniform(-3.0, 3.0, (40, 2)), poly[:5]])
    assert (points_in_polygon(loose[:, 0], loose[:, 1], poly)
            == _plain_inside(loose[:, 0], loose[:, 1], poly)).all()
