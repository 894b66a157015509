"""The final gap sweep (beyond the paper): places on the free side of every boundary the
robot followed that no motion of its disc swept.

Boustrophedon cells are squares but the disc is round: where four cells meet and no motion
crossed the corner, or where a lane ended short of the band the boundary mode swept, a patch
stays dirty. The robot knows where its disc went (odometry, `SweptMap`) and which side of
each followed boundary the obstacle is on (the loop's sense and its mode), so it can list
these patches without any sensor it lacks, and drive its centre onto each.
"""

from __future__ import annotations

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


# Obstacle-side masks already filled, per loop (its id) and raster geometry.
SideCache = dict[tuple[int, tuple[int, ...], float, float], BoolGrid]


def obstacle_side(swept: SweptMap, loops: list[tuple[list[tuple[float, float]], str]],
                  cache: SideCache | None = None) -> BoolGrid:
    """Raster cells on the obstacle side of some closed loop.

    LDBM keeps the obstacle on the left, so a counter-clockwise LDBM loop encloses it (an
    obstacle) and a clockwise one has it outside (the workspace's outer boundary); RDBM is
    the mirror.
    """
    mask = np.zeros_like(swept.grid)
    for points, mode in loops:
        if len(points) < 3:
            continue
        key = (id(points), swept.grid.shape, swept.x0, swept.y0)
        side = cache.get(key) if cache is not None else None
        if side is None:
            inside = swept.fill_polygon(points)
            obstacle_inside = (signed_area(points) > 0.0) == (mode == "ldbm")
            side = inside if obstacle_inside else ~inside
            if cache is not None:
                cache[key] = side
        mask |= side
    return mask


def find_gaps(swept: SweptMap, loops: list[tuple[list[tuple[float, float]], str]],
              min_cells: int = 1, cache: SideCache | None = None) -> list[Gap]:
    """The unswept patches on the free side of every loop, largest first.

    Patches touching the raster's edge are unbounded (no loop closes them off) and left out.
    cache keeps each loop's obstacle side between calls (the loops' lists must outlive it).
    """
    free = ~swept.grid & ~obstacle_side(swept, loops, cache)
    labels, count = ndimage.label(free)
    if count == 0:
        return []
    edge = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    rows, cols = np.nonzero(labels)
    lab = labels[rows, cols]
    keep = ~np.isin(lab, edge)
    rows, cols, lab = rows[keep], cols[keep], lab[keep]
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
        points = np.column_stack((swept.x0 + (cols[members] + 0.5) * swept.cell,
                                  swept.y0 + (rows[members] + 0.5) * swept.cell))
        gaps.append(Gap(swept.centre(int(rows[k]), int(cols[k])), size, points))
    gaps.sort(key=lambda g: (-g.cells, g.target))
    return gaps
