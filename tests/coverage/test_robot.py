"""The robot's own record of where its disc swept (coverage/robot.py)."""

from __future__ import annotations

import math

from btheta_daemon.coverage.actions import Advance, Completed, MotionKind, Rotate
from btheta_daemon.coverage.params import PlannerParams
from btheta_daemon.coverage.robot import Robot
from btheta_daemon.pose import Pose

R = 0.17


def _drive_to(robot: Robot, x: float, y: float, kind: MotionKind = "boundary") -> None:
    """Answer one drive to (x, y) as an obstacle-free executor would."""
    gen = robot.drive_to((x, y), kind)
    action = next(gen)
    try:
        while True:
            if isinstance(action, Rotate):
                pose = Pose(robot.pose.x, robot.pose.y, action.heading)
            else:
                assert isinstance(action, Advance)
                pose = Pose(x, y, robot.pose.theta)
            action = gen.send(Completed(pose))
    except StopIteration:
        return


def _zigzag(robot: Robot, length: float, step: float, wiggle: float) -> None:
    n = round(length / step)
    for i in range(1, n + 1):
        _drive_to(robot, i * step, wiggle if i % 2 else 0.0)


def test_many_short_boundary_drives_sweep_the_band_they_cover() -> None:
    robot = Robot(PlannerParams(diameter=2 * R), 0)
    _zigzag(robot, 1.0, 0.015, 0.0005)
    swept = robot.swept
    for x in (0.1, 0.5, 0.9):
        assert swept.is_swept(x, R - 0.03) and swept.is_swept(x, -(R - 0.03))
        assert not swept.is_swept(x, R + 0.03) and not swept.is_swept(x, -(R + 0.04))
    assert not swept.is_swept(1.0 + R + 0.04, 0.0)


def test_the_record_read_mid_stretch_holds_the_drives_so_far() -> None:
    robot = Robot(PlannerParams(diameter=2 * R), 0)
    _zigzag(robot, 0.3, 0.015, 0.0)
    assert robot.swept.is_swept(0.3 + R - 0.03, 0.0)
    # Driving on after the read keeps sweeping.
    for i in range(1, 21):
        _drive_to(robot, 0.3 + i * 0.015, 0.0)
    assert robot.swept.is_swept(0.6 + R - 0.03, 0.0)
    assert not robot.swept.is_swept(0.6 + R + 0.04, 0.0)


def test_a_turn_in_the_drives_is_swept_round_the_corner() -> None:
    robot = Robot(PlannerParams(diameter=2 * R), 0)
    for i in range(1, 21):
        _drive_to(robot, i * 0.015, 0.0)
    for i in range(1, 21):
        _drive_to(robot, 0.3, i * 0.015)
    swept = robot.swept
    # The corner's outside is swept by the disc at the corner, not cut off by a chord.
    assert swept.is_swept(0.3 + R - 0.03, 0.0)
    assert swept.is_swept(0.3 + (R - 0.03) / math.sqrt(2), -(R - 0.03) / math.sqrt(2))
    assert swept.is_swept(0.3 + R - 0.03, 0.3)
