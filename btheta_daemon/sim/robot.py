"""SimRobot: a byte-exact simulated Create, fed OI bytes and advanced in 15 ms ticks.

The caller owns time: `receive(data)` obeys commands at once (Sensors / Query List
replies are queued immediately), `advance()` runs one 15 ms tick (motion, sensors, safety,
one stream frame), `read_output()` returns the bytes that reached the wire. The robot
never reads a clock. Modes follow spec p. 7-10 (sim/modes.py), the link its baud rate
(sim/link.py), the body never enters an obstacle (sim/contact.py).
"""

from __future__ import annotations

import random
from collections.abc import Callable

from btheta_daemon.oi import commands as oc
from btheta_daemon.oi.command_base import Command
from btheta_daemon.oi.command_decoder import CommandDecoder
from btheta_daemon.oi.errors import OIError
from btheta_daemon.oi.packets import RobotModel, valid_ids
from btheta_daemon.pose import Pose, wrap_angle
from btheta_daemon.sim.body import Body
from btheta_daemon.sim.errors import SimError
from btheta_daemon.sim.faults import FaultConfig, LinkFaults
from btheta_daemon.sim.frames import FrameEncoder, ReplyEncoder
from btheta_daemon.sim.geometry import Clearance
from btheta_daemon.sim.kinematics import (
    WheelPair,
    wheels_from_direct,
    wheels_from_drive,
    wheels_from_pwm,
)
from btheta_daemon.sim.link import BAUD_CODES, UartTx
from btheta_daemon.sim.models import SPECS, RobotSpec
from btheta_daemon.sim.modes import ACTIVE_MODES, MODE_CHANGES, OIMode, accepts
from btheta_daemon.sim.world import WorldMap

# The OI updates its sensors and sends stream frames every 15 ms (spec p. 21).
TICK = 0.015
# What a Create 2 prints after Reset (7): boot loader and firmware lines ending with the
# version tag the spec tells users to look for (p. 27). Modelled on published boot logs;
# 3.4.1 is the first release whose distance and angle packets are right (p. 41).
CREATE2_BANNER = (
    b"bl-start\r\n"
    b"STR730\r\n"
    b"bootloader id: #x47186549 82ECCFFF\r\n"
    b"bootloader info rev: #xF000\r\n"
    b"bootloader rev: #x0001\r\n"
    b"2007-05-14-1715-L   \r\n"
    b"Roomba by iRobot!\r\n"
    b"str730\r\n"
    b"2015-08-24-1648-L   \r\n"
    b"battery-current-zero 258\r\n"
    b"\r\n"
    b"r3_robot/tags/release-3.4.1:6080 CLEAN\r\n"
    b"\r\n"
    b"bsp_trip_adc 0\r\n"
    b"battery-current-quiescent-raw 524  battery-current-zero 510\r\n"
    b"\r\n"
)

# Byte strings whose decoded commands are kept (a run sends a few hundred distinct ones).
DECODED_LIMIT = 1024

TickHook = Callable[["SimRobot"], None]


class SimRobot:
    """A simulated Create 2 or Create 1 on a WorldMap, speaking the Open Interface."""

    def __init__(self, world: WorldMap, model: RobotModel = "create2",
                 start: Pose | None = None, faults: FaultConfig | None = None,
                 seed: int = 0, record_trajectory: bool = True) -> None:
        self.world = world
        self.spec: RobotSpec = SPECS[model]
        self.model: RobotModel = model
        self.faults = faults or FaultConfig()
        self._rng = random.Random(seed)
        self._clearance = Clearance(world)
        pose = start or world.start
        if pose is None:
            raise SimError(f"map {world.name} has no start pose; give the robot one")
        if not self._clearance.is_valid(pose.x, pose.y, self.spec.radius):
            raise SimError(f"start ({pose.x:.3f}, {pose.y:.3f}) on map {world.name} puts "
                           f"the robot inside an obstacle; choose a free start")
        self._valid_ids = valid_ids(model)
        self._link_faults = LinkFaults(self.faults, random.Random(seed + 1))
        self._uart = UartTx(self.spec.baud, TICK, self._link_faults.apply)
        self._decoder = CommandDecoder(model)
        self._decoded: dict[bytes, tuple[Command, ...]] = {}
        # Drive Direct's wheel targets by (right, left) mm/s, as _decoded keeps commands.
        self._direct: dict[tuple[int, int], WheelPair] = {}
        self.body = Body(world, self._clearance, self.spec, self.faults, self._rng, pose)
        self._time = 0.0
        self._ticks = 0  # standard 15 ms ticks run
        self._odd_time = 0.0  # time run in ticks of any other length
        self._mode = OIMode.OFF
        self._stream: FrameEncoder | None = None
        self._stream_paused = False
        self._replies: dict[tuple[int, ...], ReplyEncoder] = {}
        self._link_alive = True
        self._asleep = False
        self._last_command = 0.0
        # The true centre path: one point per tick, plus the contact point of a tick that
        # slid along an obstacle, so straight pieces between points never enter one.
        self.trajectory: list[tuple[float, float]] = [(pose.x, pose.y)]
        self._record = record_trajectory
        self.on_tick: TickHook | None = None
        self.body.sense(self._time, 0.0)

    # --- what the caller may look at (never visible through the OI) -----------------
    @property
    def time(self) -> float:
        """Simulated seconds since the robot was created."""
        return self._time

    @property
    def tick(self) -> float:
        return TICK

    @property
    def true_pose(self) -> Pose:
        """Where the robot really is, in the map frame."""
        body = self.body
        return Pose(body.x, body.y, wrap_angle(body.theta))

    @property
    def oi_mode(self) -> OIMode:
        return self._mode

    @property
    def wheel_velocities(self) -> WheelPair:
        """Actual wheel surface speeds in m/s (right, left)."""
        return self.body.wheels

    @property
    def baud(self) -> int:
        return self._uart.baud

    @property
    def link_alive(self) -> bool:
        """False once the drop_link_at fault fired: transports report the link lost."""
        return self._link_alive

    @property
    def silent(self) -> bool:
        """True while the robot answers nothing: the silent_at fault, or asleep."""
        at = self.faults.silent_at
        return self._asleep or (at is not None and self._time >= at)

    @property
    def asleep(self) -> bool:
        return self._asleep

    def wake(self) -> None:
        """A pulse on the BRC pin: a sleeping OI wakes up, in Off mode (spec p. 4, p. 7)."""
        self._asleep = False
        self._last_command = self._time

    @property
    def uart(self) -> UartTx:
        return self._uart

    @property
    def link_faults(self) -> LinkFaults:
        return self._link_faults

    @property
    def streaming(self) -> bool:
        return self._stream is not None and not self._stream_paused

    def lift(self, left: bool, right: bool) -> None:
        """Set the wheel drop switches, as lifting the robot would (tests, safety)."""
        self.body.forced_drop = (left, right)

    # --- the OI -------------------------------------------------------------------
    def receive(self, data: bytes) -> None:
        """Bytes the robot's serial port received; commands are obeyed at once."""
        if not self._link_alive or self.silent:
            return
        for command in self._decode(data):
            self._last_command = self._time
            self._obey(command)

    def _decode(self, data: bytes) -> tuple[Command, ...]:
        # A controller sends the same few byte strings frame after frame (Drive Direct at
        # the current speeds): whole commands are decoded once (commands are immutable).
        if self._decoder.pending:  # the end of a command split across writes
            return tuple(self._decoder.feed(data))
        key = bytes(data)
        commands = self._decoded.get(key)
        if commands is not None:
            return commands
        commands = tuple(self._decoder.feed(data))
        if not self._decoder.pending:
            if len(self._decoded) >= DECODED_LIMIT:
                self._decoded.clear()
            self._decoded[key] = commands
        return commands

    def advance(self, dt: float = TICK) -> None:
        """Run one OI cycle of dt seconds (the OI's 15 ms by default)."""
        step = dt
        # Standard ticks are counted, not summed, so t = n * 15 ms exactly and a fault
        # at a round time fires on the tick that reaches it.
        if step == TICK:
            self._ticks += 1
        else:
            self._odd_time += step
        self._time = self._ticks * TICK + self._odd_time
        self._check_link()
        self._check_sleep()
        body = self.body
        body.step(step, self._time)
        body.sense(self._time, step)
        if self._mode == OIMode.SAFE and body.safety_tripped():
            self._enter(OIMode.PASSIVE)  # stops all motors (spec p. 7)
        self._uart.tick(step)
        if self._stream is not None and not self._stream_paused and self._mode != OIMode.OFF:
            self._send(self._stream_bytes(self._stream))
        if self._record:
            if body.via is not None:
                self.trajectory.append(body.via)
            self.trajectory.append((body.x, body.y))
        if self.on_tick is not None:
            self.on_tick(self)

    def read_output(self) -> bytes:
        """Bytes the robot sent since the last call (at most the link's rate)."""
        return self._uart.take()

    # --- internals ----------------------------------------------------------------
    def _check_link(self) -> None:
        at = self.faults.drop_link_at
        if at is None:
            return
        back = self.faults.link_back_after
        down = self._time >= at and (back is None or self._time < at + back)
        if self._link_alive and down:
            self._link_alive = False
            self._uart.clear()
        elif not self._link_alive and not down:
            self._link_alive = True  # the device is back; the OI never noticed

    def _check_sleep(self) -> None:
        after = self.faults.passive_sleep_after
        if (after is not None and self._mode == OIMode.PASSIVE and not self._asleep
                and self._time - self._last_command >= after):
            self._enter(OIMode.OFF)
            self._asleep = True

    def _send(self, data: bytes, lossless: bool = False) -> None:
        if self._link_alive and not self.silent:
            self._uart.enqueue(data, lossless=lossless)

    def _stream_bytes(self, encoder: FrameEncoder) -> bytes:
        table = self.body.table
        table[38] = len(encoder.ids)
        if encoder.resets_counters:
            self.body.report_counters()
        return encoder.encode(table)

    def _obey(self, command: Command) -> None:
        name = type(command).__name__
        if not accepts(self._mode, name):
            return
        handler = _HANDLERS.get(name)
        if handler is not None:
            handler(self, command)
        new_mode = MODE_CHANGES.get(name)
        if new_mode is not None:
            self._enter(new_mode)

    def _enter(self, mode: OIMode) -> None:
        if mode in (OIMode.PASSIVE, OIMode.OFF):
            self.body.stop()
        if mode == OIMode.OFF:
            self._stream = None
        if mode in (OIMode.SAFE, OIMode.FULL) and self._mode not in ACTIVE_MODES:
            return  # Safe / Full only from an active OI (spec p. 10)
        if mode == OIMode.PASSIVE:
            self._last_command = self._time  # the power-saving countdown starts now
        self._mode = mode
        # Off stays 0; the offset quirk shifts the active modes only.
        self.body.table[35] = int(mode) + (self.faults.mode_offset if mode else 0)

    def _reset(self, _: Command) -> None:
        self._uart.clear()
        self._uart.set_baud(self.spec.baud)
        self._decoder.reset()
        self._stream = None
        self._stream_paused = False
        self.body.reboot()
        self._send(CREATE2_BANNER, lossless=True)

    def _baud(self, command: Command) -> None:
        assert isinstance(command, oc.Baud)
        if 0 <= command.code < len(BAUD_CODES):
            self._uart.set_baud(BAUD_CODES[command.code])

    def _drive(self, command: Command) -> None:
        assert isinstance(command, oc.Drive)
        # Packet 40 is signed: the straight value 0x8000 reads back as -32768.
        radius = command.radius - 0x10000 if command.radius > 0x7FFF else command.radius
        target = wheels_from_drive(command.velocity, command.radius, self.spec.wheel_base)
        self.body.command(target, requested=(command.velocity, radius))

    def _drive_direct(self, command: Command) -> None:
        assert isinstance(command, oc.DriveDirect)
        key = (command.right, command.left)
        target = self._direct.get(key)
        if target is None:
            if len(self._direct) >= DECODED_LIMIT:
                self._direct.clear()
            target = self._direct[key] = wheels_from_direct(*key)
        self.body.command(target, direct=key)

    def _drive_pwm(self, command: Command) -> None:
        assert isinstance(command, oc.DrivePwm)
        self.body.command(wheels_from_pwm(command.right, command.left))

    def _motors(self, command: Command) -> None:
        assert isinstance(command, oc.Motors)
        self.body.motors = command.bits

    def _sensors(self, command: Command) -> None:
        assert isinstance(command, oc.Sensors)
        self._reply((command.packet_id,))

    def _query(self, command: Command) -> None:
        assert isinstance(command, oc.QueryList)
        self._reply(command.ids)

    def _reply(self, ids: tuple[int, ...]) -> None:
        # A request naming a packet the model lacks gets no answer at all.
        if not ids or not all(pid in self._valid_ids for pid in ids):
            return
        encoder = self._replies.get(ids)
        if encoder is None:
            encoder = self._replies[ids] = ReplyEncoder(ids, self.model)
        if encoder.resets_counters:
            self.body.report_counters()
        self._send(encoder.encode(self.body.table))

    def _stream_cmd(self, command: Command) -> None:
        assert isinstance(command, oc.Stream)
        if not command.ids:
            self._stream = None  # 148 0 stops the stream (spec p. 21)
            return
        if not all(pid in self._valid_ids for pid in command.ids):
            return
        try:
            self._stream = FrameEncoder(command.ids, self.model)
        except OIError:
            return  # n would not fit in one byte: the OI cannot frame it
        self._stream_paused = False

    def _pause_resume(self, command: Command) -> None:
        assert isinstance(command, oc.PauseResumeStream)
        self._stream_paused = not command.resume


_HANDLERS: dict[str, Callable[[SimRobot, Command], None]] = {
    "Reset": SimRobot._reset,
    "Baud": SimRobot._baud,
    "Drive": SimRobot._drive,
    "DriveDirect": SimRobot._drive_direct,
    "DrivePwm": SimRobot._drive_pwm,
    "Motors": SimRobot._motors,
    "Sensors": SimRobot._sensors,
    "QueryList": SimRobot._query,
    "Stream": SimRobot._stream_cmd,
    "PauseResumeStream": SimRobot._pause_resume,
}
