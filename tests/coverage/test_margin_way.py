"""The way into a room the robot only circled keeps to the middle of its doorway
(margin_way.py)."""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import numpy.typing as npt

from btheta_daemon.coverage.margin_way import margin_way
from btheta_daemon.coverage.swept import SweptMap

D = 0.34
R = D / 2
# A doorway in a wall at 2.0 <= x <= 2.2, open for 0.8 <= y <= 1.4.
DOOR_X = (2.0, 2.2)
DOOR_Y = (0.8, 1.4)


def _doorway_floor() -> SweptMap:
    """Room A (x < 2) swept by lanes; the doorway swept by two boundary passes hugging its
    jambs, which then run along room B's walls; room B's middle unswept."""
    swept = SweptMap(D)
    y = R
    while y <= 2.0 - R + 1e-9:
        swept.sweep(R, y, 2.0 - R, y)
        y += R
    low, high = DOOR_Y[0] + R, DOOR_Y[1] - R
    swept.sweep(1.5, low, 2.4 + R, low)
    swept.sweep(2.4 + R, low, 2.4 + R, R)
    swept.sweep(1.5, high, 2.4 + R, high)
    swept.sweep(2.4 + R, high, 2.4 + R, 2.0 - R)
    return swept


def _patch(swept: SweptMap, xs: tuple[float, float] = (2.4, 4.0),
           ys: tuple[float, float] = (0.0, 2.0)) -> npt.NDArray[np.float64]:
    """The unswept raster points inside the box xs x ys (by default room B)."""
    points = []
    rows, cols = swept.grid.shape
    for row in range(rows):
        for col in range(cols):
            x, y = swept.centre(row, col)
            if xs[0] < x < xs[1] and ys[0] < y < ys[1] and not swept.grid[row, col]:
                points.append((x, y))
    return np.asarray(points)


def _to_jambs(point: tuple[float, float]) -> float:
    """Distance from a point to the wall on either side of the doorway."""
    x, y = point
    dx = max(DOOR_X[0] - x, 0.0, x - DOOR_X[1])
    below = math.hypot(dx, max(y - DOOR_Y[0], 0.0)) if y > DOOR_Y[0] else dx
    above = math.hypot(dx, max(DOOR_Y[1] - y, 0.0)) if y < DOOR_Y[1] else dx
    return min(below, above)


def _samples(start: tuple[float, float], way: list[tuple[float, float]]
             ) -> list[tuple[float, float]]:
    out = []
    for a, b in pairwise([start, *way]):
        n = max(1, math.ceil(math.dist(a, b) / 0.005))
        out += [(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n) for k in range(n)]
    return out


def test_the_way_in_goes_through_the_middle_of_the_doorway_onto_the_patch() -> None:
    swept = _doorway_floor()
    patch = _patch(swept)
    start = (1.0, 1.0)
    found = margin_way(swept, R, start, patch)
    assert found is not None
    length, way = found
    assert math.isclose(length, sum(math.dist(a, b) for a, b in pairwise([start, *way])))
    # The jamb-hugging passes touched the jambs; the way keeps 9 of the 13 cm to spare.
    assert min(_to_jambs(p) for p in _samples(start, way)) > R + 0.09
    # It ends on the patch.
    end = np.asarray(way[-1])
    assert float(np.min(np.hypot(*(patch - end).T))) < swept.cell


def test_a_patch_no_swept_floor_leads_to_has_no_way_in() -> None:
    swept = SweptMap(D)
    swept.sweep(0.0, 0.0, 1.0, 0.0)
    patch = np.asarray([(3.0, 3.0), (3.05, 3.0)])
    assert margin_way(swept, R, (0.0, 0.0), patch) is None
    assert margin_way(swept, R, (0.0, 0.0), np.empty((0, 2))) is None


def test_a_way_round_an_obstacle_longer_than_the_search_box_is_found_when_asked() -> None:
    """The patch lies 0.8 m from the start, across an obstacle no lane crossed; the swept
    floor goes round its far end 3 m away, outside the box round the two (a frontier
    behind a long ellipse, paper-300-04 through the daemon). Only a search of the whole
    raster finds it."""
    swept = SweptMap(D)
    # Each leg two passes 6 cm apart: a way the disc fits with a little to spare.
    for off in (0.0, 0.06):
        swept.sweep(0.0, off, 3.0 + off, off)
        swept.sweep(3.0 + off, off, 3.0 + off, 0.8 - off)
        swept.sweep(3.0 + off, 0.8 - off, 0.3, 0.8 - off)
    patch = _patch(swept, (-0.4, 0.45), (0.55, 1.05))
    assert margin_way(swept, R, (0.0, 0.0), patch) is None
    found = margin_way(swept, R, (0.0, 0.0), patch, whole=True)
    assert found is not None
    length, way = found
    # Round the far end: along, up and back.
    assert length > 2 * 3.0 and max(x for x, _ in way) > 2.8
    assert way[-1][0] < 0.45 and 0.55 < way[-1][1] < 1.05
