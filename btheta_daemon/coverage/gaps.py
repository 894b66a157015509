"""The final gap sweep (beyond the paper): places on the free side of every boundary the
robot followed that no motion of its disc swept.

Boustrophedon cells are squares but the disc is round: where four cells meet and no motion
crossed the corner, or where a lane ended short of the band the boundary mode swept, a patch
stays dirty. The robot knows where its disc went (odometry, `SweptMap`) and which side of
each followed boundary the obstacle is on (the loop's sense and its mode), so it can list
these patches without any sensor it lacks, and drive its centre onto each. Where a follow
gave up, it also lists the edges of unswept floor that no contact explains (frontiers).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from btheta_daemon.coverage.swept import BoolGrid, SweptMap


@dataclass(frozen=True, slots=True)
class Gap:
    """An unswept patch: the raster point to drive the centre to, and its size in cells."""

    target: tuple[float, float]
    cells: int
    # Its raster points (planner frame), one row each.
    points: npt.NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 2)))


def signed_area(points: list[tuple[float, float]]) -> float:
    """Shoelace area: > 0 for a counter-clockwise polygon."""
    pts = np.asarray(points, dtype=float)
    x, y = pts[:, 0], pts[:, 1]
    return float(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


# Each loop's polygon filled once per raster geometry (the raster only grows, by doubling),
# keyed by the loop (its id) and that geometry: the first row and column of the polygon's
# box, its inside over the box, and whether the obstacle lies inside.
SideCache = dict[tuple[int, tuple[int, ...], float, float], tuple[int, int, BoolGrid, bool]]
# Raster rows and columns (first, end) of a box.
Box = tuple[int, int, int, int]


def _sides(swept: SweptMap, loops: Sequence[tuple[list[tuple[float, float]], str]],
           cache: SideCache | None) -> list[tuple[int, int, BoolGrid, bool]]:
    out = []
    for points, mode in loops:
        if len(points) < 3:
            continue
        key = (id(points), swept.grid.shape, swept.x0, swept.y0)
        side = cache.get(key) if cache is not None else None
        if side is None:
            r0, c0, inside = swept.fill_polygon_box(points)
            obstacle_inside = (signed_area(points) > 0.0) == (mode == "ldbm")
            side = (r0, c0, inside, obstacle_inside)
            if cache is not None:
                cache[key] = side
        out.append(side)
    return out


def _side_mask(sides: list[tuple[int, int, BoolGrid, bool]], box: Box) -> BoolGrid:
    """The union of the obstacle sides over the box."""
    b0, b1, d0, d1 = box
    mask: BoolGrid = np.zeros((b1 - b0, d1 - d0), dtype=bool)
    for r0, c0, inside, obstacle_inside in sides:
        # The part of the polygon's box that lies in this box.
        lo_r, hi_r = max(r0, b0), min(r0 + inside.shape[0], b1)
        lo_c, hi_c = max(c0, d0), min(c0 + inside.shape[1], d1)
        part = inside[lo_r - r0:hi_r - r0, lo_c - c0:hi_c - c0] if (
            lo_r < hi_r and lo_c < hi_c) else None
        if obstacle_inside:
            if part is not None:
                mask[lo_r - b0:hi_r - b0, lo_c - d0:hi_c - d0] |= part
            continue
        outside = np.ones_like(mask)
        if part is not None:
            outside[lo_r - b0:hi_r - b0, lo_c - d0:hi_c - d0] = ~part
        mask |= outside
    return mask


def obstacle_side(swept: SweptMap, loops: Sequence[tuple[list[tuple[float, float]], str]],
                  cache: SideCache | None = None) -> BoolGrid:
    """Raster cells on the obstacle side of some closed loop.

    LDBM keeps the obstacle on the left, so a counter-clockwise LDBM loop encloses it (an
    obstacle) and a clockwise one has it outside (the workspace's outer boundary); RDBM is
    the mirror.
    """
    rows, cols = swept.grid.shape
    return _side_mask(_sides(swept, loops, cache), (0, rows, 0, cols))


def _search_box(grid: BoolGrid, sides: list[tuple[int, int, BoolGrid, bool]]) -> Box | None:
    """The box round the swept cells and the loops' polygons, with a ring of one cell
    (within the raster). Beyond it every cell is unswept and inside no polygon, so all of
    them, and the ring, are free alike or on some loop's obstacle side alike: a patch
    reaches the box's edge exactly when it reaches the raster's."""
    spans = [(r0, r0 + inside.shape[0], c0, c0 + inside.shape[1])
             for r0, c0, inside, _ in sides if inside.size]
    rows = np.flatnonzero(grid.any(axis=1))
    if rows.size:
        cols = np.flatnonzero(grid.any(axis=0))
        spans.append((int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1))
    if not spans:
        return None
    first = np.min(np.asarray(spans)[:, [0, 2]], axis=0) - 1
    end = np.max(np.asarray(spans)[:, [1, 3]], axis=0) + 1
    return (max(int(first[0]), 0), min(int(end[0]), grid.shape[0]),
            max(int(first[1]), 0), min(int(end[1]), grid.shape[1]))


def _components(swept: SweptMap, loops: Sequence[tuple[list[tuple[float, float]], str]],
                cache: SideCache | None) -> tuple[Box, npt.NDArray[np.int32], int,
                                                  npt.NDArray[np.int32]] | None:
    """The unswept floor on the free side of every loop in the search box, labelled
    (4-connected), with the labels that reach the box's edge (unbounded: 0 among them)."""
    sides = _sides(swept, loops, cache)
    box = _search_box(swept.grid, sides)
    if box is None:
        return None
    b0, b1, d0, d1 = box
    free = ~swept.grid[b0:b1, d0:d1] & ~_side_mask(sides, box)
    labels, count = ndimage.label(free)
    edge = np.unique(np.concatenate([[0], labels[0], labels[-1], labels[:, 0],
                                     labels[:, -1]]))
    return box, labels, count, edge


def _patches(swept: SweptMap, box: Box, labels: npt.NDArray[np.int32], count: int,
             keep_label: npt.NDArray[np.bool_], min_cells: int) -> list[Gap]:
    """One Gap per kept label (keep_label[label]) of at least min_cells cells, aimed at its
    cell nearest its mean, largest first."""
    b0, _, d0, _ = box
    rows, cols = np.nonzero(labels)
    lab = labels[rows, cols]
    keep = keep_label[lab]
    rows, cols, lab = rows[keep] + b0, cols[keep] + d0, lab[keep]
    if lab.size == 0:
        return []
    sizes = np.bincount(lab, minlength=count + 1)
    mean_r = np.bincount(lab, weights=rows, minlength=count + 1) / np.maximum(sizes, 1)
    mean_c = np.bincount(lab, weights=cols, minlength=count + 1) / np.maximum(sizes, 1)
    dist = (rows - mean_r[lab]) ** 2 + (cols - mean_c[lab]) ** 2
    order = np.lexsort((dist, lab))
    first = np.ones(order.size, dtype=bool)
    first[1:] = lab[order][1:] != lab[order][:-1]
    gaps = []
    starts = np.flatnonzero(first)
    ends = np.append(starts[1:], order.size)
    for k, a, b in zip(order[first].tolist(), starts.tolist(), ends.tolist(), strict=True):
        size = int(sizes[lab[k]])
        if size < min_cells:
            continue
        members = order[a:b]
        points = swept.centres(rows[members], cols[members])
        gaps.append(Gap(swept.centre(int(rows[k]), int(cols[k])), size, points))
    gaps.sort(key=lambda g: (-g.cells, g.target))
    return gaps


def find_gaps(swept: SweptMap, loops: Sequence[tuple[list[tuple[float, float]], str]],
              min_cells: int = 1, cache: SideCache | None = None) -> list[Gap]:
    """The unswept patches on the free side of every loop, largest first.

    Patches touching the raster's edge are unbounded (no loop closes them off) and left out.
    cache keeps each loop's polygon between calls (the loops' lists must outlive it). Only
    the box round the swept floor and the loops is searched (the raster grows by doubling
    and may be several times larger).
    """
    found = _components(swept, loops, cache)
    if found is None:
        return []
    box, labels, count, edge = found
    keep_label = np.ones(count + 1, dtype=bool)
    keep_label[edge] = False
    return _patches(swept, box, labels, count, keep_label, min_cells)


# Which of some edge points (planner frame, one row each) the robot has found obstacle at,
# given the direction (radians) from the swept floor out across the edge at each.
Explained = Callable[[npt.NDArray[np.float64], npt.NDArray[np.float64]], npt.NDArray[np.bool_]]
# Raster cells over which the swept floor is smoothed for the direction across its edge.
EDGE_SMOOTH_CELLS = 2.0


def find_frontiers(swept: SweptMap, loops: Sequence[tuple[list[tuple[float, float]], str]],
                   explained: Explained, min_cells: int = 1, min_patch: int = 1,
                   cache: SideCache | None = None) -> list[Gap]:
    """The edges of unswept floor on the free side of every loop where nothing explains
    why the disc stopped there, as patches of edge cells, largest first.

    Where a boundary follow gave up, no loop closes off the floor beyond it, and a passage
    the lattice of M could not enter (narrower than two cells) leads to floor nothing
    bounds (find_gaps leaves it out), or to floor that one patch with the inside of an
    obstacle no loop claimed (whose visit aims at that inside and fails). Its mouth is
    unswept floor next to swept floor that the robot never touched: an edge cell
    (4-adjacent to a swept one) that `explained` does not clear. The direction across the
    edge tells a wall ahead (touched head-on) from the sides of a passage, which the disc
    touches too. Only the edges of patches of at least min_patch cells (and of unbounded
    ones) count: the gap sweep drives onto smaller ones as they are.
    """
    found = _components(swept, loops, cache)
    if found is None:
        return []
    box, labels, count, edge = found
    b0, b1, d0, d1 = box
    big = np.bincount(labels.ravel(), minlength=count + 1) >= min_patch
    big[edge] = True
    big[0] = False
    edge_cells = big[labels] & ndimage.binary_dilation(swept.grid[b0:b1, d0:d1])
    rows, cols = np.nonzero(edge_cells)
    if rows.size == 0:
        return []
    points = swept.centres(rows + b0, cols + d0)
    # Down the smoothed swept floor's slope: from swept out across the edge.
    smooth = ndimage.gaussian_filter(swept.grid[b0:b1, d0:d1].astype(float), EDGE_SMOOTH_CELLS)
    d_row, d_col = np.gradient(smooth)
    clear = explained(points, np.arctan2(-d_row[rows, cols], -d_col[rows, cols]))
    edge_cells[rows[clear], cols[clear]] = False
    fronts, fcount = ndimage.label(edge_cells, structure=np.ones((3, 3), dtype=bool))
    keep_label = np.ones(fcount + 1, dtype=bool)
    keep_label[0] = False
    return _patches(swept, box, fronts, fcount, keep_label, min_cells)


@dataclass(frozen=True, slots=True)
class SquareFloor:
    """What a square holds as far as the robot knows: its raster points left to sweep (not
    swept, on no closed loop's obstacle side; planner frame, one row each) and whether
    some of it lies on an obstacle side."""

    open_points: npt.NDArray[np.float64]
    obstacle: bool


def square_floor(swept: SweptMap, loops: Sequence[tuple[list[tuple[float, float]], str]],
                 cx: float, cy: float, half: float, cache: SideCache | None = None
                 ) -> SquareFloor | None:
    """The square's floor (SquareFloor); None when it is not wholly inside the raster. A
    loop's polygon is the path of the disc's centre, so the floor between it and the
    obstacle is swept and the rest of its obstacle side is obstacle."""
    box = swept.square_box(cx, cy, half)
    if box is None:
        return None
    r0, c0, r1, c1 = box
    part = swept.grid[r0:r1 + 1, c0:c1 + 1]
    if loops:
        obstacle = _side_mask(_sides(swept, loops, cache), (r0, r1 + 1, c0, c1 + 1)) & ~part
    else:
        obstacle = np.zeros_like(part)
    rows, cols = np.nonzero(~part & ~obstacle)
    points = swept.centres(rows + r0, cols + c0)
    return SquareFloor(points, bool(obstacle.any()))


def on_obstacle_side(swept: SweptMap, loops: Sequence[tuple[list[tuple[float, float]], str]],
                     x: float, y: float, cache: SideCache | None = None) -> bool:
    """Whether the point lies on the obstacle side of some closed loop (inside the raster)."""
    row, col = swept.index(x, y)
    if not loops or not (0 <= row < swept.grid.shape[0] and 0 <= col < swept.grid.shape[1]):
        return False
    return bool(_side_mask(_sides(swept, loops, cache), (row, row + 1, col, col + 1))[0, 0])


def open_floor(swept: SweptMap, loops: Sequence[tuple[list[tuple[float, float]], str]],
               x: float, y: float, cache: SideCache | None = None) -> bool:
    """Whether the point is on floor left to sweep: not swept and on no loop's obstacle
    side."""
    return not swept.is_swept(x, y) and not on_obstacle_side(swept, loops, x, y, cache)
