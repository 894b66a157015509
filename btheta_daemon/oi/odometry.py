"""Dead reckoning from sensor frames: the robot's pose in metres and radians.

Create 2: wheel encoder counts (packets 43/44), cumulative 16-bit values that roll over,
converted with N * pi * 72.0 / 508.8 mm (spec p. 30-31); the distance/angle packets are
wrong on early firmware (p. 27, p. 41). Create 1: no encoders, so the distance (19, mm)
and angle (20, degrees, CCW positive) packets are integrated; they reset on every read.
The simulator imports the geometry constants below so both sides share one set.
"""

from __future__ import annotations

import math
from typing import Final

from btheta_daemon.oi.errors import MissingPacketError
from btheta_daemon.oi.packets import RobotModel
from btheta_daemon.oi.sensor_frame import SensorFrame
from btheta_daemon.pose import Pose, wrap_angle

COUNTS_PER_REV: Final = 508.8  # encoder counts per wheel turn (spec p. 31)
WHEEL_DIAMETER_MM: Final = 72.0  # Create 2 wheel diameter (spec p. 31)
MM_PER_COUNT: Final = math.pi * WHEEL_DIAMETER_MM / COUNTS_PER_REV  # 0.44456 mm (p. 31)
COUNTS_PER_MM: Final = 1.0 / MM_PER_COUNT
CREATE2_WHEEL_BASE_MM: Final = 235.0  # wheel base (spec p. 5 dimensions drawing)
CREATE1_WHEEL_BASE_MM: Final = 258.0  # Create 1 wheel base (Create OI manual p. 19, packet 20)
WHEEL_BASE_MM: Final[dict[RobotModel, float]] = {
    "create1": CREATE1_WHEEL_BASE_MM, "create2": CREATE2_WHEEL_BASE_MM}
ENCODER_MODULUS: Final = 0x10000  # packets 43/44 are 16 bits and roll over (p. 30)
_HALF: Final = 0x8000
_MM: Final = 1000.0  # mm per metre
_TINY_TURN: Final = 1e-9  # rad; below this sin(x)/x is 1 to double precision


def counts_to_mm(counts: float) -> float:
    """Wheel travel in mm for a number of Create 2 encoder counts (spec p. 31)."""
    return counts * MM_PER_COUNT


def mm_to_counts(mm: float) -> float:
    """Encoder counts for a wheel travel in mm (the simulator's direction)."""
    return mm * COUNTS_PER_MM


def encoder_delta(previous: int, current: int) -> int:
    """Counts moved between two readings, correct across the 16-bit roll-over either way.

    Valid while a wheel moves less than half the modulus (32768 counts, ~14.5 m) per frame.
    """
    return ((current - previous + _HALF) & 0xFFFF) - _HALF


def _advance(pose: Pose, distance_m: float, dtheta: float) -> Pose:
    """Move along a circular arc of this length and turn: exact for constant wheel speeds.

    The chord of an arc of length d turning by dtheta is d * sin(dtheta/2) / (dtheta/2),
    along the mean heading.
    """
    half = dtheta / 2.0
    chord = distance_m if abs(half) < _TINY_TURN else distance_m * math.sin(half) / half
    heading = pose.theta + half
    return Pose(pose.x + chord * math.cos(heading), pose.y + chord * math.sin(heading),
                wrap_angle(pose.theta + dtheta))


class Odometry:
    """Integrates frames into a pose; feed every frame in order (see `update`).

    `turn_scale` is how many radians the wheels report per true radian of turn (1 for
    exact geometry; measured by daemon/calibration.py): every turn is divided by it.
    """

    def __init__(self, model: RobotModel = "create2", initial: Pose | None = None,
                 turn_scale: float = 1.0) -> None:
        self._model: RobotModel = model
        self._pose = initial if initial is not None else Pose(0.0, 0.0, 0.0)
        self._last: tuple[int, int] | None = None
        self._turn_scale = turn_scale
        self._theta0 = self._pose.theta
        self._turned = 0.0  # net turn the wheels reported since theta0, unscaled, rad

    @property
    def pose(self) -> Pose:
        return self._pose

    @property
    def turn_scale(self) -> float:
        return self._turn_scale

    def calibrate(self, turn_scale: float) -> None:
        """Adopt a measured turn scale: from now on, and for the heading turned so far
        (the position already integrated keeps its error)."""
        if not turn_scale > 0.0:
            raise ValueError(f"turn scale {turn_scale} must be positive")
        self._turn_scale = turn_scale
        p = self._pose
        self._pose = Pose(p.x, p.y, wrap_angle(self._theta0 + self._turned / turn_scale))

    def reset(self, pose: Pose | None = None) -> None:
        """Restart from pose (default the origin); the next Create 2 frame re-initialises.
        The turn scale is the robot's and is kept."""
        self._pose = pose if pose is not None else Pose(0.0, 0.0, 0.0)
        self._last = None
        self._theta0 = self._pose.theta
        self._turned = 0.0

    def _move(self, distance_m: float, turn: float) -> None:
        self._turned += turn
        self._pose = _advance(self._pose, distance_m, turn / self._turn_scale)

    def update(self, frame: SensorFrame) -> Pose:
        """The pose after this frame. Create 2: the first frame only records the counts."""
        if self._model == "create2":
            self._update_encoders(frame)
        else:
            self._update_distance_angle(frame)
        return self._pose

    def _update_encoders(self, frame: SensorFrame) -> None:
        values = frame.values
        left, right = values.get(43), values.get(44)
        if left is None or right is None:
            raise MissingPacketError(
                "Create 2 odometry needs encoder packets 43 and 44: stream group 100 or 101")
        last = self._last
        if last is not None:
            # counts_to_mm(encoder_delta(...)) of each wheel, inlined: this runs every frame.
            d_left = (((left - last[0] + _HALF) & 0xFFFF) - _HALF) * MM_PER_COUNT
            d_right = (((right - last[1] + _HALF) & 0xFFFF) - _HALF) * MM_PER_COUNT
            self._move((d_left + d_right) / 2.0 / _MM, (d_right - d_left) / CREATE2_WHEEL_BASE_MM)
        self._last = (left, right)

    def _update_distance_angle(self, frame: SensorFrame) -> None:
        distance, angle = frame.distance_mm, frame.angle_deg
        if distance is None or angle is None:
            raise MissingPacketError(
                "Create 1 odometry needs packets 19 and 20: stream group 2 or 6")
        self._move(distance / _MM, math.radians(angle))
