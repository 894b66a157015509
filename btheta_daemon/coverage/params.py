"""The planner's parameters and the statistics it reports."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

Algorithm = Literal["btheta", "ba"]

# Section 5: the iRobot Create is 0.34 m across (Create 2; the paper's Create is 0.3 m).
DEFAULT_DIAMETER = 0.34
# Degrees the boundary follower turns per probe; the paper gives no value (its flowchart is
# lost), 5 degrees is small enough for the sub-pixel band of judging-coverage.md.
DEFAULT_TURN_STEP_DEG = 5.0


@dataclass(frozen=True, slots=True)
class PlannerParams:
    """What the planner needs to know about the robot and which variant to run.

    diameter: robot diameter d (metres), the side of M's cells (section 3.2.2).
    boundary_turn_step: degrees per turn of the boundary follower (Algorithm 1).
    algorithm: "btheta" (B-Theta*) or "ba" (BA*: no boundary mode, k single-goal searches).
    max_actions: safety cap; the planner finishes (stats.truncated) when it is reached.
    compare_single_goal: also run the k single-goal searches BA* would need at each ending
        point, to report their expansions next to multi-goal Theta* (costs time).
    boundary_cells: count the cells the boundary mode swept completely as covered in M.
        Off by default: measured on the bench maps with the touch-tight follower it makes
        lanes stop a cell short of the walls, in more regions, and lengthens the path
        (median efficiency 0.495 on, 0.527 off, coverage the same).
    boundary_bias: degrees the follower heads away from its tangent estimate so that a
        straight drive along a wall leaves it by a hair instead of grazing it.
    max_boundary_diameters: one boundary loop gives up after this many diameters of travel.
    gap_sweep: after the last region, drive onto every patch the robot's own record says no
        motion swept (coverage/gaps.py); beyond the paper.
    loop_cells: after a boundary loop closes, mark blocked the cells whose centres lie on
        its obstacle side, so the boustrophedon does not bump into what it already knows.
    short_probes: the drive on past a lane's end that sweeps the scallops before a wall
        (boustrophedon._probe) goes only as far as the floor left there needs
        (boustrophedon.reach_into) where the rest is swept or a closed loop's obstacle,
        not on to contact, which sweeps the boundary mode's band again; beyond the paper.
    frontiers: once a boundary follow has given up or stopped on a known boundary, the
        gap sweep also explores the edges of unswept floor where the robot never touched
        anything (gaps.find_frontiers): with no loop closed round it, the floor behind a
        passage M's lattice could not enter is otherwise never found; beyond the paper.
    """

    diameter: float = DEFAULT_DIAMETER
    boundary_turn_step: float = DEFAULT_TURN_STEP_DEG
    algorithm: Algorithm = "btheta"
    max_actions: int = 2_000_000
    compare_single_goal: bool = False
    boundary_cells: bool = False
    boundary_bias: float = 0.5
    max_boundary_diameters: float = 20_000.0
    gap_sweep: bool = True
    loop_cells: bool = True
    short_probes: bool = True
    frontiers: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.diameter) and self.diameter > 0.0):
            raise ValueError(f"robot diameter {self.diameter} m must be > 0")
        if not 0.0 < self.boundary_turn_step <= 45.0:
            raise ValueError(f"boundary turn step {self.boundary_turn_step} deg must be "
                             "in (0, 45]")
        if self.algorithm not in ("btheta", "ba"):
            raise ValueError(f"algorithm {self.algorithm!r} is not 'btheta' or 'ba'")
        if self.max_actions < 1:
            raise ValueError(f"max_actions {self.max_actions} must be >= 1")
        if not 0.0 <= self.boundary_bias < self.boundary_turn_step:
            raise ValueError(f"boundary bias {self.boundary_bias} deg must be in "
                             "[0, boundary_turn_step)")

    @property
    def radius(self) -> float:
        return self.diameter / 2.0


@dataclass(slots=True)
class StatsAccumulator:
    """The running counters behind PlannerStats (mutable; the planner owns it)."""

    regions: int = 0
    starting_points: list[tuple[float, float]] = field(default_factory=list)
    ending_points: list[tuple[float, float]] = field(default_factory=list)
    path_length: dict[str, float] = field(default_factory=lambda: {
        "boustrophedon": 0.0, "boundary": 0.0, "backtracking": 0.0})
    searches: int = 0
    expansions: int = 0
    los_checks: int = 0
    single_goal_expansions: int = 0
    single_goal_los_checks: int = 0
    boundary_loops: int = 0
    boundary_aborts: int = 0
    boundary_stops: int = 0
    actions: int = 0
    truncated: bool = False
    gap_visits: int = 0
    frontier_visits: int = 0

    def freeze(self, cells: int, blocked: int, boundary_squares: int) -> PlannerStats:
        return PlannerStats(
            regions=self.regions, starting_points=tuple(self.starting_points),
            ending_points=tuple(self.ending_points),
            path_length=tuple(sorted(self.path_length.items())), searches=self.searches,
            expansions=self.expansions, los_checks=self.los_checks,
            single_goal_expansions=self.single_goal_expansions,
            single_goal_los_checks=self.single_goal_los_checks,
            boundary_loops=self.boundary_loops, boundary_aborts=self.boundary_aborts,
            actions=self.actions, truncated=self.truncated, gap_visits=self.gap_visits,
            cells=cells, blocked=blocked,
            boundary_squares=boundary_squares, boundary_stops=self.boundary_stops,
            frontier_visits=self.frontier_visits)


@dataclass(frozen=True, slots=True)
class PlannerStats:
    """What the planner did: regions, S_i / E_i points (planner frame), path length by kind
    (metres, as the planner saw it), search effort (multi-goal, and the k single-goal
    searches when compare_single_goal asked), boundary loops, actions, model sizes."""

    regions: int
    starting_points: tuple[tuple[float, float], ...]
    ending_points: tuple[tuple[float, float], ...]
    path_length: tuple[tuple[str, float], ...]
    searches: int
    expansions: int
    los_checks: int
    single_goal_expansions: int
    single_goal_los_checks: int
    boundary_loops: int
    boundary_aborts: int
    actions: int
    truncated: bool
    gap_visits: int
    cells: int
    blocked: int
    boundary_squares: int
    # Follows stopped because they ran along a boundary an earlier follow covered.
    boundary_stops: int = 0
    # Frontiers the gap sweep explored (gap_sweep.GapSweep._explore).
    frontier_visits: int = 0

    def length(self, kind: str) -> float:
        """The path length of one motion kind (metres)."""
        return dict(self.path_length).get(kind, 0.0)

    @property
    def total_length(self) -> float:
        return sum(value for _, value in self.path_length)
