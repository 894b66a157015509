"""Backtracking's cell-by-cell walk (coverage/walk.py) and what it learns from a bump."""

from __future__ import annotations

import math

import pytest

from btheta_daemon.coverage.actions import Advance, Bumped, Completed, Observation, Rotate
from btheta_daemon.coverage.model_m import Cell, ModelM
from btheta_daemon.coverage.params import PlannerParams
from btheta_daemon.coverage.robot import Robot
from btheta_daemon.coverage.walk import walk_cells
from btheta_daemon.pose import Pose

D = 0.34


def _walk(robot: Robot, goal: Cell, wall: tuple[float, float] | list[tuple[float, float]],
          start: Cell = (0, 0)) -> tuple[Cell, int]:
    """Run walk_cells from start to goal, answering drives as a world where the disc
    stops 3 cm short of each point of wall; returns the end cell and the bumps."""
    walls = wall if isinstance(wall, list) else [wall]
    walk = walk_cells(robot, start, goal)
    pose, bumps = robot.pose, 0
    obs: Observation | None = None
    try:
        while True:
            action = walk.send(obs) if obs is not None else next(walk)
            if isinstance(action, Rotate):
                pose = Pose(pose.x, pose.y, action.heading)
                obs = Completed(pose)
                continue
            assert isinstance(action, Advance)
            tx = pose.x + action.distance * math.cos(pose.theta)
            ty = pose.y + action.distance * math.sin(pose.theta)
            if any(math.dist((tx, ty), w) < 1e-6 for w in walls):
                short = action.distance - 0.03
                pose = Pose(pose.x + short * math.cos(pose.theta),
                            pose.y + short * math.sin(pose.theta), pose.theta)
                obs, bumps = Bumped(pose, "front", short), bumps + 1
            else:
                pose = Pose(tx, ty, pose.theta)
                obs = Completed(pose)
    except StopIteration as stop:
        return stop.value, bumps


@pytest.mark.parametrize("stood_on", [False, True])
def test_a_bump_just_short_of_a_cell_only_swept_before_rules_it_out(stood_on: bool) -> None:
    """On a grid laid over floor swept before (a gap sweep's cover), a cell the robot
    never stood on whose centre it bumps just short of is out of M for every later walk
    and search (drifted odometry recorded that sweep where the robot cannot get back to).
    A cell it did stand on stays: the bump may be drift of the moment."""
    robot = Robot(PlannerParams(diameter=D), 0)
    robot.m = ModelM(D, prior=lambda centre, half: -0.1 <= centre[0] <= D + 0.1)
    robot.m.add((0, 0))
    if stood_on:
        robot.m.add((0, 1))
    end, bumps = _walk(robot, (0, 2), wall=robot.m.centre((0, 1)))
    assert end == (0, 2) and bumps == 1
    assert ((0, 1) in robot.m) == stood_on
    # The next walk goes round it without bumping (or bumps again where it stood).
    robot.pose = Pose(0.0, 0.0, 0.0)
    again, bumps = _walk(robot, (0, 2), wall=robot.m.centre((0, 1)))
    assert again == (0, 2) and bumps == (1 if stood_on else 0)


def test_a_walk_bumps_at_most_once_per_cell_it_cannot_get_back_to() -> None:
    """Odometry drifted: a whole column of cells the robot stood on now ends every drive
    3 cm short of its centre (a wall closer than recorded). The walk to one of them goes
    round each such cell after its first bump instead of trying every other way into it,
    and stops when it bumps just short of the goal itself: no way in gets nearer. (Ways in
    ruled out one by one took a daemon run 90 d per walk and its whole battery.)"""
    robot = Robot(PlannerParams(diameter=D), 0)
    robot.m = ModelM(D)
    for i in range(2):
        for j in range(8):
            robot.m.add((i, j))
    robot.pose = Pose(*robot.m.centre((1, 0)), 0.0)
    column = [robot.m.centre((0, j)) for j in range(8)]
    end, bumps = _walk(robot, (0, 6), wall=column, start=(1, 0))
    assert end[0] == 1 and math.dist(robot.xy, robot.m.centre(end)) < 1e-6
    assert bumps <= 7
