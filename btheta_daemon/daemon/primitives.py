"""Sans-IO motion primitives closed on odometry: turn to a heading, drive a straight segment.

Each primitive is stepped once per stream frame with the latest odometry pose and returns the
wheel command for that frame, or None once it has stopped the robot and its goal is met. The
runner calls them every 15 ms; nothing here reads a clock or touches a port.

Timing model (why the predictions below): the pose in a stream frame describes the robot at
the end of a tick, the command we answer with takes effect one tick later, so the robot moves
for about `latency_frames` frames at the speed last commanded before a new command bites.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Protocol

from btheta_daemon.pose import Pose, wrap_angle

# The OI streams one frame every 15 ms (Create 2 OI spec p. 23, opcode 148).
FRAME_PERIOD = 0.015
# Drive Direct velocity limit, mm/s (Create 2 OI spec p. 13, opcode 145).
MAX_WHEEL_MM_S = 500


@dataclass(frozen=True, slots=True)
class WheelCommand:
    """A Drive Direct command in the OI's own units and order: right wheel first, mm/s."""

    right: int
    left: int

    def __post_init__(self) -> None:
        for value in (self.right, self.left):
            if abs(value) > MAX_WHEEL_MM_S:
                raise ValueError(f"wheel speed {value} mm/s outside ±{MAX_WHEEL_MM_S}")

    @property
    def is_stop(self) -> bool:
        return self.right == 0 and self.left == 0


STOP = WheelCommand(0, 0)


@dataclass(frozen=True, slots=True)
class MotionParams:
    """Speeds in m/s, the robot's geometry, and how the controller closes its loops.

    `accel` is the deceleration the speed profiles plan with; keep it below the robot's own
    acceleration limit so that the robot can follow the profile down to the creep speed
    (the simulator uses 0.9 m/s² per wheel, the Create 3's documented limit). The default
    angular_accel, 5 rad/s², asks 0.59 m/s² of each wheel of a Create 2.
    """

    speed: float = 0.2
    boundary_speed: float = 0.1
    turn_speed: float = 0.1
    wheel_base: float = 0.235
    backoff: float = 0.01
    accel: float = 0.4
    angular_accel: float = 5.0
    creep_speed: float = 0.01
    creep_turn_speed: float = 0.005
    slow_speed: float = 0.06
    heading_tolerance: float = math.radians(0.5)
    latency_frames: float = 1.0
    heading_gain: float = 4.0
    cross_track_gain: float = 8.0
    settle_frames: int = 40
    max_turn_attempts: int = 4
    # Where a contact felt by one bumper switch is taken to be, off the heading (rad). The
    # Create's switches split the front arc (about +-85 degrees, both close within about 15
    # of straight ahead); the boundary follower's grazing probes touch far out on the arc.
    # Measured on paper-300-01 through the daemon: 70 degrees, 99.83 % coverage.
    side_contact_bearing: float = math.radians(70.0)
    # Turn-scale calibration (daemon/calibration.py): spin in place at a front contact,
    # this many times at most until one spin tells the scale, at this wheel speed (slow,
    # so a switch transition is placed within a fraction of a degree).
    calibration_spins: int = 3
    calibration_turn_speed: float = 0.05


@lru_cache(maxsize=1 << 16)
def wheel_command(right: int, left: int) -> WheelCommand:
    """The command for these wheel speeds, built once: a run drives a few thousand
    distinct pairs, and a frozen dataclass with its range check costs more to build than
    to look up."""
    return WheelCommand(right, left)


def to_wheels(v: float, omega: float, wheel_base: float) -> WheelCommand:
    """Unicycle (v m/s, omega rad/s CCW) to Drive Direct mm/s, clamped to the OI's range."""
    half = omega * wheel_base / 2.0
    right = round((v + half) * 1000.0)
    left = round((v - half) * 1000.0)
    if abs(right) > MAX_WHEEL_MM_S or abs(left) > MAX_WHEEL_MM_S:
        scale = max(abs(right), abs(left)) / MAX_WHEEL_MM_S
        right, left = round(right / scale), round(left / scale)
    return wheel_command(right, left)


class Primitive(Protocol):
    """One motion step: a command per frame until done (None), the robot stopped."""

    def step(self, pose: Pose) -> WheelCommand | None: ...

    def hold(self) -> None: ...


class Settle:
    """Hold the wheels at 0 until odometry stops changing, so the next pose is final."""

    _STILL = 1e-5  # m and rad: below one encoder count (0.44 mm, 0.11°)
    # Unchanged frames that count as standing still: below ~30 mm/s one encoder count
    # takes more than a frame, so a single quiet frame can still be a slow roll.
    _QUIET_FRAMES = 2

    def __init__(self, max_frames: int) -> None:
        self._last: Pose | None = None
        self._left = max_frames
        self._quiet = 0

    def hold(self) -> None:
        """Nothing to reset: settling only watches."""

    def step(self, pose: Pose) -> WheelCommand | None:
        last, self._last = self._last, pose
        self._left -= 1
        self._quiet = self._quiet + 1 if last is not None and _still(last, pose, self._STILL) else 0
        if self._quiet >= self._QUIET_FRAMES or self._left <= 0:
            return None
        return STOP


def _still(a: Pose, b: Pose, eps: float) -> bool:
    return (abs(a.x - b.x) < eps and abs(a.y - b.y) < eps
            and abs(wrap_angle(a.theta - b.theta)) < eps)


class TurnTo:
    """Turn in place to an absolute heading the short way, slowing on the approach."""

    def __init__(self, heading: float, params: MotionParams) -> None:
        self.heading = wrap_angle(heading)
        self._p = params
        self._omega = 0.0
        self._direction = 0.0
        self._settle: Settle | None = None
        self._attempts = 0

    def error(self, pose: Pose) -> float:
        return wrap_angle(self.heading - pose.theta)

    def hold(self) -> None:
        """The wheels were stopped from outside (pause, silent link): ramp up from rest."""
        self._omega = 0.0

    def step(self, pose: Pose) -> WheelCommand | None:
        if self._settle is not None:
            if self._settle.step(pose) is not None:
                return STOP
            self._settle = None
            self._attempts += 1
            if (abs(self.error(pose)) <= self._p.heading_tolerance
                    or self._attempts >= self._p.max_turn_attempts):
                return None
        p = self._p
        error = self.error(pose)
        if self._direction == 0.0:
            self._direction = 1.0 if error >= 0.0 else -1.0  # the short way, per attempt
        ahead = self._direction * error - abs(self._omega) * p.latency_frames * FRAME_PERIOD
        creep = 2.0 * p.creep_turn_speed / p.wheel_base
        # Stop when the last creep frame would carry us past the target by more than half;
        # never reverse within an attempt (that oscillates against the robot's lag): a
        # predicted overshoot stops too, and the next attempt turns back after settling.
        if ahead <= creep * FRAME_PERIOD / 2.0:
            return self._stop(pose)
        top = 2.0 * p.turn_speed / p.wheel_base
        rate = min(top, math.sqrt(2.0 * p.angular_accel * ahead),
                   abs(self._omega) + p.angular_accel * FRAME_PERIOD * 4.0)
        self._omega = self._direction * max(rate, creep)
        return to_wheels(0.0, self._omega, p.wheel_base)

    def _stop(self, pose: Pose) -> WheelCommand:
        self._omega = 0.0
        self._direction = 0.0
        self._settle = Settle(self._p.settle_frames)
        self._settle.step(pose)  # the first look: it never ends the settling
        return STOP


class Straight:
    """Drive a signed distance along a fixed line: heading hold with cross-track correction.

    Progress is measured as the projection of the displacement on the line, so a small
    heading error does not lengthen the segment; the speed profile decelerates at
    `params.accel` so the stop lands within a fraction of a millimetre of the target.
    """

    def __init__(self, start: Pose, heading: float, distance: float, speed: float,
                 params: MotionParams) -> None:
        self.start = start
        self.heading = wrap_angle(heading)
        self.distance = distance
        self._dir = 1.0 if distance >= 0.0 else -1.0
        # The line's direction, worked out once (progress and cross_track need it per frame).
        self._ux, self._uy = math.cos(self.heading), math.sin(self.heading)
        self._top = speed
        self._p = params
        self._v = 0.0
        self._settle: Settle | None = None
        self.slow = False

    def progress(self, pose: Pose) -> float:
        """Signed distance travelled along the line (positive in the segment's direction)."""
        ux, uy = self._ux, self._uy
        along = (pose.x - self.start.x) * ux + (pose.y - self.start.y) * uy
        return along * self._dir

    def hold(self) -> None:
        """The wheels were stopped from outside (pause, silent link): ramp up from rest."""
        self._v = 0.0

    def cross_track(self, pose: Pose) -> float:
        """Offset to the left of the line, metres."""
        ux, uy = self._ux, self._uy
        return (pose.y - self.start.y) * ux - (pose.x - self.start.x) * uy

    def step(self, pose: Pose) -> WheelCommand | None:
        if self._settle is not None:
            return None if self._settle.step(pose) is None else STOP
        p = self._p
        ahead = abs(self.distance) - self.progress(pose) - self._v * p.latency_frames * FRAME_PERIOD
        if ahead <= p.creep_speed * FRAME_PERIOD / 2.0:
            self.stop()
            return self.step(pose)
        top = min(self._top, p.slow_speed) if self.slow else self._top
        v = min(top, math.sqrt(2.0 * p.accel * ahead), self._v + p.accel * FRAME_PERIOD * 4.0)
        self._v = max(v, p.creep_speed)
        return to_wheels(self._dir * self._v, self._steer(pose), p.wheel_base)

    def _steer(self, pose: Pose) -> float:
        # Aim back at the line: the heading offset grows with the cross-track error, and
        # its sign flips when reversing because the lateral rate is v * sin(theta - heading).
        p = self._p
        offset = -self._dir * math.atan(p.cross_track_gain * self.cross_track(pose))
        error = wrap_angle(self.heading + offset - pose.theta)
        limit = self._v / (p.wheel_base / 2.0) * 0.5
        return max(-limit, min(limit, p.heading_gain * error))

    def stop(self) -> None:
        """Stop from this frame on (goal reached or contact); done once the robot stands."""
        self._v = 0.0
        if self._settle is None:
            self._settle = Settle(self._p.settle_frames)

    @property
    def stopping(self) -> bool:
        return self._settle is not None
