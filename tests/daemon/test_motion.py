"""The motion controller against a small kinematic model with acceleration and latency."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from btheta_daemon.coverage.actions import (
    Action,
    Advance,
    Bumped,
    Completed,
    FollowPath,
    Observation,
    Rotate,
)
from btheta_daemon.daemon.motion import Contact, MotionController
from btheta_daemon.daemon.primitives import MotionParams, WheelCommand
from btheta_daemon.pose import Pose, wrap_angle
from tests.daemon.kinematic import RADIUS, KinematicRobot

# No calibration spin at front contacts here (tests/daemon/test_calibration.py has them).
PARAMS = MotionParams(speed=0.3, boundary_speed=0.1, turn_speed=0.1, backoff=0.01,
                      calibration_spins=0)
MAX_FRAMES = 5000


class Odometry:
    """The robot's encoder pose plus the offset the controller's corrections set."""

    def __init__(self, robot: KinematicRobot) -> None:
        self.robot = robot
        self.dx = self.dy = 0.0

    @property
    def pose(self) -> Pose:
        odom = self.robot.odom
        return Pose(odom.x + self.dx, odom.y + self.dy, odom.theta)

    def adopt(self, pose: Pose) -> None:
        self.dx, self.dy = pose.x - self.robot.odom.x, pose.y - self.robot.odom.y


def run(robot: KinematicRobot, action: Action, params: MotionParams = PARAMS,
        light_bumper: bool = False) -> tuple[Observation, list[WheelCommand]]:
    """Execute one action on odometry; return its observation and every command sent."""
    ctl = MotionController(params)
    odometry = Odometry(robot)
    ctl.begin(action, odometry.pose)
    commands: list[WheelCommand] = []
    for _ in range(MAX_FRAMES):
        near = light_bumper and robot.near
        contact = Contact(robot.bump_left, robot.bump_right, near,
                          cliff_left=robot.cliff, cliff_right=robot.cliff)
        step = ctl.step(odometry.pose, contact)
        if step.correction is not None:
            odometry.adopt(step.correction)
        commands.append(step.command)
        robot.command(step.command)
        if step.observation is not None:
            assert step.command.is_stop
            assert not ctl.busy
            return step.observation, commands
        robot.tick()
    raise AssertionError("action did not finish")


@given(st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi))
@settings(max_examples=25, deadline=None)
def test_rotate_lands_within_half_a_degree_the_short_way(start: float, target: float) -> None:
    robot = KinematicRobot(pose=Pose(1.0, 2.0, start))
    obs, commands = run(robot, Rotate(target, "boustrophedon"))
    assert isinstance(obs, Completed)
    assert abs(wrap_angle(target - robot.pose.theta)) <= math.radians(0.5)
    assert abs(wrap_angle(target - obs.pose.theta)) <= math.radians(0.5)
    assert not robot.moving
    assert math.hypot(robot.pose.x - 1.0, robot.pose.y - 2.0) < 1e-9  # in place
    turning = wrap_angle(target - start)
    if abs(turning) > 0.05:
        first = next(c for c in commands if not c.is_stop)
        assert (first.right > 0) == (turning > 0)  # CCW when the short way is CCW


@given(st.floats(0.01, 3.0), st.floats(-math.pi, math.pi),
       st.sampled_from(["boustrophedon", "boundary", "backtracking"]))
@settings(max_examples=25, deadline=None)
def test_advance_stops_within_a_millimetre(distance: float, heading: float, kind: str) -> None:
    robot = KinematicRobot(pose=Pose(0.0, 0.0, heading))
    obs, commands = run(robot, Advance(distance, kind))  # type: ignore[arg-type]
    assert isinstance(obs, Completed)
    travelled = math.hypot(robot.pose.x, robot.pose.y)
    assert abs(travelled - distance) < 0.001
    assert abs(wrap_angle(robot.pose.theta - heading)) < math.radians(0.5)
    assert not robot.moving
    top = (PARAMS.boundary_speed if kind == "boundary" else PARAMS.speed) * 1000
    assert max(max(c.right, c.left) for c in commands) <= top + 60  # heading hold margin


def test_advance_holds_the_rotated_heading_exactly() -> None:
    # A rotation lands within tolerance; the advance after it follows the aimed line.
    robot = KinematicRobot(pose=Pose(0.0, 0.0, 0.0))
    ctl_params = PARAMS
    ctl = MotionController(ctl_params)
    pose = robot.pose
    for action in (Rotate(math.radians(37.0), "boustrophedon"), Advance(2.0, "boustrophedon")):
        ctl.begin(action, pose)
        while True:
            step = ctl.step(pose)
            robot.command(step.command)
            if step.observation is not None:
                break
            pose = robot.tick()
    aim = math.radians(37.0)
    lateral = -robot.pose.x * math.sin(aim) + robot.pose.y * math.cos(aim)
    assert abs(lateral) < 0.002


@given(st.floats(-1.2, 1.2), st.booleans())
@settings(max_examples=25, deadline=None)
def test_bump_reports_side_and_distance_and_stays_in_contact(angle: float,
                                                             light_bumper: bool) -> None:
    # A wall at x = 1: driving at `angle` hits it after (1 - r) / cos(angle).
    robot = KinematicRobot(pose=Pose(0.0, 0.0, angle), wall_x=1.0)
    obs, _ = run(robot, Advance(5.0, "boustrophedon"), light_bumper=light_bumper)
    assert isinstance(obs, Bumped)
    expected_side = "front" if abs(angle) <= math.radians(10) else (
        "left" if angle < 0 else "right")
    assert obs.side == expected_side
    to_contact = (1.0 - RADIUS) / math.cos(angle)
    assert abs(obs.travelled - to_contact) < 0.01
    assert not robot.moving
    assert robot.pose.x == pytest.approx(1.0 - RADIUS)  # in contact, like the ideal disc
    # The wheels spun against the wall while stopping and the encoders counted it; the
    # reported pose discounts that. What is left is the slide along the wall while
    # stopping (a few mm after the light bumper's slow approach, more at full speed).
    error = math.hypot(obs.pose.x - robot.pose.x, obs.pose.y - robot.pose.y)
    assert error < (0.004 if light_bumper else 0.01 if obs.side == "front" else 0.05)


@given(st.floats(math.radians(60), math.radians(80)), st.booleans())
@settings(max_examples=20, deadline=None)
def test_grazing_bump_keeps_the_slide_along_the_wall(angle: float, left: bool) -> None:
    # The boundary follower's probes touch far out on the bumper's arc. While the wheels
    # stop, the robot slides along the wall: that travel is real, only the push into the
    # wall is phantom. Resetting to the contact pose instead was 4 mm off per probe.
    heading = -angle if left else angle
    robot = KinematicRobot(pose=Pose(0.0, 0.0, heading), wall_x=0.5)
    obs, _ = run(robot, Advance(5.0, "boundary"))
    assert isinstance(obs, Bumped) and obs.side == ("left" if left else "right")
    assert math.hypot(obs.pose.x - robot.pose.x, obs.pose.y - robot.pose.y) < 0.0015


@given(st.floats(-1.2, 1.2))
@settings(max_examples=15, deadline=None)
def test_advance_into_a_touched_wall_bumps_at_once(angle: float) -> None:
    robot = KinematicRobot(pose=Pose(0.0, 0.0, angle), wall_x=1.0)
    run(robot, Advance(5.0, "boustrophedon"), light_bumper=True)
    robot.bump_left, robot.bump_right = True, abs(angle) < math.radians(10) or angle > 0
    before = robot.pose
    obs, commands = run(robot, Advance(0.2, "boundary"))
    assert isinstance(obs, Bumped) and obs.travelled == 0.0
    assert all(c.is_stop for c in commands)  # not one frame of pushing
    assert robot.pose == before


def test_cliff_stops_and_backs_away_from_the_edge() -> None:
    robot = KinematicRobot(pose=Pose(0.0, 0.0, 0.0), cliff_x=1.0)
    obs, _ = run(robot, Advance(3.0, "boustrophedon"))
    assert isinstance(obs, Bumped) and obs.side == "front"
    assert not robot.cliff and not robot.moving
    # The sensors saw the edge at x = 1 - 0.14; the robot coasted on, then came back to
    # about `backoff` short of where it first saw the edge.
    first_seen = 1.0 - 0.14
    assert abs(obs.travelled - first_seen) < 0.01
    assert first_seen - PARAMS.backoff - 0.005 < robot.pose.x < first_seen
    assert abs(obs.pose.x - robot.pose.x) < 0.001  # nothing blocked: odometry is right


def test_bump_ends_a_follow_path() -> None:
    robot = KinematicRobot(pose=Pose(0.0, 0.0, 0.0), wall_y=1.0)
    obs, _ = run(robot, FollowPath(((0.5, 0.0), (0.5, 3.0), (0.0, 3.0)), "backtracking"))
    assert isinstance(obs, Bumped)
    assert obs.side == "front"
    assert abs(obs.travelled - (0.5 + 1.0 - RADIUS)) < 0.01


def test_follow_path_visits_each_point() -> None:
    robot = KinematicRobot(pose=Pose(0.0, 0.0, 1.0))
    points = ((0.0, 0.0), (0.8, 0.1), (0.8, 1.2), (-0.5, 0.4))
    obs, _ = run(robot, FollowPath(points, "backtracking"))
    assert isinstance(obs, Completed)
    assert math.hypot(robot.pose.x + 0.5, robot.pose.y - 0.4) < 0.002
    assert not robot.moving


def test_idle_controller_always_commands_stop() -> None:
    ctl = MotionController(PARAMS)
    for i in range(10):
        step = ctl.step(Pose(i * 0.1, 0.0, 0.0), Contact(bump_left=True))
        assert step.command.is_stop and step.observation is None


def test_cancel_stops_at_once() -> None:
    robot = KinematicRobot()
    ctl = MotionController(PARAMS)
    ctl.begin(Advance(2.0, "boustrophedon"), robot.pose)
    pose = robot.pose
    for _ in range(50):
        step = ctl.step(pose)
        robot.command(step.command)
        pose = robot.tick()
    assert robot.moving
    ctl.cancel()
    assert not ctl.busy
    assert ctl.step(pose).command.is_stop


def test_light_bumper_slows_the_advance() -> None:
    robot = KinematicRobot()
    ctl = MotionController(PARAMS)
    ctl.begin(Advance(2.0, "boustrophedon"), robot.pose)
    pose = robot.pose
    fastest = 0
    for _ in range(150):
        step = ctl.step(pose, Contact(near=True))
        fastest = max(fastest, step.command.right, step.command.left)
        robot.command(step.command)
        pose = robot.tick()
    assert fastest <= PARAMS.slow_speed * 1000 + 1


def test_bump_while_turning_is_ignored() -> None:
    robot = KinematicRobot(pose=Pose(0.0, 0.0, 0.0), wall_x=RADIUS)  # touching the wall
    robot.bump_left = robot.bump_right = True
    obs, _ = run(robot, Rotate(math.pi / 2, "boundary"))
    assert isinstance(obs, Completed)
