"""B-Theta* (Algorithm 3) and BA* as one sans-IO planner: actions out, observations in.

The robot performs a boustrophedon motion until an ending point, computes the backtracking
list L (eq. 8) on M, plans the shortest backtracking path to the nearest point of L with
multi-goal Theta* (eqs. 9-11; BA*: k single-goal searches, the shortest kept), follows it,
leaves the starting point by eq. 14, and repeats until L is empty.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import pairwise

from btheta_daemon.coverage.actions import Action, Bumped, Finished, Observation, Rotate
from btheta_daemon.coverage.backtracking import backtracking_list, start_directions
from btheta_daemon.coverage.boustrophedon import Mover, boustrophedon
from btheta_daemon.coverage.errors import NoPathError, PlanningError
from btheta_daemon.coverage.gap_sweep import GapSweep
from btheta_daemon.coverage.model_m import Cell, ModelM, step
from btheta_daemon.coverage.params import PlannerParams, PlannerStats
from btheta_daemon.coverage.robot import Behaviour, PlanningAborted, Robot
from btheta_daemon.coverage.sweep_cells import mark_obstacle_cells, mark_swept_cells
from btheta_daemon.coverage.theta_star import SearchResult, single_goal_searches, theta_star
from btheta_daemon.coverage.walk import walk_cells

# Nearest covered cells tried when the robot must get back onto the grid.
RECENTRE_TRIES = 8
# Getting back onto the grid along a trail longer than this many cells, the robot leaves
# the trail for a covered cell whose centre is within SHORTCUT_CELLS cells of it.
SHORTCUT_MIN_CELLS = 3.0
SHORTCUT_CELLS = 0.6
# The first action turns the robot north, the direction the first boustrophedon starts in.
INITIAL_HEADING = math.pi / 2


class BThetaPlanner:
    """The planner; drive it with first_action() then step(observation) until Finished."""

    def __init__(self, params: PlannerParams, seed: int) -> None:
        self.params = params
        self.seed = seed
        self._robot = Robot(params, seed)
        self._mover = Mover(self._robot, boundary=params.algorithm == "btheta",
                            on_boundary_done=self._boundary_done)
        self._unreachable: set[Cell] = set()
        self._last_loop: object = None
        self._behaviour = self._run()
        self._started = False
        self._finished = False

    @property
    def stats(self) -> PlannerStats:
        r = self._robot
        return r.stats.freeze(cells=len(r.m.covered), blocked=len(r.m.blocked),
                              boundary_squares=len(r.b))

    @property
    def finished(self) -> bool:
        return self._finished

    @property
    def mover(self) -> Mover:
        return self._mover

    @property
    def robot(self) -> Robot:
        """The planner's memory (read-only use: drawing, tests)."""
        return self._robot

    def first_action(self) -> Action:
        if self._started:
            raise PlanningError("first_action() was already called; send observations "
                                "with step()")
        self._started = True
        return self._resume(None)

    def step(self, observation: Observation) -> Action:
        if not self._started:
            raise PlanningError("call first_action() before step()")
        if self._finished:
            return Finished()
        return self._resume(observation)

    def _resume(self, observation: Observation | None) -> Action:
        try:
            if observation is None:
                return next(self._behaviour)
            return self._behaviour.send(observation)
        except (StopIteration, PlanningAborted):
            self._finished = True
            return Finished()

    # --- Algorithm 3 -------------------------------------------------------------------
    def _run(self) -> Behaviour[None]:
        robot = self._robot
        robot.stats.actions += 1
        obs = yield Rotate(INITIAL_HEADING, "boustrophedon")
        robot.pose = obs.pose
        cell = robot.cell()
        robot.m.add(cell)
        robot.stats.regions += 1
        robot.stats.starting_points.append(robot.m.centre(cell))
        end = yield from boustrophedon(robot, self._mover, cell)
        end = yield from self.cover(end)
        if self.params.gap_sweep:
            yield from GapSweep(self).run(end)

    def cover(self, end: Cell) -> Behaviour[Cell]:
        """Algorithm 3 from an ending point until no backtracking point is left."""
        robot = self._robot
        while True:
            robot.stats.ending_points.append(robot.m.centre(end))
            goals = [g for g in backtracking_list(robot.m) if g not in self._unreachable]
            if not goals:
                # Eq. 7 keeps only region corners; before giving up, any cell of M with a
                # neighbour nothing has explained (neither visited nor bumped) is a
                # backtracking point, as section 3.3.1 first defines them.
                goals = [g for g in self._frontier() if g not in self._unreachable]
            if not goals:
                return end
            end = yield from self.recentre(end)
            result = self.search(end, goals)
            if result is None:
                return end
            here = yield from self.backtrack(end, result)
            end = yield from self.start_region(here)

    def recentre(self, cell: Cell) -> Behaviour[Cell]:
        """Make sure the robot stands on a cell of M (after a recovery left it off the
        grid): drive to the nearest covered cell it can reach."""
        robot = self._robot
        m = robot.m
        if cell in m.covered and math.dist(robot.xy, m.centre(cell)) <= 1e-6:
            return cell
        trail = robot.trail
        shortcut = _trail_shortcut(m, trail)
        if shortcut is not None:
            # Back the way it came until a covered cell is close by (the trail may be a
            # whole boundary loop long), then straight onto it.
            k, target = shortcut
            yield from robot.follow(trail[-2:k - 1 if k > 0 else None:-1], "backtracking")
            obs = yield from robot.drive_to(m.centre(target), "backtracking")
            if not isinstance(obs, Bumped):
                return target
            yield from robot.drive_to(trail[k], "backtracking")
            trail = trail[:k + 1]
        if len(trail) >= 2:
            # Back the way it came to the last cell centre it stood on: all swept free.
            start = trail[0]
            yield from robot.follow(trail[-2::-1], "backtracking")
            back = m.cell_at(*start)
            if back in m.covered and math.dist(robot.xy, m.centre(back)) <= 1e-6:
                return back
        x, y = robot.xy
        near = sorted(m.covered, key=lambda c: math.dist(m.centre(c), (x, y)))[:RECENTRE_TRIES]
        for candidate in near:
            obs = yield from robot.drive_to(m.centre(candidate), "backtracking")
            if not isinstance(obs, Bumped):
                return candidate
            yield from robot.drive_to((x, y), "backtracking")
        return cell

    def search(self, start: Cell, goals: Sequence[Cell]) -> SearchResult | None:
        m, stats = self._robot.m, self._robot.stats
        if start not in m:
            return None
        stats.searches += 1
        search = single_goal_searches if self.params.algorithm == "ba" else theta_star
        passable = m.passable
        try:
            result = search(passable, start, goals, cell_size=m.cell_size)
        except NoPathError:
            try:
                result = search(passable, start, goals, cell_size=m.cell_size,
                                corner_cutting=True)
            except NoPathError:
                self._unreachable.update(goals)
                return None
        stats.expansions += result.expansions
        stats.los_checks += result.los_checks
        if self.params.compare_single_goal:
            if self.params.algorithm == "ba":
                single = result
            else:
                try:
                    single = single_goal_searches(passable, start, goals,
                                                  cell_size=m.cell_size, corner_cutting=True)
                except NoPathError:
                    single = result
            stats.single_goal_expansions += single.expansions
            stats.single_goal_los_checks += single.los_checks
        return result

    def backtrack(self, start: Cell, result: SearchResult) -> Behaviour[Cell]:
        """Follow the Theta* path; after a bump, walk cell by cell instead."""
        robot = self._robot
        points = [robot.m.centre(c) for c in result.path[1:]]
        if not points:
            return start
        origin = robot.xy
        obs = yield from robot.follow(points, "backtracking")
        if not isinstance(obs, Bumped):
            return result.goal
        back = _segment_start([origin, *points], robot.xy)
        yield from robot.drive_to(back, "backtracking")
        here = robot.m.cell_at(*back)
        reached = yield from walk_cells(robot, here, result.goal)
        if reached != result.goal:
            self._unreachable.add(result.goal)
        return reached

    def start_region(self, cell: Cell) -> Behaviour[Cell]:
        """Eq. 14: leave the starting point N or S, else by the priority lists."""
        robot = self._robot
        while True:
            names = start_directions(robot.m, cell)
            if not names:
                return cell
            name = names[0]
            if (yield from self._mover.move(cell, step(cell, name), "boustrophedon")):
                robot.stats.regions += 1
                robot.stats.starting_points.append(robot.m.centre(cell))
                vertical = name if name in ("N", "S") else "N"
                return (yield from boustrophedon(robot, self._mover, step(cell, name),
                                                 vertical))

    def _frontier(self) -> list[Cell]:
        """Cells of M with a neighbour that is neither covered nor known blocked, nor
        beyond a followed boundary (a wall no closed loop claimed would otherwise make
        every cell along it a one-cell region)."""
        m = self._robot.m
        memory = self._mover.memory
        return [c for c in m.order if c not in m.settled
                and any(not m.is_blocked(nb) and not memory.beyond(*m.centre(nb))
                        for _, nb in m.neighbours(c))]

    def _boundary_done(self) -> None:
        robot = self._robot
        if robot.loops and robot.loops[-1] is not self._last_loop:
            self._last_loop = robot.loops[-1]
            if self.params.loop_cells:
                mark_obstacle_cells(robot, *robot.loops[-1])
        if self.params.boundary_cells:
            mark_swept_cells(robot)


def _trail_shortcut(model: ModelM, trail: list[tuple[float, float]]
                    ) -> tuple[int, Cell] | None:
    """Going back along the trail from its end, the first trail point (its index) with a
    covered cell's centre within SHORTCUT_CELLS cells, and that cell; None when the trail
    is short anyway or passes none before its start."""
    length = sum(math.dist(a, b) for a, b in pairwise(trail))
    if length <= SHORTCUT_MIN_CELLS * model.cell_size:
        return None
    reach = SHORTCUT_CELLS * model.cell_size
    for k in range(len(trail) - 1, 0, -1):
        x, y = trail[k]
        ci, cj = model.cell_at(x, y)
        near = [(math.dist(model.centre(c), (x, y)), c)
                for c in ((ci + di, cj + dj) for di in (-1, 0, 1) for dj in (-1, 0, 1))
                if c in model.covered]
        near = [item for item in near if item[0] <= reach]
        if near:
            return k, min(near)[1]
    return None


def _segment_start(points: Sequence[tuple[float, float]], here: tuple[float, float]
                   ) -> tuple[float, float]:
    """The first point of the polyline segment nearest to here (where a bump stopped)."""
    best, best_d = points[0], math.inf
    for a, b in pairwise(points):
        ax, ay = b[0] - a[0], b[1] - a[1]
        length2 = ax * ax + ay * ay
        u = 0.0 if length2 == 0.0 else max(0.0, min(1.0, (
            (here[0] - a[0]) * ax + (here[1] - a[1]) * ay) / length2))
        d = math.dist(here, (a[0] + u * ax, a[1] + u * ay))
        if d < best_d:
            best, best_d = a, d
    return best
