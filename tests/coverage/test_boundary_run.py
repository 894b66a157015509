"""A boundary follow stops once it runs along a boundary an earlier follow covered."""

from __future__ import annotations

import math
from collections.abc import Generator

from btheta_daemon.coverage.actions import Action, Advance, Bumped, Observation
from btheta_daemon.coverage.boundary import BoundaryFollower
from btheta_daemon.coverage.boundary_run import (
    KNOWN_RUN_DIAMETERS,
    BoundaryMemory,
    follow_boundary,
    go_back,
)
from btheta_daemon.coverage.params import PlannerParams
from btheta_daemon.coverage.robot import Robot
from btheta_daemon.pose import Pose
from btheta_daemon.sim.executor import IdealExecutor
from tests.coverage.test_route_follow import DRIFTED, START, WORLD
from tests.coverage.worlds import RADIUS, room

PARAMS = PlannerParams(diameter=2 * RADIUS)


def test_memory_knows_a_path_with_the_obstacle_on_the_same_side_only() -> None:
    memory = BoundaryMemory(RADIUS)
    for k in range(10):
        memory.add(0.1 * k, 0.0, -math.pi / 2, follow=1)
    assert memory.known(0.45, 0.02, -math.pi / 2 + 0.3, follow=2)
    # The far wall of a passage: centres on the same line, the obstacle the other way.
    assert not memory.known(0.45, 0.02, math.pi / 2, follow=2)
    # Its own earlier points are not "another follow".
    assert not memory.known(0.45, 0.02, -math.pi / 2, follow=1)
    assert not memory.known(0.45, 0.5, -math.pi / 2, follow=2)


def _run(memory: BoundaryMemory, follow: int, start: Pose
         ) -> tuple[bool | None, Robot, BoundaryFollower, IdealExecutor]:
    world = room(3.0, 2.0)
    executor = IdealExecutor(world, start, RADIUS)
    robot = Robot(PARAMS, 0)
    obs = executor.execute(Advance(10.0, "boustrophedon"))
    assert isinstance(obs, Bumped)
    robot.pose = obs.pose
    follower = BoundaryFollower(robot, "ldbm", obs)
    gen: Generator[Action, Observation, bool | None] = follow_boundary(
        robot, follower, memory, follow)
    action = next(gen)
    try:
        for _ in range(20_000):
            action = gen.send(executor.execute(action))
    except StopIteration as stop:
        return stop.value, robot, follower, executor
    raise AssertionError("the follow did not end")


def test_a_second_follow_of_the_same_wall_stops_and_comes_back() -> None:
    memory = BoundaryMemory(RADIUS)
    first, _, whole, _ = _run(memory, 1, Pose(1.5, 1.0, -math.pi / 2))
    assert first is True
    lap = sum(math.dist(a, b) for a, b in zip(whole.path, whole.path[1:], strict=False))
    second, robot, follower, executor = _run(memory, 2, Pose(1.0, 1.0, -math.pi / 2))
    assert second is None
    driven = sum(math.dist(a, b) for a, b in zip(follower.path, follower.path[1:],
                                                 strict=False))
    assert driven < 0.25 * lap
    assert driven >= KNOWN_RUN_DIAMETERS * PARAMS.diameter
    # Back at the switch point, the way it came.
    assert math.dist(robot.xy, follower.start) <= 1e-6
    assert executor.trajectory  # the executor drove it


def test_beyond_is_the_obstacle_side_of_a_followed_path_nearby() -> None:
    memory = BoundaryMemory(RADIUS)
    for k in range(10):
        # A wall to the south (the obstacle direction -pi/2) followed along y = 0.
        memory.add(0.1 * k, 0.0, -math.pi / 2, follow=1)
    assert memory.beyond(0.45, -0.2)
    assert not memory.beyond(0.45, 0.2)
    assert not memory.beyond(0.45, -1.0)
    assert not memory.beyond(3.0, -0.2)


def test_the_way_home_gets_past_a_bump_with_the_obstacle_on_the_other_side() -> None:
    # The home way through a doorway as odometry remembers it, 10 cm off: driven plainly
    # it stops at the jamb (test_route_follow.py), and the planner would carry on as if
    # the robot stood at its switch point.
    executor = IdealExecutor(WORLD, START, RADIUS)
    robot = Robot(PARAMS, 0)
    follower = BoundaryFollower(robot, "rdbm", Bumped(robot.pose, "right", 0.0))
    gen: Generator[Action, Observation, bool] = go_back(robot, follower, DRIFTED)
    seen: list[Observation] = []
    try:
        action = next(gen)
        while True:
            seen.append(executor.execute(action))
            action = gen.send(seen[-1])
    except StopIteration as stop:
        reached = stop.value
    assert reached is True
    assert any(isinstance(obs, Bumped) for obs in seen)
    assert executor.pose.x > 2.1 + RADIUS
