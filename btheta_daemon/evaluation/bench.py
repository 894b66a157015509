"""The benchmark: each planner on each map, judged on the true trajectory (section 4.2).

B-Theta* and BA* run online against the ideal executor (the paper's simulation); BCD plans
offline on the known map. Every run's centre path is judged with the geometry of
judging-coverage.md. Planner CPU time is `time.process_time` around the planner's own calls
only (the executor's geometry and the judge are not counted); BCD's includes computing its
configuration space. Results are frozen dataclasses that serialise to JSON.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy import ndimage

from btheta_daemon.coverage.actions import Finished
from btheta_daemon.coverage.bcd import bcd_coverage
from btheta_daemon.coverage.bcd_grid import BoolGrid
from btheta_daemon.coverage.params import DEFAULT_DIAMETER, PlannerParams, PlannerStats
from btheta_daemon.coverage.planner import BThetaPlanner
from btheta_daemon.errors import BthetaError
from btheta_daemon.evaluation.centres import valid_centres
from btheta_daemon.evaluation.draw import CoverageMasks
from btheta_daemon.evaluation.trace import Point, Trace
from btheta_daemon.pose import Pose
from btheta_daemon.sim.errors import MapError
from btheta_daemon.sim.executor import IdealExecutor
from btheta_daemon.sim.geometry import Clearance
from btheta_daemon.sim.judge import CoverageReport, judge
from btheta_daemon.sim.world import WorldMap

PlannerName = Literal["btheta", "ba", "bcd"]
PLANNERS: tuple[PlannerName, ...] = ("btheta", "ba", "bcd")
DEFAULT_RADIUS = DEFAULT_DIAMETER / 2
# A run that has not finished after this many actions is cut (and reported as such); a
# paper-sized map takes tens of thousands.
DEFAULT_MAX_ACTIONS = 400_000


class BenchError(BthetaError):
    """A bench run that cannot be measured as asked."""


@dataclass(frozen=True)
class RunResult:
    """The figures of one planner on one map; lengths in robot diameters d unless _m."""

    map: str
    planner: PlannerName
    start: tuple[float, float, float]
    coverage: float
    coverage_allowance: float
    accessible_area_m2: float
    path_length_d: float
    boustrophedon_d: float
    boundary_d: float
    backtracking_d: float
    regions: int
    efficiency: float
    max_penetration_m: float
    cpu_s: float
    expansions: int | None
    single_goal_expansions: int | None
    actions: int
    finished: bool

    @property
    def expansions_ratio(self) -> float | None:
        """Multi-goal Theta* expansions over those of the k single-goal searches."""
        if not self.expansions or not self.single_goal_expansions:
            return None
        return self.expansions / self.single_goal_expansions

    def to_json(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["expansions_ratio"] = self.expansions_ratio
        return data

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> RunResult:
        """The result to_json wrote (KeyError or TypeError when data is not one)."""
        fields = {f.name: data[f.name] for f in dataclasses.fields(cls)}
        fields["start"] = tuple(fields["start"])
        return cls(**fields)


@dataclass(frozen=True, eq=False)
class Run:
    """A result with what is needed to draw it: the trace, S_i / E_i, the judge's masks."""

    result: RunResult
    trace: Trace
    starts: tuple[Point, ...]
    ends: tuple[Point, ...]
    report: CoverageReport

    @property
    def masks(self) -> CoverageMasks:
        return CoverageMasks(covered=self.report.covered, accessible=self.report.accessible)


@dataclass(frozen=True)
class _Raw:
    trace: Trace
    starts: tuple[Point, ...]
    ends: tuple[Point, ...]
    regions: int
    cpu_s: float
    expansions: int | None
    single_goal_expansions: int | None
    actions: int
    finished: bool


def _online(world: WorldMap, start: Pose, algorithm: Literal["btheta", "ba"], seed: int,
            radius: float, clearance: Clearance, compare: bool, max_actions: int) -> _Raw:
    params = PlannerParams(diameter=2 * radius, algorithm=algorithm, max_actions=max_actions)
    executor = IdealExecutor(world, start, radius, clearance)
    planner = BThetaPlanner(params, seed)
    cpu = time.process_time()
    action = planner.first_action()
    spent = time.process_time() - cpu
    actions = 0
    while not isinstance(action, Finished):
        observation = executor.execute(action)
        actions += 1
        cpu = time.process_time()
        action = planner.step(observation)
        spent += time.process_time() - cpu
    stats = planner.stats
    single = None
    if compare and algorithm == "btheta":
        single = _single_goal_expansions(world, start, params, seed, clearance)
    ox, oy = executor.origin
    trace = Trace(points=tuple(executor.trajectory), kinds=tuple(executor.kinds))
    return _Raw(trace=trace,
                starts=tuple((x + ox, y + oy) for x, y in stats.starting_points),
                ends=tuple((x + ox, y + oy) for x, y in stats.ending_points),
                regions=stats.regions, cpu_s=spent, expansions=stats.expansions,
                single_goal_expansions=single, actions=actions,
                finished=not stats.truncated)


def _single_goal_expansions(world: WorldMap, start: Pose, params: PlannerParams, seed: int,
                            clearance: Clearance) -> int:
    """The same (deterministic) run again, with the k single-goal searches at each ending
    point counted too; a second pass so they do not inflate the timed run."""
    params = dataclasses.replace(params, compare_single_goal=True)
    stats = _drive(world, start, params, seed, clearance)
    return stats.single_goal_expansions


def _drive(world: WorldMap, start: Pose, params: PlannerParams, seed: int,
           clearance: Clearance) -> PlannerStats:
    executor = IdealExecutor(world, start, params.radius, clearance)
    planner = BThetaPlanner(params, seed)
    action = planner.first_action()
    while not isinstance(action, Finished):
        action = planner.step(executor.execute(action))
    return planner.stats


def _offline(world: WorldMap, start: Pose, radius: float, clearance: Clearance) -> _Raw:
    def travel(x: float, y: float, heading: float, limit: float) -> float:
        return clearance.free_travel(x, y, heading, limit, radius)

    cpu = time.process_time()
    grid = valid_centres(world, radius)
    plan = bcd_coverage(grid, (start.x, start.y), radius, travel=travel)
    spent = time.process_time() - cpu
    trace = Trace(points=plan.points, kinds=plan.kinds)
    return _Raw(trace=trace, starts=plan.starts, ends=plan.ends, regions=plan.cells,
                cpu_s=spent, expansions=None, single_goal_expansions=None, actions=0,
                finished=True)


def run_planner(world: WorldMap, planner: PlannerName, start: Pose, *, seed: int = 0,
                radius: float = DEFAULT_RADIUS, compare: bool = True,
                max_actions: int = DEFAULT_MAX_ACTIONS,
                clearance: Clearance | None = None, accessible: BoolGrid | None = None,
                repeat: int = 1) -> Run:
    """One planner on one map from start, judged; online runs stop after max_actions.

    clearance and accessible (the judge's accessible_mask for this start) may be cached by
    a caller running several planners on one map. With repeat > 1 the planner runs that
    many times and its CPU time is the least of them (a busy host only ever adds time);
    every run must drive the same path, else BenchError."""
    if repeat < 1:
        raise BenchError(f"repeat must be at least 1, got {repeat}")
    clearance = clearance if clearance is not None else Clearance(world)
    raw = _raw(world, planner, start, seed, radius, clearance, compare, max_actions)
    for k in range(2, repeat + 1):
        again = _raw(world, planner, start, seed, radius, clearance, False, max_actions)
        if again.trace != raw.trace:
            raise BenchError(f"map {world.name}: {planner} drove another path on run {k} "
                             f"of {repeat} from the same start and seed")
        raw = dataclasses.replace(raw, cpu_s=min(raw.cpu_s, again.cpu_s))
    report = judge(world, np.asarray(raw.trace.points, dtype=float), (start.x, start.y),
                   radius, accessible=accessible, clearance=clearance)
    d = 2 * radius
    result = RunResult(
        map=world.name, planner=planner, start=(start.x, start.y, start.theta),
        coverage=report.coverage, coverage_allowance=report.coverage_allowance,
        accessible_area_m2=report.accessible_m2, path_length_d=raw.trace.length() / d,
        boustrophedon_d=raw.trace.length("boustrophedon") / d,
        boundary_d=raw.trace.length("boundary") / d,
        backtracking_d=raw.trace.length("backtracking") / d, regions=raw.regions,
        efficiency=report.efficiency, max_penetration_m=report.max_penetration_m,
        cpu_s=raw.cpu_s, expansions=raw.expansions,
        single_goal_expansions=raw.single_goal_expansions, actions=raw.actions,
        finished=raw.finished)
    return Run(result=result, trace=raw.trace, starts=raw.starts, ends=raw.ends,
               report=report)


def _raw(world: WorldMap, planner: PlannerName, start: Pose, seed: int, radius: float,
         clearance: Clearance, compare: bool, max_actions: int) -> _Raw:
    if planner == "bcd":
        return _offline(world, start, radius, clearance)
    return _online(world, start, planner, seed, radius, clearance, compare, max_actions)


def default_start(world: WorldMap, radius: float, seed: int) -> Pose:
    """The map's own start, else a valid centre picked with the seed in the largest free
    component (the paper places the robot randomly in the accessible area)."""
    if world.start is not None:
        return world.start
    grid = valid_centres(world, radius, k=1)
    labels, count = ndimage.label(grid.valid)
    if count == 0:
        raise MapError(f"map {world.name}: a robot of radius {radius} m fits nowhere")
    sizes = np.bincount(labels.ravel())[1:]
    ys, xs = np.nonzero(labels == 1 + int(np.argmax(sizes)))
    k = int(np.random.default_rng(seed).integers(xs.size))
    x, y = grid.point((int(xs[k]), int(ys[k])))
    return Pose(x, y, 0.0)


@dataclass(frozen=True)
class PlannerSummary:
    """Medians over the maps of one planner."""

    planner: PlannerName
    runs: int
    coverage: float
    coverage_allowance: float
    efficiency: float
    path_length_d: float
    cpu_s: float
    expansions_ratio: float | None


def summarise(results: Sequence[RunResult]) -> list[PlannerSummary]:
    """Per-planner medians, in the order of PLANNERS."""
    out = []
    for planner in PLANNERS:
        mine = [r for r in results if r.planner == planner]
        if not mine:
            continue
        ratios = [r.expansions_ratio for r in mine if r.expansions_ratio is not None]
        out.append(PlannerSummary(
            planner=planner, runs=len(mine),
            coverage=_median([r.coverage for r in mine]),
            coverage_allowance=_median([r.coverage_allowance for r in mine]),
            efficiency=_median([r.efficiency for r in mine]),
            path_length_d=_median([r.path_length_d for r in mine]),
            cpu_s=_median([r.cpu_s for r in mine]),
            expansions_ratio=_median(ratios) if ratios else None))
    return out


def _median(values: Sequence[float]) -> float:
    return float(np.median(values)) if values else math.nan
