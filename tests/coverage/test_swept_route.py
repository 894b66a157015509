"""Shortcuts over swept floor onto a way in along a followed boundary (swept_route.py)."""

from __future__ import annotations

import math
from itertools import pairwise

from btheta_daemon.coverage.swept import SweptMap
from btheta_daemon.coverage.swept_route import reach, shortcut, strict_mask, way_back

D = 0.34
R = D / 2


def _length(start: tuple[float, float], route: list[tuple[float, float]]) -> float:
    return sum(math.dist(a, b) for a, b in pairwise([start, *route]))


def _open_floor(swept: SweptMap, width: float, height: float) -> None:
    """Lanes half a diameter apart over [0, width] x [0, height]: all of it swept."""
    y = 0.0
    while y <= height:
        swept.sweep(0.0, y, width, y)
        y += D / 2


def _detour() -> list[tuple[float, float]]:
    """A way round three sides of the open floor to a point beside the start."""
    return [(0.0, 0.0), (0.0, 2.0), (2.0, 2.0), (2.0, 0.3)]


def test_the_way_in_is_joined_over_swept_floor_and_stays_on_it() -> None:
    swept = SweptMap(D)
    _open_floor(swept, 2.0, 2.0)
    mask = strict_mask(swept, R)
    start = (1.0, 1.0)
    route = _detour()
    length, way = shortcut(reach(swept, mask, start), start, route)
    assert length < _length(start, route) - 2.0
    assert way[-1] == route[-1]
    assert math.isclose(length, _length(start, way), rel_tol=0.05)
    # Every point of the new way before the join lies where the disc fits in swept floor.
    joined = next(k for k, p in enumerate(way) if p in route)
    for x, y in way[:joined]:
        row, col = swept.index(x, y)
        assert mask[row, col]


def test_without_swept_floor_the_route_is_kept() -> None:
    swept = SweptMap(D)
    swept.sweep(0.0, 0.0, 0.0, 2.0)
    mask = strict_mask(swept, R)
    start = (1.0, 1.0)
    route = _detour()
    length, way = shortcut(reach(swept, mask, start), start, route)
    assert way == route
    assert math.isclose(length, _length(start, route))


def test_the_way_back_from_a_wall_contact_leaves_the_route_over_swept_floor() -> None:
    """The robot touches a wall at y = 0 (no raster cell beside it has room to spare): it
    follows its route until swept floor is beside it, then cuts across to the end."""
    swept = SweptMap(D)
    y = R
    while y <= 2.0:
        swept.sweep(0.0, y, 2.0, y)
        y += D / 2
    here = (2.0, R)
    route = [(2.0, 1.0), (2.0, 2.0), (0.0, 2.0), (0.0, 1.0), (0.2, R)]
    way = way_back(swept, R, here, route)
    assert way[0] == route[0]
    assert way[-1] == route[-1]
    assert _length(here, way) < _length(here, route) - 2.0
