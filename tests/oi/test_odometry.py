"""Odometry: encoder wrap-around both ways, straight runs, spins, Create 1 integration."""

from __future__ import annotations

import math

import pytest

from btheta_daemon.oi.errors import MissingPacketError
from btheta_daemon.oi.odometry import (
    CREATE2_WHEEL_BASE_MM,
    MM_PER_COUNT,
    Odometry,
    counts_to_mm,
    encoder_delta,
    mm_to_counts,
)
from btheta_daemon.oi.sensors import SensorFrame, wrap_int16
from btheta_daemon.pose import Pose, wrap_angle


def _enc(left: int, right: int) -> SensorFrame:
    return SensorFrame({43: wrap_int16(left), 44: wrap_int16(right)})


@pytest.mark.parametrize(("prev", "cur", "delta"), [
    (65530, 4, 10), (4, 65530, -10), (-6, 4, 10), (4, -6, -10), (32760, -32766, 10),
    (-32766, 32760, -10), (100, 84, -16), (0, 0, 0),
])
def test_encoder_delta_wraps_both_ways(prev: int, cur: int, delta: int) -> None:
    assert encoder_delta(prev, cur) == delta


def test_counts_conversion() -> None:
    assert abs(MM_PER_COUNT - 0.44456) < 1e-5
    assert mm_to_counts(counts_to_mm(123.0)) == pytest.approx(123.0)


def test_first_frame_only_initialises() -> None:
    odo = Odometry()
    assert odo.update(_enc(30000, -12000)) == Pose(0.0, 0.0, 0.0)


def test_straight_run_across_the_wrap() -> None:
    odo = Odometry(initial=Pose(1.0, 2.0, math.pi / 2))
    start = 65000
    for k in range(0, 2001, 17):  # about 2000 counts, crossing 65535 -> 0
        pose = odo.update(_enc(start + k, start + k))
    travelled = counts_to_mm(1989) / 1000.0  # the last k is 1989
    assert pose.x == pytest.approx(1.0, abs=1e-9)
    assert pose.y == pytest.approx(2.0 + travelled)
    assert pose.theta == pytest.approx(math.pi / 2)


def test_reverse_run() -> None:
    odo = Odometry()
    for k in range(0, 1001, 10):
        pose = odo.update(_enc(5 - k, 5 - k))
    assert pose.x == pytest.approx(-counts_to_mm(1000) / 1000.0)


def test_spin_in_place_turns_by_wheel_difference() -> None:
    # A quarter turn: each wheel travels pi/2 * wheel_base / 2 mm.
    counts = mm_to_counts(math.pi / 2 * CREATE2_WHEEL_BASE_MM / 2)
    odo = Odometry()
    steps = 50
    for i in range(steps + 1):
        c = round(counts * i / steps)
        pose = odo.update(_enc(-c, c))
    turned = 2 * counts_to_mm(round(counts)) / CREATE2_WHEEL_BASE_MM
    assert pose.theta == pytest.approx(turned)
    assert turned == pytest.approx(math.pi / 2, abs=0.005)
    assert math.hypot(pose.x, pose.y) < 1e-9


def test_create1_integrates_distance_and_angle() -> None:
    odo = Odometry("create1")
    for _ in range(10):
        odo.update(SensorFrame({19: 100, 20: 0}, "create1"))
    odo.update(SensorFrame({19: 0, 20: 90}, "create1"))
    for _ in range(5):
        pose = odo.update(SensorFrame({19: 100, 20: 0}, "create1"))
    assert pose.x == pytest.approx(1.0)
    assert pose.y == pytest.approx(0.5)
    assert pose.theta == pytest.approx(math.pi / 2)


def test_missing_packets_raise() -> None:
    with pytest.raises(MissingPacketError, match="43"):
        Odometry().update(SensorFrame({19: 1, 20: 1}))
    with pytest.raises(MissingPacketError, match="19"):
        Odometry("create1").update(SensorFrame({43: 1, 44: 1}, "create1"))


def test_reset() -> None:
    odo = Odometry()
    odo.update(_enc(0, 0))
    odo.update(_enc(100, 100))
    odo.reset(Pose(5.0, 5.0, 0.0))
    assert odo.update(_enc(900, 900)) == Pose(5.0, 5.0, 0.0)


def test_arc_is_integrated_exactly() -> None:
    # Right wheel faster: a CCW arc of radius r; after a half circle the robot is at (0, 2r).
    radius_mm = 500.0
    omega_per_step = math.pi / 200
    d_right = omega_per_step * (radius_mm + CREATE2_WHEEL_BASE_MM / 2)
    d_left = omega_per_step * (radius_mm - CREATE2_WHEEL_BASE_MM / 2)
    odo = Odometry()
    left = right = 0.0
    for _ in range(201):
        pose = odo.update(_enc(round(mm_to_counts(left)), round(mm_to_counts(right))))
        left += d_left
        right += d_right
    assert abs(wrap_angle(pose.theta - math.pi)) < 0.01
    assert pose.x == pytest.approx(0.0, abs=0.003)
    assert pose.y == pytest.approx(2 * radius_mm / 1000.0, abs=0.003)


def _quarter_turns(odo: Odometry, quarters: int) -> Pose:
    counts = mm_to_counts(math.pi / 2 * CREATE2_WHEEL_BASE_MM / 2) * quarters
    odo.update(_enc(0, 0))
    pose = odo.pose
    for i in range(1, 101):
        c = round(counts * i / 100)
        pose = odo.update(_enc(-c, c))
    return pose


def test_turn_scale_divides_every_turn() -> None:
    # The wheels report 2 % more turn than the robot makes: a scale of 1.02 takes it out.
    exact = _quarter_turns(Odometry(), 1)
    scaled = _quarter_turns(Odometry(turn_scale=1.02), 1)
    assert scaled.theta == pytest.approx(exact.theta / 1.02, abs=1e-9)


def test_calibrate_reinterprets_the_heading_turned_so_far() -> None:
    odo = Odometry(initial=Pose(0.0, 0.0, 0.3))
    reported = _quarter_turns(odo, 3)  # 3 quarter turns as the wheels count them
    odo.calibrate(1.05)
    assert odo.turn_scale == 1.05
    turned = wrap_angle(reported.theta - 0.3) + 2 * math.pi  # 4.71 rad, unwrapped
    assert wrap_angle(odo.pose.theta - (0.3 + turned / 1.05)) == pytest.approx(0.0, abs=1e-9)
    odo.reset(Pose(1.0, 2.0, 0.0))
    assert odo.turn_scale == 1.05  # the robot's geometry survives a re-anchoring
    with pytest.raises(ValueError, match="positive"):
        odo.calibrate(0.0)
