"""When a boundary follow has come round (boundary_loop.LoopWatch)."""

from __future__ import annotations

import itertools
import math

from btheta_daemon.coverage.boundary_loop import LoopWatch

R = 0.17


def _drive(watch: LoopWatch, points: list[tuple[float, float]]) -> int | None:
    """Feed the drives through points; the index of the first that closes the loop."""
    travelled = 0.0
    for k, here in enumerate(points):
        before = watch.path[-1]
        travelled += math.dist(before, here)
        watch.path.append(here)
        if watch.closed(before, here, travelled):
            return k
    return None


def _line(a: tuple[float, float], b: tuple[float, float], step: float = 0.02
          ) -> list[tuple[float, float]]:
    n = max(1, round(math.dist(a, b) / step))
    return [(a[0] + (b[0] - a[0]) * i / n, a[1] + (b[1] - a[1]) * i / n)
            for i in range(1, n + 1)]


def test_a_square_loop_closes_at_its_switch_point() -> None:
    corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.0, 0.0), (0.5, 0.0)]
    path = [p for a, b in itertools.pairwise(corners) for p in _line(a, b)]
    watch = LoopWatch((0.0, 0.0), R, [(0.0, 0.0)])
    closed = _drive(watch, path)
    assert closed is not None and watch.cycle_start == 0
    # It closed on passing the switch point again, not before.
    assert math.dist(path[closed], (0.0, 0.0)) <= 0.5 * R + 0.02


def test_retracing_an_earlier_stretch_closes_on_it() -> None:
    # A tail from the switch point, then a loop that comes back onto the tail's end and
    # drives along it the same way.
    tail = _line((0.0, 0.0), (1.0, 0.0))
    loop = _line((1.0, 0.0), (2.0, 0.0)) + _line((2.0, 0.0), (2.0, 1.0)) + \
        _line((2.0, 1.0), (0.6, 1.0)) + _line((0.6, 1.0), (0.6, 0.3)) + \
        _line((0.6, 0.3), (0.9, 0.004)) + _line((0.9, 0.004), (1.5, 0.004))
    watch = LoopWatch((0.0, 0.0), R, [(0.0, 0.0)])
    closed = _drive(watch, tail + loop)
    assert closed is not None and watch.cycle_start > 0
    x, y = watch.path[watch.cycle_start]
    assert 0.75 <= x <= 1.3 and abs(y) < 1e-9


def test_passing_an_earlier_point_across_a_pinch_does_not_close() -> None:
    # An earlier visit came down to a pinch from the north and went back north; later the
    # robot comes up to the pinch from the south, 4 cm short of the earlier path's end.
    north = _line((0.0, 0.0), (0.0, -1.0)) + _line((0.0, -1.0), (0.0, -1.9)) + \
        _line((0.0, -1.9), (0.001, -1.0))
    around = _line((0.001, -1.0), (3.0, -1.0)) + _line((3.0, -1.0), (3.0, -4.0)) + \
        _line((3.0, -4.0), (0.0, -4.0)) + _line((0.0, -4.0), (0.0, -1.94))
    watch = LoopWatch((0.0, 0.0), R, [(0.0, 0.0)])
    assert _drive(watch, north + around) is None
