"""Turn-scale calibration: a spin in place against a touched obstacle measures the scale."""

from __future__ import annotations

import math
from dataclasses import dataclass

from hypothesis import given, settings
from hypothesis import strategies as st

from btheta_daemon.coverage.actions import Advance, Bumped
from btheta_daemon.daemon.calibration import SpinCalibration, Transition, scale_from
from btheta_daemon.daemon.motion import Contact, MotionController
from btheta_daemon.daemon.primitives import FRAME_PERIOD, MotionParams, WheelCommand
from btheta_daemon.pose import Pose, wrap_angle

WHEEL_BASE = 0.235
# The Create 2's bumper: pressed for contacts within 85 degrees of the heading, both
# switches within 15 (as the simulator and the planner assume).
BUMPER_ARC = math.radians(85.0)
BOTH_ARC = math.radians(15.0)
PARAMS = MotionParams()


@dataclass
class SpinningRobot:
    """A disc touching a point obstacle in direction `contact` (world frame), turning in
    place; its odometry reports `scale` times every true turn, quantised like encoders."""

    theta: float
    contact: float
    scale: float
    omega: float = 0.0  # true rad/s
    odom_theta: float = 0.0
    count_rad: float = 0.44456 / 235.0  # one encoder count's turn: 0.44 mm over the base
    touching: bool = True

    def __post_init__(self) -> None:
        self.odom_theta = self.theta

    def command(self, cmd: WheelCommand) -> None:
        # Wheel speeds reach their targets at once here; the spin is slow enough.
        self.omega = (cmd.right - cmd.left) / 1000.0 / WHEEL_BASE / self.scale

    def tick(self) -> None:
        turn = self.omega * FRAME_PERIOD
        self.theta += turn
        self.odom_theta += turn * self.scale

    @property
    def odom(self) -> Pose:
        quantised = round(self.odom_theta / self.count_rad) * self.count_rad
        return Pose(0.0, 0.0, wrap_angle(quantised))

    @property
    def switches(self) -> tuple[bool, bool]:
        rel = wrap_angle(self.contact - self.theta)
        if not self.touching or abs(rel) > BUMPER_ARC:
            return (False, False)
        if abs(rel) <= BOTH_ARC:
            return (True, True)
        return (True, False) if rel > 0 else (False, True)


def spin(robot: SpinningRobot) -> SpinCalibration:
    calibration = SpinCalibration(PARAMS)
    for _ in range(20000):
        calibration.switches = robot.switches
        command = calibration.step(robot.odom)
        if command is None:
            return calibration
        robot.command(command)
        robot.tick()
    raise AssertionError("the spin did not end")


@given(st.floats(0.9, 1.1), st.floats(-math.pi, math.pi), st.floats(-0.2, 0.2))
@settings(max_examples=20, deadline=None)
def test_spin_measures_the_turn_scale(scale: float, heading: float, off: float) -> None:
    robot = SpinningRobot(theta=heading, contact=heading + off, scale=scale)
    calibration = spin(robot)
    assert calibration.scale is not None
    assert abs(calibration.scale - scale) < 0.001 * scale
    # About one and a quarter turns, not more.
    assert robot.theta - heading < 2.0 * math.pi + math.radians(120.0)


@given(st.floats(-math.pi, math.pi), st.floats(-0.2, 0.2))
@settings(max_examples=20, deadline=None)
def test_exact_geometry_is_kept(heading: float, off: float) -> None:
    # The frames' turn blurs each transition by ~13 mrad: a spin of a robot with no scale
    # error must not invent one (it would grow with every loop the robot turns).
    calibration = spin(SpinningRobot(theta=heading, contact=heading + off, scale=1.0))
    assert calibration.scale == 1.0


def test_scale_within_the_frames_blur_of_one_is_one() -> None:
    right, none, left = (False, True), (False, False), (True, False)
    width = 0.013
    turn = 2 * math.pi * 1.0005  # 3 mrad past a revolution: within one frame's turn
    blurred = [Transition(right, none, 0.0, width), Transition(none, left, 3.0, width),
               Transition(right, none, turn, width), Transition(none, left, 3.0 + turn, width)]
    assert scale_from(blurred) == 1.0
    turn = 2 * math.pi * 1.01
    off = [Transition(right, none, 0.0, width), Transition(none, left, 3.0, width),
           Transition(right, none, turn, width), Transition(none, left, 3.0 + turn, width)]
    assert abs((scale_from(off) or 0.0) - 1.01) < 1e-9


def test_spin_with_nothing_touched_tells_nothing() -> None:
    robot = SpinningRobot(theta=0.0, contact=0.0, scale=1.0, touching=False)
    calibration = spin(robot)
    assert calibration.scale is None and not calibration.transitions


def test_estimates_must_agree() -> None:
    right, none, left = (False, True), (False, False), (True, False)
    turn = 2 * math.pi * 1.02
    agree = [Transition(right, none, 0.0), Transition(none, left, 3.0),
             Transition(right, none, turn), Transition(none, left, 3.0 + turn)]
    assert abs((scale_from(agree) or 0.0) - 1.02) < 1e-9
    disagree = [*agree[:3], Transition(none, left, 3.0 + 2 * math.pi * 1.05)]
    assert scale_from(disagree) is None
    assert scale_from(agree[:3]) is None  # one estimate is not enough


def test_front_contact_spins_once_then_turns_back_and_reports() -> None:
    scale = 1.02
    robot = SpinningRobot(theta=0.3, contact=0.3, scale=scale)
    ctl = MotionController(PARAMS)
    heading = robot.odom.theta
    ctl.begin(Advance(0.5, "boustrophedon"), robot.odom)
    measured: list[float] = []
    for _ in range(20000):
        left, right = robot.switches
        step = ctl.step(robot.odom, Contact(bump_left=left, bump_right=right))
        if step.turn_scale is not None:
            measured.append(step.turn_scale)
            # The odometry adopts the scale: as daemon/pilot.py does.
            robot.odom_theta = heading + (robot.odom_theta - heading) / step.turn_scale
            robot.scale /= step.turn_scale
        if step.observation is not None:
            break
        robot.command(step.command)
        robot.tick()
    else:
        raise AssertionError("the action did not end")
    assert isinstance(step.observation, Bumped) and step.observation.side == "front"
    assert step.observation.travelled == 0.0
    assert len(measured) == 1 and abs(measured[0] - scale) < 0.001
    assert abs(wrap_angle(robot.theta - 0.3)) < math.radians(1.0)  # back to the drive's heading
    assert ctl.calibrated
    # Known now: the next front contact does not spin again.
    ctl.begin(Advance(0.5, "boustrophedon"), robot.odom)
    step = ctl.step(robot.odom, Contact(bump_left=True, bump_right=True))
    for _ in range(100):
        step = ctl.step(robot.odom, Contact(bump_left=True, bump_right=True))
        assert step.command.is_stop and step.turn_scale is None
        if step.observation is not None:
            break
    assert step.observation is not None
