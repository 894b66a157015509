"""A recorded way driven again off by the odometry's drift gets past the doorway it bumps
in (route_follow.py)."""

from __future__ import annotations

import math

import pytest

from btheta_daemon.coverage.actions import Bumped, Observation
from btheta_daemon.coverage.boundary_mode import BoundaryMode
from btheta_daemon.coverage.params import PlannerParams
from btheta_daemon.coverage.robot import Behaviour, Robot
from btheta_daemon.coverage.route_follow import follow_route, rest_after
from btheta_daemon.pose import Pose
from btheta_daemon.sim.executor import IdealExecutor
from tests.coverage.worlds import RADIUS, room

START = Pose(1.0, 1.0, 0.0)
# A wall at 2.0 <= x <= 2.1 with a doorway 0.8 <= y <= 1.25: 11 cm wider than the disc.
WORLD = room(4.0, 2.0, boxes=[(2.0, 0.0, 2.1, 0.8), (2.0, 1.25, 2.1, 2.0)])
# The way through the doorway as the robot remembers it, 10 cm too high (planner frame):
# the disc's top reaches 1.12 + 0.17 = 1.29 m, into the upper jamb.
DRIFTED = [(0.5, 0.12), (1.0, 0.12), (1.5, 0.12), (2.0, 0.12)]


def _drive(executor: IdealExecutor, robot: Robot, behaviour: Behaviour[object]
           ) -> tuple[object, list[Observation]]:
    """Answer the behaviour's actions with the executor until it returns."""
    seen: list[Observation] = []
    try:
        action = next(behaviour)
        while True:
            obs = executor.execute(action)
            seen.append(obs)
            action = behaviour.send(obs)
    except StopIteration as stop:
        return stop.value, seen


def _setup() -> tuple[IdealExecutor, Robot]:
    params = PlannerParams(diameter=2 * RADIUS)
    return IdealExecutor(WORLD, START, params.radius), Robot(params, 0)


def test_the_plain_way_bumps_in_the_doorway() -> None:
    executor, robot = _setup()
    _, seen = _drive(executor, robot, robot.follow(DRIFTED, "backtracking"))
    assert isinstance(seen[-1], Bumped)
    assert robot.xy[0] < 1.0


@pytest.mark.parametrize("side", [None, "ldbm"])
def test_the_way_gets_past_the_bump_to_its_end(side: BoundaryMode | None) -> None:
    executor, robot = _setup()
    reached, seen = _drive(executor, robot, follow_route(robot, DRIFTED, "backtracking", side))
    assert reached is True
    assert any(isinstance(obs, Bumped) for obs in seen)
    assert math.dist(robot.xy, DRIFTED[-1]) < 1e-6
    # The true position is past the wall.
    assert executor.pose.x > 2.1 + RADIUS + 0.5


def test_the_rest_of_a_way_starts_at_the_point_after_the_distance_driven() -> None:
    route = [(1.0, 0.0), (2.0, 0.0), (3.0, 0.0)]
    assert rest_after((0.0, 0.0), route, 0.0) == route
    assert rest_after((0.0, 0.0), route, 1.5) == [(2.0, 0.0), (3.0, 0.0)]
    assert rest_after((0.0, 0.0), route, 10.0) == [(3.0, 0.0)]
