"""The simulated robot's body: wheels, encoders, pose, sensors, and the packet value table.

One `step` moves the disc for a tick (acceleration-limited wheels, exact arc, contact with
the map), one `sense` refreshes every sensor packet's value in `table` (indexed by packet
id, see sim/frames.py). Cheap lower bounds of the clearance skip the exact geometry and
the IR rays whenever no obstacle is near, which is most of the time.
"""

from __future__ import annotations

import math
import random

from btheta_daemon.oi.sensors import wrap_int16
from btheta_daemon.pose import Pose
from btheta_daemon.sim.battery import (
    IDLE_MA,
    MAIN_BRUSH_MA,
    SIDE_BRUSH_MA,
    TEMPERATURE_C,
    Battery,
    wheel_current,
)
from btheta_daemon.sim.contact import BUMPER_TRAVEL, Nearest, bump_bits, move_disc
from btheta_daemon.sim.faults import LOW_CHARGE_FRACTION, FaultConfig
from btheta_daemon.sim.frames import new_table
from btheta_daemon.sim.geometry import Clearance
from btheta_daemon.sim.kinematics import STOPPED, WheelPair, arc_step, ramp_wheels
from btheta_daemon.sim.models import RobotSpec
from btheta_daemon.sim.sensors_model import (
    CLIFF_DROP_SIGNAL,
    CLIFF_FLOOR_SIGNAL,
    IR_RANGE,
    LIGHT_BUMP_ANGLES,
    NOTHING_SEEN,
    WALL_ANGLE,
    WALL_SIGNAL_DIVISOR,
    IrCaster,
    IrReading,
    cliff_flags,
)
from btheta_daemon.sim.world import WorldMap

# Packet 14 bits (spec p. 24): right wheel 3, left wheel 4.
_OC_RIGHT_WHEEL = 0x08
_OC_LEFT_WHEEL = 0x10
# Motors (138) bits (spec p. 15): 0 side brush, 2 main brush.
_SIDE_BRUSH = 0x01
_MAIN_BRUSH = 0x04
# Stasis (58) reports forward progress above this speed, m/s (spec p. 32: 0 when turning
# in place, backing or stopped).
STASIS_MIN_SPEED = 0.01
_INT16 = 32767
_MM = 1000.0


def _clamp16(value: float) -> int:
    return max(-_INT16 - 1, min(_INT16, int(value)))


class Body:
    """Physical state of one simulated robot; SimRobot drives it tick by tick."""

    def __init__(self, world: WorldMap, clearance: Clearance, spec: RobotSpec,
                 faults: FaultConfig, rng: random.Random, pose: Pose) -> None:
        self._world = world
        self._clearance = clearance
        self._nearest = Nearest(clearance)
        self._spec = spec
        self._faults = faults
        self._rng = rng
        self._caster = IrCaster(world, clearance.lower_grid)
        self._origin = world.origin
        self._res = world.resolution
        self._c2 = spec.model == "create2"
        self.x, self.y, self.theta = pose.x, pose.y, pose.theta
        self.wheels = STOPPED
        self.target = STOPPED
        self.counts_left = 0.0
        self.counts_right = 0.0
        self._distance_mm = 0.0
        self._angle_deg = 0.0
        self.motors = 0
        self.forced_drop = (False, False)
        self.fallen = False
        self.pushing = False
        self.via: tuple[float, float] | None = None  # contact point of this tick's slide
        self.forward_speed = 0.0
        self.bump = (False, False)
        self.cliffs: tuple[bool, ...] = (False, False, False, False)
        self._cliffs_written: tuple[bool, ...] = ()
        self.drops = (False, False)
        self.battery = Battery(spec.model)
        self.table = new_table()
        self._coarse = 0.0
        # The light bumper readings last written to the table (read_all hands back the same
        # tuple while nothing changed: the table already holds them).
        self._ir_written: tuple[IrReading, ...] | None = None
        self._stuck: str | None = None
        self._set_requested(0, 0, 0, 0)
        self.table[26] = int(self.battery.spec.capacity_mah)
        self.table[24] = TEMPERATURE_C

    # --- commands ----------------------------------------------------------------
    def command(self, target: WheelPair, requested: tuple[int, int] | None = None,
                direct: tuple[int, int] | None = None) -> None:
        """New wheel targets; requested = Drive's (velocity, radius), direct = (right, left)."""
        self.target = target
        table = self.table
        if requested is not None:
            table[39], table[40] = requested
            table[41] = round(target.right * _MM)
            table[42] = round(target.left * _MM)
        if direct is not None:
            table[41], table[42] = direct

    def stop(self) -> None:
        """All motors off at once (a Safe-mode trip, a mode change to Passive or Off)."""
        self.target = self.wheels = STOPPED
        self.motors = 0
        self._set_requested(0, 0, 0, 0)

    def reboot(self) -> None:
        """Reset (7): the firmware restarts, its counters from zero."""
        self.stop()
        self.counts_left = self.counts_right = 0.0
        self._distance_mm = self._angle_deg = 0.0

    def _set_requested(self, velocity: int, radius: int, right: int, left: int) -> None:
        self.table[39:43] = [velocity, radius, right, left]

    def report_counters(self) -> None:
        """Packets 19 / 20 are read: report the whole mm / degrees, keep the remainder."""
        distance = _clamp16(self._distance_mm)
        angle = _clamp16(self._angle_deg)
        self._distance_mm = 0.0 if abs(self._distance_mm) > _INT16 else self._distance_mm - distance
        self._angle_deg = 0.0 if abs(self._angle_deg) > _INT16 else self._angle_deg - angle
        self.table[19] = distance
        self.table[20] = angle

    # --- one tick ------------------------------------------------------------------
    def step(self, dt: float, time: float) -> None:
        """Turn the wheels for dt and move the disc as far as the map lets it."""
        faults = self._faults
        wheels = ramp_wheels(self.wheels, self.target, dt)
        stuck = faults.stuck_wheel if time >= faults.stuck_wheel_at else None
        self._stuck = stuck
        if stuck == "left":
            wheels = WheelPair(wheels.right, 0.0)
        elif stuck == "right":
            wheels = WheelPair(0.0, wheels.left)
        self.wheels = wheels
        self.via = None
        right, left = wheels.right, wheels.left
        if right == 0.0 and left == 0.0:
            self.pushing, self.forward_speed = False, 0.0
            return
        self._count(right, left, dt)
        if any(self.drops) or self.fallen:
            self.pushing, self.forward_speed = False, 0.0
            return  # wheels in the air: they spin, the body stays
        slip = faults.wheel_slip
        if slip > 0.0:
            rand = self._rng.random
            right *= 1.0 - min(1.0, 2.0 * slip * rand())
            left *= 1.0 - min(1.0, 2.0 * slip * rand())
        self._move(right, left, dt)

    def _count(self, right: float, left: float, dt: float) -> None:
        # The encoders are not quadrature: they count in the direction the speed controller
        # drives the wheel (spec p. 30), here the ramped wheel velocity. A wheel spinning
        # against a wall or slipping still counts; no force in this model turns a wheel
        # against its drive, so the sign is the wheel's own.
        scale = self._faults.encoder_scale * dt
        dr, dl = right * scale, left * scale
        per_count = self._spec.metres_per_count
        self.counts_right += dr / per_count
        self.counts_left += dl / per_count
        self._distance_mm += (dr + dl) * (_MM / 2.0)
        self._angle_deg += math.degrees((dr - dl) / self._spec.wheel_base)

    def _move(self, right: float, left: float, dt: float) -> None:
        x, y, theta = self.x, self.y, self.theta
        nx, ny, ntheta = arc_step(x, y, theta, right, left, self._spec.wheel_base, dt)
        move = move_disc(self._nearest, x, y, nx, ny, self._spec.radius, self._coarse)
        self.pushing = move.blocked
        self.via = move.via
        self.forward_speed = ((move.x - x) * math.cos(theta)
                              + (move.y - y) * math.sin(theta)) / dt
        self.x, self.y = move.x, move.y
        self.theta = math.remainder(ntheta, math.tau)
        if self._world.cliff is not None and self._world.is_cliff(self.x, self.y):
            self.fallen = True  # drove over a drop (Full mode): it is stuck there

    # --- sensors -------------------------------------------------------------------
    def sense(self, time: float, dt: float) -> None:
        """Refresh every packet value from the physical state (dt: battery drain time)."""
        x, y, theta = self.x, self.y, self.theta
        radius = self._spec.radius
        ox, oy = self._origin
        coarse = self._clearance.lower_bound_px((x - ox) / self._res,
                                                (y - oy) / self._res) * self._res
        self._coarse = coarse
        if coarse > radius + BUMPER_TRAVEL:
            self.bump = (False, False)
        else:
            self.bump = bump_bits(self._nearest, x, y, theta, radius)
        self._sense_hazards(time)
        self._sense_ir(x, y, theta, radius, coarse)
        self._sense_motion(dt)

    def _sense_hazards(self, time: float) -> None:
        faults = self._faults
        if faults.battery_low_at is not None and time >= faults.battery_low_at:
            battery = self.battery
            battery.charge_mah = min(battery.charge_mah,
                                     battery.spec.capacity_mah * LOW_CHARGE_FRACTION)
        if faults.cliff_at is not None and time >= faults.cliff_at:
            self.cliffs = (True, True, True, True)
        else:
            self.cliffs = cliff_flags(self._world, self.x, self.y, self.theta)
        dropped = (faults.wheel_drop_at is not None and time >= faults.wheel_drop_at) \
            or self.fallen
        left, right = (True, True) if dropped else self.forced_drop
        self.drops = (left, right)
        table = self.table
        bump_left, bump_right = self.bump
        table[7] = bump_right | bump_left << 1 | right << 2 | left << 3
        if self.cliffs == self._cliffs_written:
            return  # the usual case: nothing under the cliff sensors changed
        self._cliffs_written = self.cliffs
        for pid, cliff in zip((9, 10, 11, 12), self.cliffs, strict=True):
            table[pid] = int(cliff)
            table[pid + 19] = CLIFF_DROP_SIGNAL if cliff else CLIFF_FLOOR_SIGNAL

    def _sense_ir(self, x: float, y: float, theta: float, radius: float,
                  coarse: float) -> None:
        table = self.table
        if self._c2:
            readings = self._caster.read_all(x, y, theta, LIGHT_BUMP_ANGLES, radius, coarse)
            if readings is self._ir_written:
                return  # packets 8, 27 and 45-51 hold these readings already
            self._ir_written = readings
            bits = 0
            for i, reading in enumerate(readings):
                bits |= reading.detected << i
                table[46 + i] = reading.signal
            table[45] = bits
            wall = readings[5]
        elif coarse < radius + IR_RANGE:
            wall = self._caster.read(x, y, theta, WALL_ANGLE, radius)
        else:
            wall = NOTHING_SEEN
        table[8] = int(wall.detected)
        table[27] = wall.signal // WALL_SIGNAL_DIVISOR

    def _sense_motion(self, dt: float) -> None:
        table = self.table
        right, left = self.wheels.right, self.wheels.left
        stuck = self._stuck
        stall_r = stuck == "right" and self.target.right != 0.0
        stall_l = stuck == "left" and self.target.left != 0.0
        i_right = wheel_current(right, self.pushing, stall_r)
        i_left = wheel_current(left, self.pushing, stall_l)
        main = MAIN_BRUSH_MA if self.motors & _MAIN_BRUSH else 0.0
        side = SIDE_BRUSH_MA if self.motors & _SIDE_BRUSH else 0.0
        table[14] = (_OC_RIGHT_WHEEL if stall_r else 0) | (_OC_LEFT_WHEEL if stall_l else 0)
        table[43] = wrap_int16(math.floor(self.counts_left))
        table[44] = wrap_int16(math.floor(self.counts_right))
        table[54], table[55] = int(i_left), int(i_right)
        table[56], table[57] = int(main), int(side)
        table[58] = int(self.forward_speed > STASIS_MIN_SPEED)
        battery = self.battery
        battery.drain(IDLE_MA + abs(i_left) + abs(i_right) + main + side, dt)
        table[22] = int(battery.voltage_mv)
        table[23] = int(battery.current_ma)
        table[25] = int(battery.charge_mah)

    def safety_tripped(self) -> bool:
        """A Safe-mode condition (spec p. 7): a wheel drop, or a cliff while moving forward
        (or backward with a turn radius under the robot's radius)."""
        if any(self.drops):
            return True
        if not any(self.cliffs):
            return False
        for pair in (self.target, self.wheels):
            velocity = (pair.right + pair.left) / 2.0
            omega = (pair.right - pair.left) / self._spec.wheel_base
            if velocity > 0.0:
                return True
            if omega != 0.0 and abs(velocity / omega) < self._spec.radius:
                return True
        return False
