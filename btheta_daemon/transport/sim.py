"""SimTransport: a SimRobot in-process behind the Transport interface, and its clock.

Lockstep (speed=None): time only moves when the consumer waits. `read()` returns bytes
already produced, else advances the robot tick by tick (yielding to the loop between
ticks) until some arrive; `SimClock.sleep()` advances it until its deadline. The run is
therefore deterministic and as fast as the consumer. speed=1.0 runs in real time,
speed=N at N times real time, paced by the event loop (transport/pacing.py).

The daemon must take its time from `clock.now()` (simulated seconds) so that timeouts
mean the same in every mode.
"""

from __future__ import annotations

import asyncio
import heapq
import itertools

from btheta_daemon.sim.robot import SimRobot
from btheta_daemon.transport.base import LinkLostError, Transport, TransportError
from btheta_daemon.transport.pacing import Pacer

# Bytes the host side buffers before the oldest are lost, like a tty's input buffer
# overflowing when the reader stalls (paced modes only; lockstep cannot outrun its reader).
HOST_BUFFER_BYTES = 65536


class SimClock:
    """Simulated time of one SimTransport: `now()` in seconds, `sleep()` on that clock."""

    def __init__(self, transport: SimTransport) -> None:
        self._transport = transport
        self._waiters: list[tuple[float, int, asyncio.Future[None]]] = []
        self._order = itertools.count()

    def now(self) -> float:
        return self._transport.robot.time

    async def sleep(self, seconds: float) -> None:
        """Wait until the simulated clock has advanced by seconds."""
        await self.sleep_until(self.now() + max(0.0, seconds))

    async def sleep_until(self, deadline: float) -> None:
        """Wait until the simulated clock reads at least deadline."""
        transport = self._transport
        if transport.lockstep:
            while self.now() < deadline:
                transport.step()
                await asyncio.sleep(0)
            return
        if self.now() >= deadline:
            return
        future: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        heapq.heappush(self._waiters, (deadline, next(self._order), future))
        await future

    def _abort(self, error: BaseException) -> None:
        """The simulator stopped: nobody waiting on its clock would ever wake."""
        while self._waiters:
            future = heapq.heappop(self._waiters)[2]
            if not future.done():
                future.set_exception(error)

    def _wake(self) -> None:
        now = self.now()
        waiters = self._waiters
        while waiters and waiters[0][0] <= now:
            future = heapq.heappop(waiters)[2]
            if not future.done():
                future.set_result(None)


class SimTransport(Transport):
    """A SimRobot as a link: lockstep (speed=None), real time (1.0) or N x real time."""

    def __init__(self, robot: SimRobot, speed: float | None = None) -> None:
        if speed is not None and not speed > 0.0:
            raise TransportError(f"simulator speed must be positive, got {speed}")
        self.robot = robot
        self.speed = speed
        self.clock = SimClock(self)
        self._buffer = bytearray()
        self._data = asyncio.Event()
        self._open = False
        self._pacer: Pacer | None = None
        self._failure: BaseException | None = None
        self.overflowed = 0  # bytes lost because the reader did not keep up

    @property
    def lockstep(self) -> bool:
        return self.speed is None

    @property
    def description(self) -> str:
        pace = "lockstep" if self.speed is None else f"{self.speed:g}x real time"
        return f"simulated {self.robot.model} ({pace})"

    @property
    def is_open(self) -> bool:
        return self._open and self.robot.link_alive

    async def open(self) -> None:
        if self._open:
            return
        self._open = True
        if self.speed is not None:
            self._pacer = Pacer(self.robot, self.speed, self._after_tick, self._failed)
            self._pacer.start()

    async def close(self) -> None:
        self._open = False
        pacer, self._pacer = self._pacer, None
        self._data.set()  # wake a reader so it sees the link closed
        self.clock._abort(TransportError("simulator link closed while waiting on its clock"))
        if pacer is not None and self._failure is None:
            await pacer.stop()

    def step(self) -> None:
        """Advance the robot one tick and collect its output (lockstep driving)."""
        self.robot.advance()
        self._after_tick()

    async def read(self) -> bytes:
        while True:
            self._check_usable()
            if self._buffer:
                data = bytes(self._buffer)
                self._buffer.clear()
                return data
            self._check_link()
            if self.speed is None:  # lockstep
                self.step()
                if self._buffer:  # the usual case: the tick sent a stream frame
                    data = bytes(self._buffer)
                    self._buffer.clear()
                    return data
                await asyncio.sleep(0)
            else:
                self._data.clear()
                await self._data.wait()

    async def write(self, data: bytes) -> None:
        self._check_usable()
        self._check_link()
        self.robot.receive(data)
        self._collect()

    async def wake(self) -> None:
        """A BRC pulse: wakes a robot that fell asleep in Passive mode."""
        self._check_usable()
        self.robot.wake()

    def _failed(self, error: BaseException) -> None:
        self._failure = error
        self._data.set()
        self.clock._abort(TransportError(f"simulator failed: {error!r}"))

    def _after_tick(self) -> None:
        self._collect()
        self.clock._wake()
        if not self.robot.link_alive:
            self._data.set()

    def _collect(self) -> None:
        out = self.robot.read_output()
        if out:
            self._buffer += out
            excess = len(self._buffer) - HOST_BUFFER_BYTES
            if excess > 0:
                del self._buffer[:excess]
                self.overflowed += excess
            self._data.set()

    def _check_usable(self) -> None:
        if not self._open:
            raise TransportError("simulator link is not open")
        if self._failure is not None:
            raise TransportError(f"simulator failed: {self._failure!r}") from self._failure

    def _check_link(self) -> None:
        if not self.robot.link_alive:
            raise LinkLostError(
                f"simulated link lost at t={self.robot.faults.drop_link_at:g} s (fault)")
