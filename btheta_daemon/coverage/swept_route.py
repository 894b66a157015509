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

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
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
# STEPS in row-major order of the cells they lead to, with their lengths and half those.
_ROW_MAJOR = sorted(STEPS)
assert len(_ROW_MAJOR) == 8
_ROW_MAJOR_WEIGHTS = np.asarray([w for _, _, w in _ROW_MAJOR])
_ROW_MAJOR_HALF_WEIGHTS = np.asarray([w * 0.5 for _, _, w in _ROW_MAJOR])
# A way over the mask joins a route vertex from a mask cell at most this many raster cells
# off it in row and column (the vertex itself may lie closer to a wall than the mask allows).
JOIN_CELLS = 2
# The join offsets (row, column), rows outer.
_JOIN_ROWS = np.repeat(np.arange(-JOIN_CELLS, JOIN_CELLS + 1), 2 * JOIN_CELLS + 1)
_JOIN_COLS = np.tile(np.arange(-JOIN_CELLS, JOIN_CELLS + 1), 2 * JOIN_CELLS + 1)
# Line-of-sight samples per raster cell along a shortcut.
SAMPLES_PER_CELL = 2.0


def strict_mask(swept: SweptMap, radius: float, around: Point | None = None,
                within: float = math.inf) -> BoolGrid:
    """Raster cells where the centre's disc, with a raster cell to spare, lies in swept
    floor (so holds no obstacle); only those within `within` metres (in row and column)
    of `around` when given (the rest of the raster is left out, which saves the work)."""
    grid = swept.grid
    r0, c0, r1, c1 = strict_box(swept, around, within)
    mask: BoolGrid = np.zeros_like(grid)
    if r0 >= r1 or c0 >= c1:
        return mask
    # Beyond the box counts as unswept: the clearance near its edge is never overstated.
    mask[r0:r1, c0:c1] = clear_cells(grid[r0:r1, c0:c1], room_limit(radius + swept.cell,
                                                                     swept.cell))
    return mask


def strict_box(swept: SweptMap, around: Point | None = None, within: float = math.inf
               ) -> tuple[int, int, int, int]:
    """The raster rows and columns (first, first, end, end) strict_mask reads and sets;
    the mask is False beyond them."""
    rows, cols = swept.grid.shape
    if around is None or not math.isfinite(within):
        return 0, 0, rows, cols
    span = math.ceil(within / swept.cell)
    ar, ac = swept.index(*around)
    return (max(ar - span, 0), max(ac - span, 0), min(ar + span + 1, rows),
            min(ac + span + 1, cols))


def room_limit(room: float, cell: float) -> int:
    """The least squared distance k (in raster cells; an integer on the raster) with
    sqrt(k) * cell >= room: the clearance test a Euclidean distance transform's distances
    (square roots of integers) would face, evaluated the same way."""
    k = 0
    while math.sqrt(k) * cell < room:
        k += 1
    return k


def clear_cells(crop: BoolGrid, limit: int) -> BoolGrid:
    """The cells of crop with no cell that is False (outside crop counting as False) at a
    squared distance below limit: the same as a Euclidean distance transform of the crop
    padded with False compared against sqrt(limit), exactly (integer offsets), but as a
    union of row windows (an erosion by the disc), some ten times cheaper."""
    if limit <= 0:
        return np.ones_like(crop)
    reach = math.isqrt(limit - 1)
    rows, cols = crop.shape
    # Per row, a running count of the False cells; a window holds one where it grows.
    count = np.zeros((rows + 2 * reach, cols + 2 * reach + 1), dtype=np.int32)
    np.cumsum(~np.pad(crop, reach), axis=1, out=count[:, 1:])
    blocked = np.zeros(crop.shape, dtype=bool)
    windows: dict[int, BoolGrid] = {}
    for dr in range(-reach, reach + 1):
        # The widest column offset dc with dr^2 + dc^2 < limit.
        w = math.isqrt(limit - 1 - dr * dr)
        window = windows.get(w)
        if window is None:
            window = count[:, reach + w + 1:reach + w + 1 + cols] > count[:, reach - w:
                                                                           reach - w + cols]
            windows[w] = window
        blocked |= window[reach + dr:reach + dr + rows]
    return ~blocked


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
    rest = np.cumsum([0.0, *map(math.dist, route[:-1], route[1:])])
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
    # Every join offset at once, one row each in the order (row, then column offset) in
    # which the first of equal totals wins.
    rr = vr[None, :] + _JOIN_ROWS[:, None]
    cc = vc[None, :] + _JOIN_COLS[:, None]
    ok = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
    node = np.where(ok, index[np.where(ok, rr, 0), np.where(ok, cc, 0)], -1)
    there = np.where(node >= 0, dist[node], np.inf)
    hop = np.hypot(swept.x0 + (cc + 0.5) * swept.cell - pts[:, 0],
                   swept.y0 + (rr + 0.5) * swept.cell - pts[:, 1])
    total = there * swept.cell + hop + rest
    ks = np.argmin(total, axis=1)
    firsts = total[np.arange(len(ks)), ks]
    best: tuple[float, int, int] | None = None
    o = int(np.argmin(firsts))
    if math.isfinite(firsts[o]):
        k = int(ks[o])
        best = (float(firsts[o]), k, int(node[o, k]))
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
    for i, (x, y) in enumerate(route[:-1]):
        vr, vc = swept.index(x, y)
        if not (0 <= vr < rows and 0 <= vc < cols):
            continue
        # The mask within JOIN_CELLS rows and columns of the vertex (the mask dilated by
        # that square, read at the vertex alone).
        window = mask[max(vr - JOIN_CELLS, 0):vr + JOIN_CELLS + 1,
                      max(vc - JOIN_CELLS, 0):vc + JOIN_CELLS + 1]
        if not window.any():
            continue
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
    # (The pairs mapped, not unpacked one by one: the same sum, in the same order.)
    return sum(map(math.dist, [start, *route[:-1]], route))


def search_mask(mask: BoolGrid, start: tuple[int, int], factor: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Dijkstra over the mask's cells from start: the index of each cell, the rows and
    columns of the indexed cells, distances, predecessors. A step costs its length in
    cells, times the mean of factor (a grid like mask) at its two ends when given."""
    index = np.full(mask.shape, -1, dtype=np.int64)
    # Only the box round the mask's cells is read (numbering its cells row by row is
    # numbering them row by row in the whole grid).
    used_rows, used_cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    r0, c0 = (int(used_rows[0]), int(used_cols[0])) if used_rows.size else (0, 0)
    r1, c1 = (int(used_rows[-1]) + 1, int(used_cols[-1]) + 1) if used_rows.size else (0, 0)
    cols = c1 - c0
    flat = np.flatnonzero(mask[r0:r1, c0:c1])
    r = flat // cols if cols else flat
    c = flat % cols if cols else flat
    # Each cell's neighbours as indices (-1 off the mask), read from the box's index with
    # a border of -1 round it; the steps in row-major order of the cells they lead to, so
    # that each row of the graph comes out sorted, as the CSR graph holds it.
    border = np.full((r1 - r0 + 2, cols + 2), -1, dtype=np.int32)
    at = ((r + 1) * (cols + 2) + (c + 1)).astype(np.int32)
    border.ravel()[at] = np.arange(flat.size, dtype=np.int32)
    index[r0:r1, c0:c1] = border[1:-1, 1:-1]
    steps = np.asarray([dr * (cols + 2) + dc for dr, dc, _ in _ROW_MAJOR], dtype=np.int32)
    to = border.ravel()[at[:, None] + steps[None, :]]
    r = r + r0
    c = c + c0
    # The edges in row-major order of (cell, step): each cell's neighbours sorted.
    edge = np.flatnonzero(to >= 0)
    # Eight steps: a cell's edges are edge >> 3, the step edge & 7.
    src = edge >> 3
    near = to.ravel()[edge]
    if factor is None:
        weights = _ROW_MAJOR_WEIGHTS[edge & 7]
    else:
        ends = factor[r, c]
        weights = _ROW_MAJOR_HALF_WEIGHTS[edge & 7] * (ends[src] + ends[near])
    indptr = np.zeros(flat.size + 1, dtype=np.int32)
    np.cumsum(np.bincount(src, minlength=flat.size), out=indptr[1:])
    graph = csr_matrix((weights, near, indptr), shape=(flat.size, flat.size))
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
    t = _unit_steps(n)
    r = np.floor((a[1] + t * (b[1] - a[1]) - swept.y0) / swept.cell).astype(np.int64)
    c = np.floor((a[0] + t * (b[0] - a[0]) - swept.x0) / swept.cell).astype(np.int64)
    rows, cols = mask.shape
    # The samples' rows and columns run monotonically from the first to the last (each
    # step of the computation is monotonic), so those two bound them all.
    if min(r[0], r[-1]) < 0 or min(c[0], c[-1]) < 0 or max(r[0], r[-1]) >= rows or \
            max(c[0], c[-1]) >= cols:
        return False
    return bool(mask[r, c].all())


@functools.lru_cache(maxsize=256)
def _unit_steps(n: int) -> npt.NDArray[np.float64]:
    """np.linspace(0, 1, n + 1), made once per n (read only)."""
    t = np.linspace(0.0, 1.0, n + 1)
    t.flags.writeable = False
    return t
