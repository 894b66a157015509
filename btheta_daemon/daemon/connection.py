"""The link to the robot in phases: open, Start, Safe, stream, and the clean shutdown.

The phase is an explicit enum and every transition is checked against a table, so a
command can never be sent in the wrong state (a Drive before Safe, a Stream after the
shutdown). Every failure goes through `_fail`, which keeps the first error: later errors
are consequences and only logged. ONE task reads the transport and feeds the StreamParser;
each decoded frame goes to the `on_frame` callback the runner supplies, in order.
"""

from __future__ import annotations

import asyncio
import contextlib
import enum
import math
from collections.abc import Awaitable, Callable
from typing import Final

import structlog

from btheta_daemon.daemon.errors import DaemonError
from btheta_daemon.daemon.primitives import FRAME_PERIOD, WheelCommand
from btheta_daemon.oi.commands import Command, DriveDirect, Safe, Start, Stream, describe, encode
from btheta_daemon.oi.packets import RobotModel
from btheta_daemon.oi.sensor_frame import SensorFrame
from btheta_daemon.oi.stream import StreamParser, stream_frame_size
from btheta_daemon.tasks import cancel_and_reap
from btheta_daemon.transport.base import LinkLostError, Transport, TransportError

log = structlog.get_logger(__name__)

# Packets the daemon streams (ids from the Create 2 OI spec pp. 23-32): bumps and wheel
# drops 7, cliffs 9-12, overcurrents 14, charging state 21, voltage 22, charge 25,
# capacity 26, OI mode 35; Create 2: encoders 43/44, light bumper 45, wheel currents
# 54/55 (pushing against something), stasis 58; Create 1 (no encoder packets): distance
# 19 and angle 20.
_COMMON: Final = (7, 9, 10, 11, 12, 14, 21, 22, 25, 26, 35)
STREAM_IDS: Final[dict[RobotModel, tuple[int, ...]]] = {
    "create2": (*_COMMON, 43, 44, 45, 54, 55, 58),
    "create1": (*_COMMON, 19, 20),
}
# 8N1 framing: 10 bits on the wire per byte (spec p. 4).
BITS_PER_BYTE: Final = 10
# Wait after Start / Safe before the next command; the spec asks for a pause after a mode
# change (p. 9 mentions 20 ms between Start and the next command on some firmware).
MODE_SETTLE: Final = 0.02


def frame_budget(baud: int) -> int:
    """Bytes that fit in one 15 ms stream slot at this baud rate (172 at 115200, 86 at 57600)."""
    return math.floor(baud / BITS_PER_BYTE * FRAME_PERIOD)


def stream_ids(model: RobotModel, baud: int) -> tuple[int, ...]:
    """The stream list for a model; raises RobotLinkError if it cannot fit the baud's slot."""
    ids = STREAM_IDS[model]
    size, budget = stream_frame_size(ids, model), frame_budget(baud)
    if size > budget:
        raise RobotLinkError(f"stream frame of {size} bytes does not fit the {budget} bytes "
                             f"a 15 ms slot holds at {baud} baud; raise robot.baud")
    return ids


class RobotLinkError(DaemonError):
    """The robot cannot be reached or stopped answering; the message says what to check."""


class Phase(enum.Enum):
    CLOSED = "closed"
    OPEN = "open"  # transport open, OI state unknown
    PASSIVE = "passive"  # Start sent
    SAFE = "safe"  # Safe sent: the daemon may drive
    STREAMING = "streaming"  # Safe, and the sensor stream is running
    STOPPING = "stopping"
    FAILED = "failed"


# Which phase each phase may be entered from.
_ENTERED_FROM: Final[dict[Phase, frozenset[Phase]]] = {
    Phase.OPEN: frozenset({Phase.CLOSED}),
    Phase.PASSIVE: frozenset({Phase.OPEN, Phase.SAFE, Phase.STREAMING}),
    Phase.SAFE: frozenset({Phase.PASSIVE}),
    Phase.STREAMING: frozenset({Phase.SAFE}),
    Phase.STOPPING: frozenset({Phase.OPEN, Phase.PASSIVE, Phase.SAFE, Phase.STREAMING,
                               Phase.FAILED}),
    Phase.CLOSED: frozenset({Phase.STOPPING}),
    Phase.FAILED: frozenset(Phase) - {Phase.CLOSED},
}

FrameHandler = Callable[[SensorFrame], Awaitable[None]]


class RobotConnection:
    """One robot over one transport; the runner drives it through the phases in order."""

    def __init__(self, transport: Transport, model: RobotModel, baud: int) -> None:
        self.transport = transport
        self.model = model
        self.ids = stream_ids(model, baud)
        self.parser = StreamParser(self.ids, model)
        self.phase = Phase.CLOSED
        self.error: BaseException | None = None
        self._reader: asyncio.Task[None] | None = None
        self._on_frame: FrameHandler | None = None
        self._gate: asyncio.Event | None = None
        self._drive_cache: dict[tuple[int, int], tuple[bytes, str]] = {}
        self.on_sent: Callable[[bytes, str], None] | None = None
        # Called by the reader with a LinkLostError; returns once the link is back.
        self.recover: Callable[[LinkLostError], Awaitable[None]] | None = None

    def _enter(self, phase: Phase) -> None:
        if self.phase not in _ENTERED_FROM[phase]:
            raise RobotLinkError(f"cannot go to {phase.value} from {self.phase.value}")
        log.debug("phase", phase=phase.value, previous=self.phase.value)
        self.phase = phase

    def _fail(self, exc: BaseException) -> RobotLinkError:
        """Funnel for every failure: keep the first, move to FAILED, return what to raise."""
        if self.error is None:
            self.error = exc
            log.error("robot link failed", error=str(exc), phase=self.phase.value)
        else:
            log.info("further link error", error=str(exc))
        if self.phase is not Phase.FAILED and self.phase is not Phase.CLOSED:
            self.phase = Phase.FAILED
        if isinstance(exc, RobotLinkError):
            return exc
        return RobotLinkError(f"robot link ({self.transport.description}): {exc}")

    async def open(self) -> None:
        """Open the transport, Start (Passive), then Safe: the robot takes drive commands."""
        self._enter(Phase.OPEN)
        try:
            await self.transport.open()
            await self.send(Start())
            self._enter(Phase.PASSIVE)
            await asyncio.sleep(MODE_SETTLE)
            await self.send(Safe())
            self._enter(Phase.SAFE)
        except (TransportError, OSError) as exc:
            raise self._fail(exc) from exc

    async def reenter_safe(self) -> None:
        """The OI dropped to Passive by itself (cliff, wheel drop, charger): take control again."""
        await self.send(Safe())

    async def start_stream(self, on_frame: FrameHandler,
                           gate: asyncio.Event | None = None) -> None:
        """Request the stream and start the one reader task; frames go to on_frame.

        With a gate, the reader waits for it to be set before every read: a lockstep
        simulation advances only when read, so the gate stops time while the planner thinks.
        """
        self._enter(Phase.STREAMING)
        self._on_frame = on_frame
        self._gate = gate
        try:
            await self.send(Stream(self.ids))
        except (TransportError, OSError) as exc:
            raise self._fail(exc) from exc
        self._reader = asyncio.create_task(self._read_loop(), name="btheta-stream-reader")

    @property
    def reader(self) -> asyncio.Task[None] | None:
        return self._reader

    async def _read_loop(self) -> None:
        while True:
            try:
                await self._read_frames()
            except LinkLostError as exc:
                # The device went away (unplugged, re-enumerating): with a recover hook
                # (daemon/reconnect.py) wait for it to come back, else the run is over.
                if self.recover is None or self.phase is Phase.STOPPING:
                    raise self._fail(exc) from exc
                log.warning("robot link lost; reconnecting", error=str(exc))
                await self.recover(exc)
            except (TransportError, OSError) as exc:
                raise self._fail(exc) from exc

    async def _read_frames(self) -> None:
        assert self._on_frame is not None
        gate = self._gate
        while True:
            if gate is not None and not gate.is_set():  # wait() on a set gate: no pause
                await gate.wait()
            data = await self.transport.read()
            for frame in self.parser.feed(data):
                await self._on_frame(frame)

    async def reestablish(self, reopen: bool = True) -> None:
        """After a lost link: reopen the transport (a serial port's fd is dead; an
        in-process simulator keeps its own), Start, Safe, and the stream again.

        Drive commands are refused meanwhile (phase OPEN); raises TransportError / OSError
        while the device is still gone.
        """
        self.phase = Phase.OPEN
        if reopen:
            with contextlib.suppress(TransportError, OSError):
                await self.transport.close()
        await self.transport.open()
        await self.send(Start())
        await asyncio.sleep(MODE_SETTLE)
        await self.send(Safe())
        await self.send(Stream(self.ids))
        self.phase = Phase.STREAMING
        self.error = None

    async def send(self, cmd: Command) -> None:
        data = encode(cmd, self.model)
        await self.transport.write(data)
        meaning = describe(cmd)
        if self.on_sent is not None:
            self.on_sent(data, meaning)

    async def drive(self, command: WheelCommand) -> None:
        """Drive Direct (145), right wheel first; only allowed while the daemon has control.

        Sent every frame, so the encoded bytes and their meaning are cached per command.
        """
        if self.phase not in (Phase.SAFE, Phase.STREAMING):
            raise RobotLinkError(f"drive command refused in phase {self.phase.value}")
        # Keyed by the speeds: a pair of ints hashes and compares in C, the dataclass does
        # both in Python.
        key = (command.right, command.left)
        cached = self._drive_cache.get(key)
        if cached is None:
            cmd = DriveDirect(*key)
            cached = self._drive_cache[key] = (encode(cmd, self.model), describe(cmd))
        try:
            await self.transport.write(cached[0])
        except (TransportError, OSError) as exc:
            raise self._fail(exc) from exc
        if self.on_sent is not None:
            self.on_sent(*cached)

    async def shutdown(self, reason: str) -> None:
        """Wheels 0, stream off (148 0), Start (128) = Passive, close.

        Not Stop (173) on a Create 2: Stop switches the OI off, and the robot then answers
        nothing on the serial port until someone presses its power button or pulses BRC, so
        the next `btheta run` could not reach it. Passive keeps the OI listening, lets the
        robot charge on its dock, and it goes to sleep by itself after five minutes (p. 4).
        """
        if self.phase is Phase.CLOSED:
            return
        was = self.phase
        self.phase = Phase.STOPPING
        log.info("shutting down robot link", reason=reason, phase=was.value)
        await self._stop_reader(reason)
        if self.transport.is_open:
            await self._best_effort(DriveDirect(0, 0), Stream(()), Start())
        try:
            await self.transport.close()
        finally:
            self._enter(Phase.CLOSED)

    async def _best_effort(self, *cmds: Command) -> None:
        for cmd in cmds:
            try:
                await self.send(cmd)
            except (TransportError, OSError) as exc:
                self._fail(exc)
                return

    async def _stop_reader(self, reason: str) -> None:
        task, self._reader = self._reader, None
        if task is None:
            return
        if task.done():
            if not task.cancelled():
                task.exception()  # retrieved: it already went through _fail
            return
        with contextlib.suppress(RobotLinkError):
            await cancel_and_reap(task, reason)
