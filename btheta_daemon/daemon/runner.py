"""The asyncio daemon for one cleaning run: stream reader, planner task, link watchdog.

Tasks (named, strong references in `_tasks`, cancelled with a reason):
- the connection's stream reader: per frame it runs the Pilot (odometry, safety, motion),
  sends the command, records the frame; it is the only reader of the transport;
- `btheta-planner`: first_action / step(observation) in `asyncio.to_thread`, so a Theta*
  search never blocks the loop; meanwhile the motion controller is idle and every frame
  commands the wheels to 0;
- `btheta-link-watch`: notices a silent stream (the robot has no watchdog of its own).

Lockstep simulation: time only moves when the daemon reads, so while the planner thinks
the reader and the watchdog wait (a gate) and no simulated time passes: a lockstep run is
deterministic, and its duration excludes thinking time (reported separately). With a real
robot or a paced simulation the stream keeps flowing while the planner thinks.
"""

from __future__ import annotations

import asyncio
import dataclasses
import gc
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

import structlog

from btheta_daemon.coverage.actions import Action, Finished, Observation
from btheta_daemon.coverage.errors import PlanningError
from btheta_daemon.coverage.params import PlannerStats
from btheta_daemon.coverage.planner import BThetaPlanner
from btheta_daemon.daemon.clock import Clock
from btheta_daemon.daemon.connection import RobotConnection
from btheta_daemon.daemon.notify import Notifier
from btheta_daemon.daemon.outcome import live_mode
from btheta_daemon.daemon.pilot import Pilot
from btheta_daemon.daemon.primitives import STOP
from btheta_daemon.daemon.recorder import Recorder
from btheta_daemon.daemon.safety import EventKind, SafetyEvent, battery_fraction
from btheta_daemon.oi.sensor_frame import SensorFrame
from btheta_daemon.oi.stream import StreamStats
from btheta_daemon.tasks import reap

log = structlog.get_logger(__name__)

# How often the watchdog looks at the stream: a few frames (the silence limit is 100 ms).
LINK_CHECK = 0.03
# STATUS= lines, log flushes and model snapshots, seconds of the daemon's clock.
STATUS_EVERY = 1.0
MODEL_EVERY = 10.0
# After re-sending Safe, give the OI this long to report Safe before sending it again.
SAFE_RETRY = 0.5
# GIL switch interval during a run, s. The planner's Theta* runs in a thread; with Python's
# default 5 ms the stream handler can wait several slices for the GIL while a search runs
# (measured by tools/bench_loop.py). The loop asks for the GIL only when it wakes (a frame,
# a timer), so a short interval costs the search a switch per wake-up and nothing while
# the loop sleeps (in lockstep it sleeps through every search). 0.2 ms against 1 ms:
# the probe's p99 lag during a search 4-5 ms -> 0.8-3 ms on the loaded 2-CPU machine;
# 0.1 and 0.05 ms were no better.
GIL_SWITCH_INTERVAL = 0.0002
# In lockstep the reader yields to the loop at least every this many frames (and on every
# frame that hands the planner an observation or raises a safety event): 16 frames are
# 240 ms of simulated time but only a few ms of wall time at --speed max.
LOCKSTEP_YIELD_EVERY = 16


_T = TypeVar("_T")
# Searches in flight (this process may run more than one daemon, e.g. in tests), and
# whether the collector was on when the first of them began.
_thinking = 0
_gc_was_enabled = False


async def think_in_thread(fn: Callable[..., _T], *args: Any) -> _T:
    """fn(*args) in a worker thread, with the cyclic garbage collector paused meanwhile.

    A collection holds the GIL throughout; started by the search's allocations in the
    worker, a young-generation pass over the search's open list stalls the event loop for
    tens of ms (tools/bench_loop.py). Refcounting frees the search's temporaries anyway;
    any cycles wait for the next collection, which runs between searches.
    """
    global _thinking, _gc_was_enabled
    if _thinking == 0:
        _gc_was_enabled = gc.isenabled()
        gc.disable()
    _thinking += 1
    try:
        return await asyncio.to_thread(fn, *args)
    finally:
        _thinking -= 1
        if _thinking == 0 and _gc_was_enabled:
            gc.enable()


@dataclass
class RunResult:
    """How a run ended and what it cost."""

    run_id: str
    reason: str
    finished: bool
    duration: float  # daemon clock seconds (simulated in a simulation)
    wall_time: float
    planner_time: float  # wall seconds inside the planner
    actions: int
    frames: int
    stream: StreamStats
    stats: PlannerStats | None
    trajectory: list[tuple[float, float]]
    events: list[SafetyEvent] = field(default_factory=list)
    tick_times: list[float] = field(default_factory=list)  # wall s per frame (measure_ticks)
    tick_cpu_times: list[float] = field(default_factory=list)  # the same in thread CPU s


class Daemon:
    """One run on one robot connection; `run()` drives it from connect to shutdown."""

    def __init__(self, *, connection: RobotConnection, pilot: Pilot, planner: BThetaPlanner,
                 clock: Clock, recorder: Recorder, run_id: str, lockstep: bool = False,
                 notifier: Notifier | None = None, measure_ticks: bool = False,
                 max_duration: float = 0.0) -> None:
        self.conn = connection
        self.pilot = pilot
        self.planner = planner
        self.clock = clock
        self.recorder = recorder
        self.run_id = run_id
        self.lockstep = lockstep
        self.notifier = notifier
        self.max_duration = max_duration
        self._tasks: set[asyncio.Task[Any]] = set()
        self._stop: asyncio.Future[str] | None = None
        self._gate = asyncio.Event()
        self._gate.set()
        self._running = asyncio.Event()
        self._running.set()
        self._pending: asyncio.Future[Observation] | None = None
        self._values: Mapping[int, int] = {}
        self._events: list[SafetyEvent] = []
        self._tick_times: list[float] | None = [] if measure_ticks else None
        self._tick_cpu_times: list[float] = []
        self.actions = 0
        self.planner_time = 0.0
        self.state = "idle"
        self.kind = "-"
        self.cells = 0
        self.started_at: float | None = None
        self._next_status = 0.0
        self._next_model = MODEL_EVERY
        self._safe_sent = -SAFE_RETRY
        self._since_yield = 0
        self.finished = False
        connection.on_sent = self._on_sent

    # --- control ------------------------------------------------------------------
    def request_stop(self, reason: str) -> None:
        """End the run (signal, `btheta stop`, a fatal hazard); the first reason wins."""
        if self._stop is not None and not self._stop.done():
            log.info("stop requested", reason=reason)
            self._stop.set_result(reason)

    def pause(self) -> None:
        self.pilot.paused = True
        self._running.clear()
        self.state = "paused"
        self.recorder.control(self.clock.now(), "pause", self.pilot.frames)

    def resume(self) -> None:
        self.pilot.paused = False
        self._running.set()
        self.state = "running"
        self.recorder.control(self.clock.now(), "resume", self.pilot.frames)

    def status(self) -> dict[str, object]:
        """The control socket's status reply (fractions 0..1, seconds)."""
        now = self.clock.now()
        cell = self.planner.params.diameter
        return {
            "run_id": self.run_id, "state": self.state,
            "mode": live_mode(self.kind, self._events),
            "elapsed": now - self.started_at if self.started_at is not None else 0.0,
            # An estimate: the area of the planner's covered cells (side d). The true
            # coverage needs the map; `btheta sim` judges the real trajectory at the end.
            "covered_m2_estimate": round(self.cells * cell * cell, 3),
            "battery": battery_fraction(self._values),
            "actions": self.actions,
            "frames": self.pilot.frames,
        }

    # --- the run ------------------------------------------------------------------
    async def run(self) -> RunResult:
        wall = time.perf_counter()
        loop = asyncio.get_running_loop()
        self._stop = loop.create_future()
        reason = "not started"
        switch = sys.getswitchinterval()
        sys.setswitchinterval(min(switch, GIL_SWITCH_INTERVAL))
        # What exists now (modules, the map, the simulator) lives for the whole run: keep it
        # out of every collection of the run, so none rescans it while holding the GIL.
        gc.freeze()
        try:
            await self.conn.open()
            self.started_at = self.clock.now()
            self.pilot.safety.start_link(self.started_at)
            self.state = "running"
            await self.conn.start_stream(self._on_frame, self._gate if self.lockstep else None)
            planner = self._spawn(self._plan(), "btheta-planner")
            self._spawn(self._watch_link(), "btheta-link-watch")
            reason = await self._wait_end(planner)
        except asyncio.CancelledError:
            reason = "cancelled"
            raise
        finally:
            try:
                await self._shutdown(reason)
            finally:
                sys.setswitchinterval(switch)
                gc.unfreeze()
        return self._result(reason, wall)

    async def _wait_end(self, planner: asyncio.Task[None]) -> str:
        assert self._stop is not None
        reader = self.conn.reader
        waiters: set[asyncio.Future[Any]] = {planner, self._stop}
        if reader is not None:
            waiters.add(reader)
        done, _ = await asyncio.wait(waiters, return_when=asyncio.FIRST_COMPLETED)
        if self._stop in done:
            return self._stop.result()
        if planner in done:
            error = planner.exception()
            if isinstance(error, PlanningError):
                # The robot is fine and stopped; end the run cleanly and say why.
                log.error("planner failed", error=str(error))
                return f"planner failed: {error}"
            planner.result()  # anything else is a bug: let it surface
            return "finished" if self.finished else "planner stopped"
        if reader is not None and reader in done:
            reader.result()  # raises the link error
        return "stream ended"

    def _spawn(self, coro: Any, name: str) -> asyncio.Task[Any]:
        task = asyncio.create_task(coro, name=name)
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)
        return task

    async def _shutdown(self, reason: str) -> None:
        self.state = "stopping"
        self._gate.set()
        if self.notifier is not None:
            self.notifier.stopping()
        self.recorder.control(self.clock.now(), "stop", self.pilot.frames)
        self.pilot.motion.cancel()
        tasks = list(self._tasks)
        for task in tasks:
            task.cancel(f"run ending: {reason}")
        for task in tasks:
            try:
                await reap(task)
            except Exception as exc:  # already the reason the run ended, or a consequence
                log.warning("task ended with an error", task=task.get_name(), error=str(exc))
        if self._pending is not None and not self._pending.done():
            self._pending.cancel("run ending")
        await self.conn.shutdown(reason)
        now = self.clock.now()
        # The end figures the log alone cannot give (btheta replay's summary reads them).
        self.recorder.result(now, {
            "reason": reason, "finished": self.finished, "planner_time": self.planner_time,
            "actions": self.actions, "frames": self.pilot.frames,
            "stream": dataclasses.asdict(self.conn.parser.stats)})
        self.recorder.note(now, "info", f"run ended: {reason}")
        gave_up = self.planner.stats.boundary_aborts
        if self.finished and gave_up:
            # The planner only knows the free side of boundaries whose loop closed: floor
            # beyond a follow that gave up is only found from the edges of what was swept.
            explored = self.planner.stats.frontier_visits
            message = (f"{gave_up} boundary follow(s) gave up before closing their loop; "
                       f"{explored} frontier(s) explored for the floor beyond them, some "
                       "floor near them may be missed")
            self.recorder.note(now, "warning", message)
            log.warning("run finished with open boundaries", run_id=self.run_id,
                        boundary_follows_given_up=gave_up, frontiers_explored=explored)
        self.state = "finished" if self.finished else "stopped"

    def _result(self, reason: str, wall: float) -> RunResult:
        started = self.started_at if self.started_at is not None else self.clock.now()
        return RunResult(
            run_id=self.run_id, reason=reason, finished=self.finished,
            duration=self.clock.now() - started, wall_time=time.perf_counter() - wall,
            planner_time=self.planner_time, actions=self.actions, frames=self.pilot.frames,
            stream=self.conn.parser.stats, stats=self.planner.stats,
            trajectory=self.recorder.trajectory, events=self._events,
            tick_times=self._tick_times or [], tick_cpu_times=self._tick_cpu_times)

    # --- planner task -----------------------------------------------------------
    async def _think(self, fn: Callable[..., Action], *args: Any) -> Action:
        # The pilot is idle here: every frame commands 0 while the search runs.
        if self.lockstep:
            self._gate.clear()
        start = time.perf_counter()
        try:
            action = await think_in_thread(fn, *args)
        finally:
            self.planner_time += time.perf_counter() - start
            self._gate.set()
        self.cells = len(self.planner.robot.m)
        return action

    async def _plan(self) -> None:
        action = await self._think(self.planner.first_action)
        while not isinstance(action, Finished):
            await self._running.wait()
            self.actions += 1
            self.kind = action.kind
            now = self.clock.now()
            self.recorder.action(now, action, self.actions, self.pilot.frames)
            observation = await self._execute(action)
            self.recorder.observation(self.clock.now(), observation, self.actions)
            action = await self._think(self.planner.step, observation)
            self._maybe_model()
        self.finished = True
        self.recorder.action(self.clock.now(), action, self.actions + 1)

    async def _execute(self, action: Action) -> Observation:
        future: asyncio.Future[Observation] = asyncio.get_running_loop().create_future()
        self._pending = future
        self.pilot.begin(action)
        try:
            return await future
        finally:
            self._pending = None

    def _maybe_model(self) -> None:
        now = self.clock.now()
        if now >= self._next_model:
            self._next_model = now + MODEL_EVERY
            m = self.planner.robot.m
            self.recorder.model(now, m.covered, m.blocked, m.cell_size)

    # --- per frame (runs in the reader task) --------------------------------------
    async def _on_frame(self, frame: SensorFrame) -> None:
        start = time.perf_counter() if self._tick_times is not None else 0.0
        cpu = time.thread_time() if self._tick_times is not None else 0.0
        now = self.clock.now()
        tick = self.pilot.on_frame(frame, now)
        await self.conn.drive(tick.command)
        self._values = frame.values
        self.recorder.frame(now, frame, tick.pose)
        pending = self._pending
        if tick.observation is not None and pending is not None and not pending.done():
            pending.set_result(tick.observation)
        if tick.events:
            self._on_events(now, tick.events)
        if tick.passive and not tick.end_run and now - self._safe_sent > SAFE_RETRY:
            self._safe_sent = now
            self.recorder.note(now, "warning", "OI dropped to Passive; sending Safe again")
            await self.conn.reenter_safe()
        if self.max_duration and self.started_at is not None and (
                now - self.started_at > self.max_duration):
            self.request_stop(f"max_duration {self.max_duration:g} s reached")
        self._periodic(now)
        if self._tick_times is not None:
            self._tick_times.append(time.perf_counter() - start)
            # CPU time too: on a shared machine the wall figure is mostly being preempted.
            self._tick_cpu_times.append(time.thread_time() - cpu)
        if self.lockstep and self._lockstep_yield_due(bool(tick.events)):
            await asyncio.sleep(0)

    def _lockstep_yield_due(self, urgent: bool) -> bool:
        """Whether to let the other tasks run now: at once when the planner is not parked
        on its pending observation (it has one, or is between actions), on a safety event
        or a stop; otherwise every LOCKSTEP_YIELD_EVERY frames (control, signals, the link
        watch). A loop pass per frame costs more than the frame's own work at --speed max."""
        self._since_yield += 1
        pending = self._pending
        parked = pending is not None and not pending.done()
        stopping = self._stop is not None and self._stop.done()
        if urgent or not parked or stopping or self._since_yield >= LOCKSTEP_YIELD_EVERY:
            self._since_yield = 0
            return True
        return False

    def _on_events(self, now: float, events: tuple[SafetyEvent, ...]) -> None:
        self._events.extend(events)
        self.recorder.events(now, events)
        for event in events:
            # A stuck robot is handled like a bump: routine, not worth a warning line.
            routine = event.kind in (EventKind.STUCK, EventKind.CLEARED)
            (log.info if routine else log.warning)("safety", kind=event.kind.value,
                                                   detail=event.detail)
            if event.fatal:
                self.request_stop(f"{event.kind.value}: {event.detail}")

    def _periodic(self, now: float) -> None:
        self.recorder.maybe_flush(time.monotonic())
        if now < self._next_status:
            return
        self._next_status = now + STATUS_EVERY
        if self.notifier is not None:
            self.notifier.watchdog()
            battery = battery_fraction(self._values)
            charge = "?" if battery is None else f"{100 * battery:.0f}"
            self.notifier.status(f"{self.state} {self.kind}: ~{self.cells} cells covered, "
                                 f"{now - (self.started_at or now):.0f} s, battery {charge} %")

    def _on_sent(self, data: bytes, meaning: str) -> None:
        self.recorder.command(self.clock.now(), data, meaning)

    # --- link watchdog -------------------------------------------------------------
    async def _watch_link(self) -> None:
        while True:
            if self.lockstep:
                await self._gate.wait()
                await asyncio.sleep(0)  # simulated time moves only with the reader's steps
            else:
                await self.clock.sleep(LINK_CHECK)
            verdict = self.pilot.check_link(self.clock.now())
            if verdict.events:
                self._on_events(self.clock.now(), verdict.events)
                if any(e.kind is EventKind.LINK_SILENT for e in verdict.events):
                    await self._try_stop_wheels()

    async def _try_stop_wheels(self) -> None:
        """The robot keeps its last command without a watchdog: ask it to stop, once."""
        try:
            await self.conn.drive(STOP)
        except Exception as exc:  # the link may well be dead; the run ends on its own
            log.warning("could not send Drive Direct 0 0", error=str(exc))

