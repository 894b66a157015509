"""The boundary mode (section 3.2.1, Algorithm 1): the LDBM/RDBM choice and the follower."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from btheta_daemon.coverage.actions import Advance, Bumped
from btheta_daemon.coverage.boundary import choose_mode, most_inward_tangent, side_cell
from btheta_daemon.coverage.boundary_probe import tangent_bound
from btheta_daemon.coverage.model_m import ModelM
from btheta_daemon.pose import Pose
from btheta_daemon.sim.geometry import Clearance
from btheta_daemon.sim.judge import fine_cell, judge
from btheta_daemon.sim.world import WorldMap
from tests.coverage.worlds import RADIUS, follow_boundary, room, side_of

BOX = (1.2, 1.2, 1.8, 1.8)
BOX_CENTRE = (1.5, 1.5)


def _mode_model(left: bool, right: bool) -> ModelM:
    m = ModelM(0.34)
    m.add((0, 0))
    if left:
        m.add((-1, 0))
    if right:
        m.add((1, 0))
    return m


def test_left_covered_right_not_gives_rdbm() -> None:
    # Heading north: left is west.
    m = _mode_model(left=True, right=False)
    assert all(choose_mode(m, (0, 0), math.pi / 2, random.Random(s)) == "rdbm"
               for s in range(20))


def test_right_covered_left_not_gives_ldbm() -> None:
    m = _mode_model(left=False, right=True)
    assert all(choose_mode(m, (0, 0), math.pi / 2, random.Random(s)) == "ldbm"
               for s in range(20))


@pytest.mark.parametrize(("left", "right"), [(False, False), (True, True)])
def test_otherwise_random_from_the_seed(left: bool, right: bool) -> None:
    m = _mode_model(left, right)
    picks = [choose_mode(m, (0, 0), math.pi / 2, random.Random(s)) for s in range(40)]
    assert set(picks) == {"ldbm", "rdbm"}
    assert picks == [choose_mode(m, (0, 0), math.pi / 2, random.Random(s)) for s in range(40)]


def test_side_cells_follow_the_heading() -> None:
    assert side_cell((0, 0), math.pi / 2, left=True) == (-1, 0)
    assert side_cell((0, 0), math.pi / 2, left=False) == (1, 0)
    assert side_cell((0, 0), 0.0, left=True) == (0, 1)
    assert side_cell((0, 0), -math.pi / 2, left=True) == (1, 0)


def test_most_inward_tangent_from_the_bumper() -> None:
    step = math.radians(5)
    # LDBM, heading north: a front contact puts the wall ahead, the tangent 75 deg right.
    assert most_inward_tangent(math.pi / 2, "front", 1, step) == \
        pytest.approx(math.radians(15))
    # A left contact: the tangent lies just right of the heading.
    assert most_inward_tangent(math.pi / 2, "left", 1, step) == \
        pytest.approx(math.pi / 2 - step)
    # RDBM mirrors it.
    assert most_inward_tangent(math.pi / 2, "front", -1, step) == \
        pytest.approx(math.radians(165))


def _boundary_segments(run: object) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    ex = run.executor  # type: ignore[attr-defined]
    return [(s.start, s.end) for s in ex.segments if s.kind == "boundary"
            and math.dist(s.start, s.end) > 1e-6]


@pytest.mark.parametrize(("mode", "sign"), [("ldbm", 1.0), ("rdbm", -1.0)])
def test_follower_keeps_the_square_on_its_side_and_returns(mode: str, sign: float) -> None:
    world = room(3.0, 3.0, boxes=[BOX])
    start = Pose(1.5, 0.5, math.pi / 2)
    run = follow_boundary(world, start, mode)  # type: ignore[arg-type]
    assert run.closed
    segments = _boundary_segments(run)
    assert len(segments) > 20
    clearance = Clearance(world)
    for a, b in segments:
        heading = math.atan2(b[1] - a[1], b[0] - a[0])
        # The wall it touches or seeks is on its side, and on every drive of some length
        # so is the square's centre.
        _, qx, qy = clearance.nearest_point(*a)
        assert sign * side_of(heading, a, (qx, qy)) >= -1e-9
        if math.dist(a, b) >= 0.25 * RADIUS:
            assert sign * side_of(heading, a, BOX_CENTRE) > 0.0
    # Back at the switch point (the first contact), within half a radius.
    switch = run.executor.trajectory[1]
    assert math.dist(run.executor.trajectory[-1], switch) <= 0.5 * RADIUS + 1e-9
    # It went all the way round: its path encloses the box's centre once.
    pts = np.asarray(run.executor.trajectory[1:])
    angles = np.unwrap(np.arctan2(pts[:, 1] - BOX_CENTRE[1], pts[:, 0] - BOX_CENTRE[0]))
    assert sign * (angles[-1] - angles[0]) == pytest.approx(2 * math.pi, abs=0.5)


@pytest.mark.parametrize("mode", ["ldbm", "rdbm"])
def test_follower_hugs_the_obstacle(mode: str) -> None:
    """Every contact is exact and the centre never strays far: the band within a diameter
    of the obstacle is swept (the part boustrophedon-only planners miss)."""
    world = room(3.0, 3.0, boxes=[BOX])
    clearance = Clearance(world)
    start = Pose(1.5, 0.5, math.pi / 2)
    run = follow_boundary(world, start, mode)  # type: ignore[arg-type]
    bumps = [obs for _, obs in run.actions if isinstance(obs, Bumped)]
    ox, oy = run.executor.origin
    for obs in bumps:
        assert clearance.distance(obs.pose.x + ox, obs.pose.y + oy) == \
            pytest.approx(RADIUS, abs=1e-6)
    for x, y in run.executor.trajectory[1:]:
        assert RADIUS - 1e-6 <= clearance.distance(x, y) <= 1.6 * RADIUS
    report = judge(world, np.asarray(run.executor.trajectory), (start.x, start.y), RADIUS)
    band = _band_mask(world, report.accessible.shape, BOX, 2 * RADIUS)
    swept = report.covered & report.accessible & band
    assert swept.sum() / (report.accessible & band).sum() >= 0.995


def test_follower_hugs_the_outer_wall_and_a_thin_leg() -> None:
    world = room(2.0, 2.0, discs=[(1.0, 1.0, 0.03)])
    start = Pose(1.0, 1.4, math.pi / 2)  # hits the north wall first
    run = follow_boundary(world, start, "ldbm")
    assert run.closed
    clearance = Clearance(world)
    for x, y in run.executor.trajectory[1:]:
        assert clearance.distance(x, y) <= 1.6 * RADIUS
    leg = follow_boundary(world, Pose(1.0, 0.4, math.pi / 2), "rdbm")
    assert leg.closed
    for x, y in leg.executor.trajectory[1:]:
        assert math.dist((x, y), (1.0, 1.0)) <= 0.03 + 1.6 * RADIUS


def test_follower_never_enters_an_obstacle() -> None:
    world = room(3.0, 3.0, boxes=[BOX], discs=[(0.6, 2.3, 0.15)])
    clearance = Clearance(world)
    run = follow_boundary(world, Pose(0.6, 1.5, math.pi / 2), "ldbm")
    for action, _ in run.actions:
        assert not isinstance(action, Advance) or action.distance >= 0.0
    for x, y in run.executor.trajectory:
        assert clearance.is_valid(x, y, RADIUS)


@pytest.mark.parametrize(("start", "mode"), [((0.5, 1.5), "rdbm"), ((1.5, 0.3), "rdbm"),
                                           ((0.5, 1.0), "ldbm")])
def test_follower_backs_out_of_a_passage_exactly_as_wide_as_the_disc(
        start: tuple[float, float], mode: str) -> None:
    """A box leaves a passage of exactly d to the north wall (box top 1.68 m, wall 2.02 m):
    at its ends the disc can touch both sides, where only the way along is free, which no
    probe of a turn step finds. The follower takes the passage for a dead end, backs out,
    goes round the box and closes its loop (RDBM from these starts gave up wedged at the
    east end, leaving the box's far faces unfollowed and the loop open)."""
    box = (2.0, 0.5, 2.5, 1.6875)
    world = room(3.0, 2.0, boxes=[box])
    origin = Pose(*start, math.pi / 2)
    run = follow_boundary(world, origin, mode)  # type: ignore[arg-type]
    assert run.closed
    clearance = Clearance(world)
    for x, y in run.executor.trajectory:
        assert clearance.is_valid(x, y, RADIUS)
    report = judge(world, np.asarray(run.executor.trajectory), start, RADIUS)
    band = report.accessible & _band_mask(world, report.accessible.shape, box, 2 * RADIUS)
    assert (report.covered & band).sum() / band.sum() >= 0.995


def _band_mask(world: WorldMap, shape: tuple[int, int],
               box: tuple[float, float, float, float], width: float) -> np.ndarray:
    """Fine-raster cells within width of the box."""
    cell = fine_cell(world, shape[0] // world.occupied.shape[0])
    ys = (np.arange(shape[0]) + 0.5) * cell
    xs = (np.arange(shape[1]) + 0.5) * cell
    px, py = np.meshgrid(xs, ys)
    dx = np.maximum(np.maximum(box[0] - px, px - box[2]), 0.0)
    dy = np.maximum(np.maximum(box[1] - py, py - box[3]), 0.0)
    return np.hypot(dx, dy) <= width  # type: ignore[no-any-return]


def test_tangent_bound_is_exact_for_a_drive_that_did_not_move() -> None:
    north = math.pi / 2
    # LDBM: a wall-side (left) contact leaves the tangent anywhere out of the heading.
    assert tangent_bound(north, "left", 1) == pytest.approx(north)
    # A front contact: at least 75 degrees out; a far-side one at least 105.
    assert tangent_bound(north, "front", 1) == pytest.approx(math.radians(15))
    assert tangent_bound(north, "right", 1) == pytest.approx(math.radians(-15))
    # RDBM mirrors it.
    assert tangent_bound(north, "front", -1) == pytest.approx(math.radians(165))
    assert tangent_bound(north, "right", -1) == pytest.approx(north)


def _rotated_square_room(angle: float, half: float) -> WorldMap:
    """A 3 m room with a square of side 2 * half at its centre, turned by angle: its edges
    are pixel staircases, like the obstacles of the paper's maps."""
    base = room(3.0, 3.0)
    ny, nx = base.occupied.shape
    xs = (np.arange(nx) + 0.5) * base.resolution
    ys = (np.arange(ny) + 0.5) * base.resolution
    px, py = np.meshgrid(xs, ys)
    u = (px - 1.5) * math.cos(angle) + (py - 1.5) * math.sin(angle)
    v = -(px - 1.5) * math.sin(angle) + (py - 1.5) * math.cos(angle)
    occupied = base.occupied | ((np.abs(u) <= half) & (np.abs(v) <= half))
    return WorldMap(occupied=occupied, resolution=base.resolution, name="rotated-square")


@pytest.mark.parametrize(("degrees", "mode"), [(20.0, "ldbm"), (33.0, "rdbm")])
def test_follower_hugs_a_staircase_edge(degrees: float, mode: str) -> None:
    """Along the staircase edges of a turned square the band the disc can reach beside it
    is swept all but a few slivers (touch only; the follower that drove r per step left
    over 1 % of it, behind every convex step)."""
    angle, half = math.radians(degrees), 0.35
    world = _rotated_square_room(angle, half)
    start = Pose(1.5, 0.4, math.pi / 2)
    run = follow_boundary(world, start, mode)  # type: ignore[arg-type]
    assert run.closed
    report = judge(world, np.asarray(run.executor.trajectory), (start.x, start.y), RADIUS)
    cell = fine_cell(world, report.fine)
    ys = (np.arange(report.accessible.shape[0]) + 0.5) * cell
    xs = (np.arange(report.accessible.shape[1]) + 0.5) * cell
    px, py = np.meshgrid(xs, ys)
    u = (px - 1.5) * math.cos(angle) + (py - 1.5) * math.sin(angle)
    v = -(px - 1.5) * math.sin(angle) + (py - 1.5) * math.cos(angle)
    near = np.hypot(np.maximum(np.abs(u) - half, 0.0),
                    np.maximum(np.abs(v) - half, 0.0)) <= 1.8 * RADIUS
    band = report.accessible & near
    assert (report.covered & band).sum() / band.sum() >= 0.999
    assert report.max_penetration_m <= 1e-9
