"""Whole runs of BThetaPlanner (Algorithm 3) on the ideal executor, judged like the bench."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from btheta_daemon.coverage.actions import Completed, Finished, Rotate
from btheta_daemon.coverage.errors import PlanningError
from btheta_daemon.coverage.params import PlannerParams
from btheta_daemon.coverage.planner import BThetaPlanner
from btheta_daemon.pose import Pose
from btheta_daemon.sim.executor import IdealExecutor, run_ideal
from btheta_daemon.sim.geometry import Clearance
from btheta_daemon.sim.judge import judge
from btheta_daemon.sim.world import WorldMap, load_map
from tests.coverage.worlds import RADIUS, room

BOX_ROOM = room(3.0, 3.0, boxes=[(1.2, 1.2, 1.8, 1.8)])
START = Pose(0.5, 0.5, 0.0)
PARAMS = PlannerParams(diameter=2 * RADIUS)


def test_first_action_turns_north_and_protocol_is_enforced() -> None:
    planner = BThetaPlanner(PARAMS, seed=0)
    with pytest.raises(PlanningError):
        planner.step(Completed(Pose(0.0, 0.0, 0.0)))
    action = planner.first_action()
    assert action == Rotate(math.pi / 2, "boustrophedon")
    with pytest.raises(PlanningError):
        planner.first_action()


def test_box_room_is_covered_completely() -> None:
    run = run_ideal(BOX_ROOM, START, PARAMS, seed=1)
    assert run.finished and not run.stats.truncated
    report = judge(BOX_ROOM, run.trajectory, (START.x, START.y), RADIUS)
    assert report.coverage >= 0.995
    assert report.coverage_allowance >= 0.999
    assert report.max_penetration_m <= 1e-9
    assert report.efficiency >= 0.5
    # Both modes were used: the outer wall and the box were followed.
    assert run.stats.boundary_loops >= 2
    assert {"boustrophedon", "boundary"} <= set(run.kinds)
    assert run.stats.regions >= 1
    assert len(run.stats.ending_points) >= 1


@pytest.mark.parametrize("passage", [0.37, 0.42])
def test_a_passage_barely_wider_than_the_robot_is_gone_through(passage: float) -> None:
    """A wall from the north splits the room, leaving a passage a few cm wider than the
    robot by the south wall: M's lattice cannot enter it, the boundary mode squeezes
    through and the gap sweep covers the half behind it."""
    world = room(3.0, 2.0, boxes=[(1.4, 0.02 + passage, 1.6, 2.1)])
    start = Pose(0.5, 1.0, 0.0)
    run = run_ideal(world, start, PARAMS, seed=0, max_actions=40_000)
    assert run.finished
    report = judge(world, run.trajectory, (start.x, start.y), RADIUS)
    assert report.coverage >= 0.99
    assert report.max_penetration_m <= 1e-9


def test_the_half_behind_a_narrow_passage_is_swept_once() -> None:
    """The half M's lattice cannot enter is covered on a grid of its own, once: its lanes
    leave no strip unswept between them, so no second cover follows and the run is hardly
    longer than through a passage the lattice enters (0.55 m). Grids laid where a drive
    onto a patch ended (a raster centre) cost 2.5 times as much."""
    lengths = {}
    for passage in (0.42, 0.55):
        world = room(4.0, 2.0, boxes=[(1.4, 0.02 + passage, 1.6, 2.1)])
        start = Pose(0.5, 1.0, 0.0)
        run = run_ideal(world, start, PARAMS, seed=0, max_actions=40_000)
        report = judge(world, run.trajectory, (start.x, start.y), RADIUS)
        assert report.coverage >= 0.999
        lengths[passage] = report.path_length_d
        assert run.stats.gap_visits == (1 if passage < 0.5 else 0)
        assert run.stats.frontier_visits == 0
    assert lengths[0.42] <= 1.1 * lengths[0.55]


def test_floor_behind_a_narrow_passage_is_found_when_every_follow_gives_up() -> None:
    """Follows capped at two diameters never close, so no loop bounds the half behind the
    0.42 m passage and M's lattice cannot enter it: only exploring the edge of unswept
    floor the robot never touched finds it (37 % covered without)."""
    world = room(4.0, 2.0, boxes=[(1.4, 0.44, 1.6, 2.1)])
    start = Pose(0.5, 1.0, 0.0)
    coverage = {}
    for frontiers in (True, False):
        params = dataclasses.replace(PARAMS, max_boundary_diameters=2.0, frontiers=frontiers)
        run = run_ideal(world, start, params, seed=0, max_actions=100_000)
        assert run.finished and run.stats.boundary_loops == 0
        assert (run.stats.frontier_visits > 0) == frontiers
        report = judge(world, run.trajectory, (start.x, start.y), RADIUS)
        assert report.max_penetration_m <= 1e-9
        coverage[frontiers] = report.coverage
    assert coverage[True] >= 0.99
    assert coverage[False] <= 0.5


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper-300-04", "paper-300-02"])
def test_a_paper_map_whose_follows_all_give_up_is_still_covered(name: str) -> None:
    """Every follow longer than ten diameters given up. paper-300-04: the corner behind
    the ellipse's pinch and the wedge that one unswept patch with the inside of an
    obstacle no loop claimed are found from their edges (80.2 % covered without).
    paper-300-02: the wedge between the T and the west wall, whose frontier's nearest
    point is a mouth the disc does not fit, is entered further along (98.7 % with one
    visit per frontier)."""
    world = load_map(Path(__file__).resolve().parents[2] / "maps" / f"{name}.yaml")
    assert world.start is not None
    params = dataclasses.replace(PARAMS, diameter=0.34, max_boundary_diameters=10.0)
    run = run_ideal(world, world.start, params, seed=0)
    report = judge(world, run.trajectory, (world.start.x, world.start.y), params.radius)
    assert run.finished and run.stats.boundary_loops == 0
    assert report.coverage >= 0.99
    assert report.max_penetration_m <= 1e-9


def test_every_contact_the_robot_records_lies_at_an_obstacle() -> None:
    """The contacts estimated from the bumper side lie within a radius's error of the
    nearest obstacle (they explain frontiers)."""
    planner = BThetaPlanner(PARAMS, seed=1)
    executor = IdealExecutor(BOX_ROOM, START, RADIUS)
    action = planner.first_action()
    while not isinstance(action, Finished):
        action = planner.step(executor.execute(action))
    contacts = np.asarray(planner.robot.contacts)[:, :2] + np.array([START.x, START.y])
    assert len(contacts) > 20
    occupied = (np.argwhere(BOX_ROOM.occupied)[:, ::-1] + 0.5) * BOX_ROOM.resolution
    nearest = np.min(np.hypot(contacts[:, None, 0] - occupied[None, :, 0],
                              contacts[:, None, 1] - occupied[None, :, 1]), axis=1)
    assert nearest.max() <= RADIUS


@pytest.mark.parametrize(("height", "start"), [(2.1, Pose(0.5, 1.0, 0.0)),
                                               (2.0, Pose(0.6, 0.85, 0.0))])
def test_probes_past_a_lane_end_stop_where_the_floor_left_ends(height: float, start: Pose
                                                               ) -> None:
    """In a bare room whose walls lie off M's lattice, the drive on past each lane's end
    (to sweep the scallops before the wall) goes only as far as the unswept floor there
    needs, not on into the band the wall's boundary loop swept: the same coverage for a
    shorter path."""
    world = room(3.0, height)
    reports = {}
    for short in (True, False):
        run = run_ideal(world, start, dataclasses.replace(PARAMS, short_probes=short), seed=0)
        assert run.finished
        reports[short] = judge(world, run.trajectory, (start.x, start.y), RADIUS)
    assert reports[True].coverage >= 0.999
    assert reports[True].coverage >= reports[False].coverage - 1e-4
    assert reports[True].path_length_d <= 0.97 * reports[False].path_length_d
    assert reports[True].max_penetration_m <= 1e-9


def test_a_run_is_deterministic_for_a_seed() -> None:
    a = run_ideal(BOX_ROOM, START, PARAMS, seed=7)
    b = run_ideal(BOX_ROOM, START, PARAMS, seed=7)
    assert np.array_equal(a.trajectory, b.trajectory)
    assert a.kinds == b.kinds
    assert a.stats == b.stats


def test_ba_star_has_no_boundary_mode_and_counts_k_searches() -> None:
    params = PlannerParams(diameter=2 * RADIUS, algorithm="ba", gap_sweep=False)
    run = run_ideal(BOX_ROOM, START, params, seed=1)
    assert run.finished
    assert "boundary" not in run.kinds
    report = judge(BOX_ROOM, run.trajectory, (START.x, START.y), RADIUS)
    # Boustrophedon alone leaves the band along the walls (section 4.2.2).
    assert 0.85 <= report.coverage < 0.99


def test_multi_goal_search_expands_fewer_cells_than_k_searches() -> None:
    params = PlannerParams(diameter=2 * RADIUS, compare_single_goal=True)
    run = run_ideal(BOX_ROOM, START, params, seed=1)
    assert run.stats.searches >= 2
    assert run.stats.single_goal_expansions >= run.stats.expansions > 0


def test_max_actions_caps_a_run() -> None:
    params = PlannerParams(diameter=2 * RADIUS, max_actions=40)
    run = run_ideal(BOX_ROOM, START, params, seed=1)
    assert run.stats.truncated
    assert run.actions <= 40


def test_finished_keeps_answering_finished() -> None:
    planner = BThetaPlanner(PlannerParams(diameter=2 * RADIUS, max_actions=2), seed=0)
    planner.first_action()
    assert isinstance(planner.step(Completed(Pose(0.0, 0.0, math.pi / 2))), Finished)
    assert isinstance(planner.step(Completed(Pose(0.0, 0.0, math.pi / 2))), Finished)


# --- property: random closed workspaces ------------------------------------------------
# The bound is what this planner defends today, with a margin: since the gap sweep goes
# round an obstacle between a small patch and its anchor cell, the worst of 450 random
# rooms (hypothesis seeds 21-23, not derandomized) was 99.87 % strict and 99.97 % with
# the allowance (small patches the disc's corners leave). Penetration and termination are
# exact requirements.
STRICT_BOUND = 0.99
ALLOWANCE_BOUND = 0.995


@st.composite
def workspaces(draw: st.DrawFn) -> tuple[WorldMap, Pose]:
    width = draw(st.floats(2.0, 3.0))
    height = draw(st.floats(2.0, 3.0))
    boxes = []
    for _ in range(draw(st.integers(0, 2))):
        x0 = draw(st.floats(0.4, width - 0.8))
        y0 = draw(st.floats(0.4, height - 0.8))
        boxes.append((x0, y0, x0 + draw(st.floats(0.05, 0.5)), y0 + draw(st.floats(0.05, 0.5))))
    discs = [(draw(st.floats(0.4, width - 0.4)), draw(st.floats(0.4, height - 0.4)),
              draw(st.floats(0.02, 0.25))) for _ in range(draw(st.integers(0, 2)))]
    world = room(width, height, boxes, discs)
    clearance = Clearance(world)
    for _ in range(200):
        x = draw(st.floats(0.2, width - 0.2))
        y = draw(st.floats(0.2, height - 0.2))
        if clearance.is_valid(x, y, RADIUS):
            return world, Pose(x, y, 0.0)
    return world, Pose(0.2, 0.2, 0.0)


# Two boxes east leave a passage exactly d wide to the north wall (box top 1.68 m, wall
# 2.02 m), a gap narrower than d between them and a 0.48 m passage to the south wall: where
# the passage ends the disc touches both sides and the boundary follower gave up wedged,
# leaving its loop open and the boxes' east and south faces unswept (94 %; with two discs
# and the start south, 73 %). Found by random draws; kept so that every run checks them.
WEDGE_BOXES = [(2.0, 1.1875, 2.5, 1.6875), (2.0, 0.5, 2.5, 1.0)]
WEDGE_DISCS = [(0.5, 1.5625, 0.1875), (1.0, 1.0, 0.125)]


# A 78-cell patch behind the small box, too small for the gap sweep's cover of a large
# patch: its one straight drive from the anchor cell bumped the box, and nothing else was
# tried (97.35 % strict, found by random draws in session 4). The gap sweep now goes round
# by the way over swept floor with the most margin (99.99 %).
BEHIND_BOXES = [(0.9954, 1.1286, 1.4954, 1.3499), (0.4, 1.1, 0.45, 1.15)]
BEHIND_DISCS = [(0.5226, 0.4046, 0.21), (1.2484, 0.4, 0.1648)]


# Derandomized so that CI does not pass or fail by luck: the same six rooms are drawn on
# every run, after the rooms random draws found. tools/random_workspaces.py draws many more
# (not derandomized): seeds 21-23, 150 rooms each, found none below the bound.
@settings(max_examples=6, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(workspaces(), st.integers(0, 2**16))
@example((room(3.0, 2.0, WEDGE_BOXES), Pose(0.5, 1.5, 0.0)), 0)
@example((room(3.0, 2.0, WEDGE_BOXES, WEDGE_DISCS), Pose(1.140625, 0.5, 0.0)), 128)
@example((room(2.0, 2.0, BEHIND_BOXES, BEHIND_DISCS), Pose(1.60097, 0.2, 0.0)), 2)
def test_random_workspaces_are_covered_and_never_entered(
        case: tuple[WorldMap, Pose], seed: int) -> None:
    world, start = case
    if not Clearance(world).is_valid(start.x, start.y, RADIUS):
        return
    run = run_ideal(world, start, PARAMS, seed=seed, max_actions=40_000)
    assert run.finished
    report = judge(world, run.trajectory, (start.x, start.y), RADIUS)
    assert report.max_penetration_m <= 1e-9
    assert report.coverage >= STRICT_BOUND
    assert report.coverage_allowance >= ALLOWANCE_BOUND
