"""Backtracking's fallback: walk from cell to cell of M when a Theta* segment bumped.

A bump on a line of sight through M means the disc's swept band left M somewhere; moves
between neighbouring cells of M are the safest the robot knows (it made them or their like
while covering). A breadth-first search over M gives the walk; a step that bumps is
remembered and the walk is searched again without it, and a cell whose centre the disc
bumped just short of is left out of the rest of the walk.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Set

from btheta_daemon.coverage.actions import Bumped
from btheta_daemon.coverage.model_m import Cell, ModelM
from btheta_daemon.coverage.robot import Behaviour, Robot

# Orthogonal steps first: they are the moves the boustrophedon makes most.
WALK_OFFSETS: tuple[Cell, ...] = (
    (1, 0), (0, 1), (-1, 0), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1),
)
# Give up after this many bumped steps in one walk.
MAX_BUMPS = 32
# A bump this close (diameters) to a cell's centre finds the centre itself out of reach.
OUT_OF_REACH_DIAMETERS = 0.25


def grid_path(model: ModelM, start: Cell, goal: Cell, bad: set[tuple[Cell, Cell]],
              corner_cutting: bool = False, avoid: Set[Cell] = frozenset()
              ) -> list[Cell] | None:
    """The shortest 8-connected walk over M through no cell of avoid (diagonals only past
    covered cells, unless corner_cutting allows them past any)."""
    previous: dict[Cell, Cell] = {start: start}
    queue = deque([start])
    while queue:
        cell = queue.popleft()
        if cell == goal:
            path = [cell]
            while path[-1] != start:
                path.append(previous[path[-1]])
            return path[::-1]
        for di, dj in WALK_OFFSETS:
            nb = (cell[0] + di, cell[1] + dj)
            if nb in previous or nb in avoid or nb not in model or (cell, nb) in bad:
                continue
            if di and dj and not corner_cutting and ((cell[0] + di, cell[1]) not in model
                              or (cell[0], cell[1] + dj) not in model):
                continue
            previous[nb] = cell
            queue.append(nb)
    return None


def walk_cells(robot: Robot, start: Cell, goal: Cell) -> Behaviour[Cell]:
    """Walk from start's centre to goal's; returns the cell the robot ends in."""
    bad: set[tuple[Cell, Cell]] = set()
    # Cells whose centre the disc bumped just short of: where the walk cannot stand.
    avoid: set[Cell] = set()
    cell = start
    for _ in range(MAX_BUMPS):
        path = grid_path(robot.m, cell, goal, bad, avoid=avoid)
        if path is None:
            # M may join only corner to corner (the robot did cross there diagonally, or a
            # boundary sweep filled the cells); try it, a bump rules the step out.
            path = grid_path(robot.m, cell, goal, bad, corner_cutting=True, avoid=avoid)
        if path is None:
            return cell
        for nxt in path[1:]:
            centre = robot.m.centre(nxt)
            obs = yield from robot.drive_to(centre, "backtracking")
            if isinstance(obs, Bumped):
                bad.add((cell, nxt))
                bad.add((nxt, cell))
                if math.dist(robot.xy, centre) <= OUT_OF_REACH_DIAMETERS * robot.params.diameter:
                    _out_of_reach(robot.m, nxt, avoid)
                yield from robot.drive_to(robot.m.centre(cell), "backtracking")
                if nxt == goal and nxt in avoid:
                    # As near the goal as the disc gets: no other way in gets nearer.
                    return cell
                break
            cell = nxt
        else:
            return cell
    return cell


def _out_of_reach(model: ModelM, cell: Cell, avoid: set[Cell]) -> None:
    """The disc touched something just short of cell's centre (odometry drifts: the floor
    was recorded where the robot cannot get back to). Every other way into the cell ends
    there too, so the walk goes round it; a cell only swept before its grid (never stood
    on) is out of reach for every walk and search from now on. A cell the robot did stand
    on stays in M: the bump may be drift of the moment."""
    avoid.add(cell)
    if cell not in model.covered:
        model.mark_blocked(cell, touched=True)
