"""Shortcuts over floor the robot has already swept (beyond the paper), for the gap
sweep's ways in along followed boundaries.

Every place the disc has swept is free of obstacles, so a centre whose disc (with a raster
cell to spare) lies inside swept floor is a safe place to drive. A way in along a boundary
loop follows it from the vertex nearest the anchor cell round every obstacle on the way
(50 d on paper-300-08 to a patch 10 d off); joining it as late as pays off by a shortest
8-connected raster path over the safe places, pulled tight, keeps only the stretch of
boundary that leads through the passage M's grid could not enter. Only the boundary's own
vertices are trusted in the passage (a raster path there would have no margin left).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from itertools import pairwise

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from btheta_daemon.coverage.swept import BoolGrid, SweptMap

Point = tuple[float, float]

# Raster steps of the 8-connected search: (row, column, length in cells).
STEPS: tuple[tuple[int, int, float], ...] = (
    (0, 1, 1.0), (1, 0, 1.0), (0, -1, 1.0), (-1, 0, 1.0),
    (1, 1, math.sqrt(2.0)), (1, -1, math.sqrt(2.0)), (-1, 1, math.sqrt(2.0)),
    (-1, -1, math.sqrt(2.0)),
)
# A way over the mask joins a route vertex from a mask cell at most this many raster cells
# off it in row and column (the vertex itself may lie closer to a wall than the mask allows).
JOIN_CELLS = 2
# Line-of-sight samples per raster cell along a shortcut.
SAMPLES_PER_CELL = 2.0


def strict_mask(swept: SweptMap, radius: float, around: Point | None = None,
                within: float = math.inf) -> BoolGrid:
    """Raster cells where the centre's disc, with a raster cell to spare, lies in swept
    floor (so holds no obstacle); only those within `within` metres (in row and column)
    of `around` when given (the rest of the raster is left out, which saves the work)."""
    grid = swept.grid
    rows, cols = grid.shape
    r0, c0, r1, c1 = 0, 0, rows, cols
    if around is not None and math.isfinite(within):
        span = math.ceil(within / swept.cell)
        ar, ac = swept.index(*around)
        r0, c0 = max(ar - span, 0), max(ac - span, 0)
        r1, c1 = min(ar + span + 1, rows), min(ac + span + 1, cols)
    mask: BoolGrid = np.zeros_like(grid)
    if r0 >= r1 or c0 >= c1:
        return mask
    # Beyond the box counts as unswept: the clearance near its edge is never overstated.
    crop = np.pad(grid[r0:r1, c0:c1], 1)
    clear = ndimage.distance_transform_edt(crop)[1:-1, 1:-1] * swept.cell
    mask[r0:r1, c0:c1] = clear >= radius + swept.cell
    return mask


@dataclass(frozen=True)
class Reach:
    """Where the centre can get over the mask from start: Dijkstra's distances (raster
    cells) and predecessors, indexed by index[row, column] (-1 off the mask)."""

    swept: SweptMap
    mask: BoolGrid
    start: Point
    index: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    dist: np.ndarray
    pred: np.ndarray


def reach(swept: SweptMap, mask: BoolGrid, start: Point) -> Reach | None:
    """Search the mask from start (None when start lies off the raster)."""
    sr, sc = swept.index(*start)
    rows, cols = mask.shape
    if not (0 <= sr < rows and 0 <= sc < cols):
        return None
    mask = mask.copy()
    mask[sr, sc] = True
    index, r, c, dist, pred = search_mask(mask, (sr, sc))
    return Reach(swept, mask, start, index, r, c, dist, pred)


def shortcut(found: Reach | None, start: Point, route: list[Point]
             ) -> tuple[float, list[Point]]:
    """The route (points after start, each a centre the robot has driven through) joined
    as late as pays off by a way over the mask from start: the join vertex minimises the
    way there plus the route's rest. Returns the new route and its length (metres)."""
    rest = np.cumsum([0.0, *(math.dist(a, b) for a, b in pairwise(route))])
    rest = rest[-1] - rest
    plain = math.dist(start, route[0]) + float(rest[0])
    if found is None:
        return plain, route
    swept, mask = found.swept, found.mask
    index, r, c, dist, pred = found.index, found.rows, found.cols, found.dist, found.pred
    rows, cols = mask.shape
    sr, sc = swept.index(*start)
    pts = np.asarray(route, dtype=float)
    vr, vc = swept.indices(pts[:, 0], pts[:, 1])
    best: tuple[float, int, int] | None = None
    for dr in range(-JOIN_CELLS, JOIN_CELLS + 1):
        for dc in range(-JOIN_CELLS, JOIN_CELLS + 1):
            rr, cc = vr + dr, vc + dc
            ok = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
            node = np.full(len(pts), -1, dtype=np.int64)
            node[ok] = index[rr[ok], cc[ok]]
            ok = node >= 0
            if not ok.any():
                continue
            there = np.full(len(pts), np.inf)
            there[ok] = dist[node[ok]]
            hop = np.hypot(swept.x0 + (cc + 0.5) * swept.cell - pts[:, 0],
                           swept.y0 + (rr + 0.5) * swept.cell - pts[:, 1])
            total = there * swept.cell + hop + rest
            k = int(np.argmin(total))
            if math.isfinite(total[k]) and (best is None or total[k] < best[0]):
                best = (float(total[k]), k, int(node[k]))
    if best is None or best[0] >= plain:
        return plain, route
    length, join, at = best
    cells = trace_back(r, c, pred, int(index[sr, sc]), at)
    points = [start, *(swept.centre(a, b) for a, b in cells)]
    way = pull_tight(points, lambda i, k: _sight(swept, mask, points[i], points[k]))[1:]
    return length, [*way, *route[join:]]


def way_back(swept: SweptMap, radius: float, here: Point, route: list[Point]) -> list[Point]:
    """The way from here along route (points the centre drove through, ending where the
    robot must get back to), leaving it at its first vertex beside floor swept with room
    to spare and joining it again over that floor as late as pays off (here itself is
    often in contact with a wall, where no raster cell has room to spare)."""
    if len(route) < 2:
        return route
    mask = strict_mask(swept, radius, here, way_length(here, route))
    rows, cols = mask.shape
    width = 2 * JOIN_CELLS + 1
    beside = ndimage.binary_dilation(mask, structure=np.ones((width, width), dtype=bool))
    for i, (x, y) in enumerate(route[:-1]):
        vr, vc = swept.index(x, y)
        if not (0 <= vr < rows and 0 <= vc < cols) or not beside[vr, vc]:
            continue
        window = mask[max(vr - JOIN_CELLS, 0):vr + JOIN_CELLS + 1,
                      max(vc - JOIN_CELLS, 0):vc + JOIN_CELLS + 1]
        wr, wc = np.nonzero(window)
        cells = [(int(a) + max(vr - JOIN_CELLS, 0), int(b) + max(vc - JOIN_CELLS, 0))
                 for a, b in zip(wr, wc, strict=True)]
        leave = swept.centre(*min(cells, key=lambda rc: math.dist(swept.centre(*rc), (x, y))))
        rest = route[i + 1:]
        length, tail = shortcut(reach(swept, mask, leave), leave, rest)
        if length >= way_length(route[i], rest) - 1e-9:
            return route
        return [*route[:i + 1], leave, *tail]
    return route


def way_length(start: Point, route: list[Point]) -> float:
    """Length (metres) of the polyline from start through route."""
    return sum(math.dist(a, b) for a, b in pairwise([start, *route]))


def search_mask(mask: BoolGrid, start: tuple[int, int], factor: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Dijkstra over the mask's cells from start: the index of each cell, the rows and
    columns of the indexed cells, distances, predecessors. A step costs its length in
    cells, times the mean of factor (a grid like mask) at its two ends when given."""
    rows, cols = mask.shape
    index = np.full(mask.shape, -1, dtype=np.int64)
    flat = np.flatnonzero(mask)
    index.ravel()[flat] = np.arange(flat.size)
    r = flat // cols
    c = flat % cols
    src: list[np.ndarray] = []
    dst: list[np.ndarray] = []
    weight: list[np.ndarray] = []
    for dr, dc, w in STEPS:
        rr, cc = r + dr, c + dc
        ok = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
        to = np.full(flat.size, -1, dtype=np.int64)
        to[ok] = index[rr[ok], cc[ok]]
        keep = to >= 0
        src.append(np.arange(flat.size)[keep])
        dst.append(to[keep])
        if factor is None:
            weight.append(np.full(int(keep.sum()), w))
        else:
            ends = factor.ravel()[flat]
            weight.append(w * 0.5 * (ends[keep] + ends[to[keep]]))
    graph = csr_matrix((np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))),
                       shape=(flat.size, flat.size))
    dist, pred = dijkstra(graph, indices=int(index[start]), return_predecessors=True)
    return index, r, c, dist, pred


def trace_back(rows: np.ndarray, cols: np.ndarray, pred: np.ndarray, origin: int, at: int
               ) -> list[tuple[int, int]]:
    """The (row, column) cells of search_mask's shortest path from origin to node at,
    origin left out, in order from origin."""
    cells = []
    while at != origin and at >= 0:
        cells.append((int(rows[at]), int(cols[at])))
        at = int(pred[at])
    return cells[::-1]


def pull_tight(points: list[Point], visible: Callable[[int, int], bool]) -> list[Point]:
    """Drop the points a straight line can skip: from each kept point i, the furthest k
    with visible(i, k) that a doubling then halving search finds (every kept segment is
    checked, so the way keeps to what visible allows)."""
    out = [points[0]]
    i = 0
    n = len(points)
    while i < n - 1:
        j = i + 1
        step = 1
        while step:
            if j + step < n and visible(i, j + step):
                j += step
                step *= 2
            else:
                step //= 2
        out.append(points[j])
        i = j
    return out


def _sight(swept: SweptMap, mask: BoolGrid, a: Point, b: Point) -> bool:
    """Whether every sample of the segment a-b lies on the mask."""
    n = max(1, math.ceil(math.dist(a, b) / swept.cell * SAMPLES_PER_CELL))
    t = np.linspace(0.0, 1.0, n + 1)
    r, c = swept.indices(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
    rows, cols = mask.shape
    if r.min() < 0 or c.min() < 0 or r.max() >= rows or c.max() >= cols:
        return False
    return bool(mask[r, c].all())
