"""The way into an unswept patch over floor the robot has swept, keeping as far from
everything else as the passage allows (beyond the paper).

A room the robot only circled in boundary mode (its doorway narrower than two cells of M)
is reached through floor the boundary follow swept. The follow's own path hugs the door
jamb: driven again on odometry that has drifted a few centimetres since, it bumps the
jamb and the robot never gets in. The swept floor, together with the patch itself, holds
the doorway's whole width, so a shortest way over it that pays for every centimetre of
margin it gives up goes through the middle of the doorway instead.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from btheta_daemon.coverage.swept import SweptMap
from btheta_daemon.coverage.swept_route import pull_tight, search_mask, trace_back, way_length

Point = tuple[float, float]

# The margin (raster cells beyond the disc) below which a way starts to pay: three cells
# are 10 cm for the Create, more than its odometry drifts between a follow and its replay.
WANTED_MARGIN_CELLS = 3.0
# Extra cost per raster cell of margin short of the wanted one: at no margin a step costs
# 1 + 3 * 2 = 7 times its length, so a way through open floor up to seven times as long
# wins over one along a wall.
MARGIN_PENALTY = 2.0
# The search box around the start and the patch, in diameters (the way may have to go
# round something outside the box that holds them: see margin_way's `whole`).
BOX_PAD_DIAMETERS = 3.0
# Line-of-sight samples per raster cell when the way is pulled tight.
SAMPLES_PER_CELL = 2.0


def margin_way(swept: SweptMap, radius: float, start: Point,
               patch: npt.NDArray[np.float64], whole: bool = False
               ) -> tuple[float, list[Point]] | None:
    """The way from start (a centre the robot stood on) onto the patch (its raster
    points, planner frame) over swept floor and the patch, each step weighted by how much
    margin the disc keeps there; its points after start and its length in metres. None
    when the patch cannot be reached that way within the box round them, or anywhere
    when whole (the way round an obstacle between them longer than the box is wide)."""
    if len(patch) == 0:
        return None
    points = np.vstack([patch, np.asarray([start])])
    boxed = _Box(swept, points, BOX_PAD_DIAMETERS * 2 * radius)
    found = _way_in(boxed, swept, radius, start, patch)
    if found is None and whole:
        everywhere = _Box(swept, points, None)
        if everywhere.shape != boxed.shape:
            found = _way_in(everywhere, swept, radius, start, patch)
    return found


def _way_in(box: _Box, swept: SweptMap, radius: float, start: Point,
            patch: npt.NDArray[np.float64]) -> tuple[float, list[Point]] | None:
    """margin_way within box."""
    free = box.crop(swept.grid).copy()
    in_patch = np.zeros_like(free)
    pr, pc = box.local(patch[:, 0], patch[:, 1])
    inside = (pr >= 0) & (pr < free.shape[0]) & (pc >= 0) & (pc < free.shape[1])
    in_patch[pr[inside], pc[inside]] = True
    free |= in_patch
    # Room beyond the disc (metres): from a raster centre to the nearest cell neither
    # swept nor in the patch, less half a cell to that cell's edge (outside the box
    # counts as blocked, so the room near its edge is never overstated).
    room = ndimage.distance_transform_edt(np.pad(free, 1))[1:-1, 1:-1] * swept.cell
    room -= 0.5 * swept.cell + radius
    passable = room >= -0.5 * swept.cell
    sr, sc = box.local(np.asarray([start[0]]), np.asarray([start[1]]))
    origin = (int(sr[0]), int(sc[0]))
    if not (0 <= origin[0] < free.shape[0] and 0 <= origin[1] < free.shape[1]):
        return None
    passable[origin] = True
    short = np.clip(WANTED_MARGIN_CELLS - room / swept.cell, 0.0, None)
    factor = 1.0 + MARGIN_PENALTY * short
    index, rows, cols, dist, pred = search_mask(passable, origin, factor)
    goals = index[in_patch & passable]
    goals = goals[np.isfinite(dist[goals])]
    if goals.size == 0:
        return None
    cells = trace_back(rows, cols, pred, int(index[origin]), int(goals[np.argmin(dist[goals])]))
    points = [start, *(box.centre(a, b) for a, b in cells)]
    way = _pull_tight(box, room, points)[1:]
    if not way:
        return None
    return way_length(start, way), way


class _Box:
    """A window of the swept raster: the cells within pad of some point (all of them when
    pad is None)."""

    def __init__(self, swept: SweptMap, points: npt.NDArray[np.float64], pad: float | None
                 ) -> None:
        self.swept = swept
        rows, cols = swept.grid.shape
        if pad is None:
            self.r0, self.c0, self.r1, self.c1 = 0, 0, rows, cols
            return
        r0, c0 = swept.index(float(points[:, 0].min()) - pad, float(points[:, 1].min()) - pad)
        r1, c1 = swept.index(float(points[:, 0].max()) + pad, float(points[:, 1].max()) + pad)
        self.r0, self.c0 = max(r0, 0), max(c0, 0)
        self.r1, self.c1 = min(r1 + 1, rows), min(c1 + 1, cols)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.r1 - self.r0, self.c1 - self.c0)

    def crop(self, grid: npt.NDArray[np.bool_]) -> npt.NDArray[np.bool_]:
        return grid[self.r0:self.r1, self.c0:self.c1]

    def local(self, xs: npt.NDArray[np.float64], ys: npt.NDArray[np.float64]
              ) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
        rows, cols = self.swept.indices(xs, ys)
        return rows - self.r0, cols - self.c0

    def centre(self, row: int, col: int) -> Point:
        return self.swept.centre(row + self.r0, col + self.c0)


def _pull_tight(box: _Box, room: npt.NDArray[np.float64], points: list[Point]) -> list[Point]:
    """Drop the points a straight line can skip without coming closer to anything than
    the way it replaces."""
    here = [_room_at(box, room, p) for p in points]
    return pull_tight(points, lambda i, k: _sight(
        box, room, (points[i], here[i]), (points[k], here[k]),
        min(here[i + 1:k], default=math.inf)))


def _room_at(box: _Box, room: npt.NDArray[np.float64], point: Point) -> float:
    r, c = box.local(np.asarray([point[0]]), np.asarray([point[1]]))
    return float(room[int(r[0]), int(c[0])])


def _sight(box: _Box, room: npt.NDArray[np.float64], a: tuple[Point, float],
           b: tuple[Point, float], least: float) -> bool:
    """Whether every sample of the segment between the points a and b (each with its
    room) keeps the room of the way it replaces: `least` (the room of the points between,
    or the wanted margin if less), except that near an end with less room the need is
    that end's room plus the distance from it (room grows at most one for one)."""
    cell = box.swept.cell
    (pa, ra), (pb, rb) = a, b
    need = min(least, WANTED_MARGIN_CELLS * cell)
    length = math.dist(pa, pb)
    n = max(1, math.ceil(length / cell * SAMPLES_PER_CELL))
    t = np.linspace(0.0, 1.0, n + 1)
    r, c = box.local(pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1]))
    rows, cols = room.shape
    if r.min() < 0 or c.min() < 0 or r.max() >= rows or c.max() >= cols:
        return False
    wanted = np.minimum(need, np.minimum(ra + t * length, rb + (1.0 - t) * length))
    # Half a raster cell of slack: the samples fall anywhere in a cell, the room is its
    # centre's.
    return bool((room[r, c] >= wanted - 0.5 * cell).all())
