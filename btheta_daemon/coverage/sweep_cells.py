"""Count the cells the boundary mode swept completely as covered in M (an option).

Beyond the paper: a cell whose whole square the disc swept while following a boundary needs
no boustrophedon visit; leaving it out of the boustrophedon saves redundant lanes along
walls, and counting it in M lets backtracking see past the band the boundary mode swept.
The robot knows exactly where its disc went (its own poses), so this uses nothing but
odometry. A square fully swept holds no obstacle, so its centre is a valid position.

The cells on the obstacle side of a closed loop are known blocked by the same reasoning.
"""

from __future__ import annotations

import math

import numpy as np

from btheta_daemon.coverage.model_m import Cell
from btheta_daemon.coverage.robot import Robot


def mark_swept_cells(robot: Robot) -> int:
    """Add to M every cell near the new boundary sweep whose whole square the robot's own
    record (SweptMap) shows swept, and the disc centred in it too (with a raster cell
    to spare, so that its centre is a valid position); returns how many. Consumes
    robot.boundary_segments."""
    segs = robot.boundary_segments
    if not segs:
        return 0
    robot.boundary_segments = []
    m = robot.m
    d = m.cell_size
    candidates: set[Cell] = set()
    for x0, y0, x1, y1 in segs:
        n = max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / (0.5 * d)))
        for k in range(n + 1):
            ci, cj = m.cell_at(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n)
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    candidates.add((ci + di, cj + dj))
    added = 0
    for cell in sorted(candidates - m.covered):
        centre = m.centre(cell)
        if robot.swept.square_swept(*centre, 0.5 * d) and robot.swept.disc_swept(
                *centre, 0.5 * d):
            m.add(cell)
            added += 1
    return added


def points_in_polygon(px: np.ndarray, py: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd test of each point against the closed polygon (rows x, y): a point is
    inside when an odd number of edges cross the ray from it towards +x."""
    flat_x, flat_y = px.ravel(), py.ravel()
    crossings = np.zeros(flat_x.shape, dtype=np.int64)
    xa, ya = poly[:, 0], poly[:, 1]
    xb, yb = np.roll(xa, -1), np.roll(ya, -1)
    keep = ya != yb
    xa, ya, xb, yb = xa[keep], ya[keep], xb[keep], yb[keep]
    # Points of one y share the edges that cross their row and where: one scanline each,
    # its crossings sorted, counts the crossings right of every point on it at once.
    rows, row_of = np.unique(flat_y, return_inverse=True)
    order = np.argsort(row_of, kind="stable")
    starts = np.searchsorted(row_of[order], np.arange(rows.size + 1))
    for k, y in enumerate(rows):
        crosses = (y < ya) != (y < yb)
        x0, y0, x1, y1 = xa[crosses], ya[crosses], xb[crosses], yb[crosses]
        xc = np.sort(x0 + (y - y0) * (x1 - x0) / (y1 - y0))
        members = order[starts[k]:starts[k + 1]]
        crossings[members] = xc.size - np.searchsorted(xc, flat_x[members], side="right")
    inside: np.ndarray = (crossings % 2 == 1).reshape(px.shape)
    return inside


def mark_obstacle_cells(robot: Robot, points: list[tuple[float, float]], mode: str) -> int:
    """Mark blocked every uncovered cell whose centre lies on the obstacle side of a closed
    boundary loop: the robot's centre cannot get there (it would have to cross the curve
    its centre followed in contact). Returns how many cells were marked."""
    if len(points) < 3:
        return 0
    m = robot.m
    poly = np.asarray(points, dtype=float)
    area = 0.5 * float(np.sum(poly[:, 0] * np.roll(poly[:, 1], -1)
                              - np.roll(poly[:, 0], -1) * poly[:, 1]))
    obstacle_inside = (area > 0.0) == (mode == "ldbm")
    lo = m.cell_at(float(poly[:, 0].min()), float(poly[:, 1].min()))
    hi = m.cell_at(float(poly[:, 0].max()), float(poly[:, 1].max()))
    ii, jj = np.meshgrid(np.arange(lo[0] - 1, hi[0] + 2), np.arange(lo[1] - 1, hi[1] + 2))
    # Cell centres in the planner frame (a grid laid later has its own origin).
    inside = points_in_polygon(m.origin[0] + ii * m.cell_size, m.origin[1] + jj * m.cell_size,
                               poly)
    blocked = inside if obstacle_inside else ~inside
    marked = 0
    for i, j in zip(ii[blocked].tolist(), jj[blocked].tolist(), strict=True):
        if not m.is_covered((i, j)) and (i, j) not in m.blocked:
            m.mark_blocked((i, j))
            marked += 1
    return marked


def loop_is_consistent(robot: Robot, points: list[tuple[float, float]], mode: str) -> bool:
    """Whether a closed loop's claim agrees with where the robot has been: a loop with the
    obstacle outside (an enclosing wall) must hold every cell centre of M the robot stood
    on. A small loop closed in a pocket off a passage would otherwise declare the whole
    workspace behind it an obstacle."""
    if len(points) < 3:
        return False
    poly = np.asarray(points, dtype=float)
    area = 0.5 * float(np.sum(poly[:, 0] * np.roll(poly[:, 1], -1)
                              - np.roll(poly[:, 0], -1) * poly[:, 1]))
    if (area > 0.0) == (mode == "ldbm"):
        return True
    m = robot.m
    cells = np.asarray(sorted(m.covered), dtype=float).reshape(-1, 2)
    px = m.origin[0] + cells[:, 0] * m.cell_size
    py = m.origin[1] + cells[:, 1] * m.cell_size
    return bool(points_in_polygon(px, py, poly).all())
