"""`btheta sim --fault kill_at=T`: the daemon killed as kill -9 would, then restarted.

The first daemon runs on an event loop of its own in a worker thread. At simulated time
T (a SimRobot tick hook) its link is severed (its writes vanish, its reads never return),
its log's file descriptor is pointed at /dev/null (what it had not yet written is lost,
as on SIGKILL; what it had flushed stays on disk, a truncated MCAP), and its loop stops
at the end of that iteration: none of its clean-up runs (no Drive 0, no Start, no log
footer, no checkpoint removal). Its loop and tasks stay referenced (`_GRAVEYARD`), so no
coroutine is finalised, which would run its `finally` blocks. The robot keeps its last
command for RESTART_DELAY (systemd noticing and starting the service again), then a new
daemon on a new transport over the same SimRobot loads the checkpoint from the state
directory and finishes the run.
"""

from __future__ import annotations

import asyncio
import ctypes
import os
import time
from pathlib import Path

import structlog

from btheta_daemon.config import Config
from btheta_daemon.daemon.checkpoint import Checkpoint, CheckpointStore, resume_metadata
from btheta_daemon.daemon.log_extras import log_world
from btheta_daemon.daemon.mcap_log import McapLog
from btheta_daemon.daemon.outcome import checkpoint_status
from btheta_daemon.daemon.runner import Daemon, RunResult
from btheta_daemon.daemon.session import (
    SimOutcome,
    build_daemon,
    map_record,
    new_run_id,
    open_log,
)
from btheta_daemon.pose import Pose
from btheta_daemon.sim.faults import FaultConfig
from btheta_daemon.sim.judge import CoverageReport, judge
from btheta_daemon.sim.robot import SimRobot
from btheta_daemon.sim.world import WorldMap
from btheta_daemon.transport.sim import SimTransport

log = structlog.get_logger(__name__)

# Simulated seconds between the kill and the new daemon's first command: systemd's
# restart (the unit's RestartSec) and Python's start-up. 1 s here; the shipped unit says
# RestartSec=5, during which a real robot drives on (see the fault matrix notes).
RESTART_DELAY = 1.0
# Killed daemons' objects (see _bury).
_GRAVEYARD: list[object] = []


class KillableSimTransport(SimTransport):
    """A SimTransport whose daemon can die: after sever(), nothing gets through."""

    severed = False

    def sever(self) -> None:
        self.severed = True

    def step(self) -> None:
        if not self.severed:
            super().step()

    async def read(self) -> bytes:
        if self.severed:
            await asyncio.get_running_loop().create_future()  # a dead process reads nothing
        return await super().read()

    async def write(self, data: bytes) -> None:
        if not self.severed:
            await super().write(data)


def _silence_log(mcap: McapLog | None) -> None:
    """What a killed process had not written never reaches its file."""
    live = getattr(mcap, "_file", None)
    if live is None:
        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, live.stream.fileno())
    finally:
        os.close(null)


def _bury(*remains: object) -> None:
    """Keep a killed daemon's objects forever. Freed, its coroutines would be closed and
    their `finally` blocks (the clean shutdown) would run, at the latest at exit; one extra
    reference each that nobody releases keeps them, as unreachable as a dead process."""
    for obj in remains:
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))
    _GRAVEYARD.append(remains)


class RestartingSimSession:
    """A SimSession whose daemon is killed at `faults.kill_at` and restarted."""

    def __init__(self, config: Config, world: WorldMap, *, start: Pose | None = None,
                 faults: FaultConfig, seed: int = 0, log_dir: Path | None = None,
                 state_dir: Path, run_id: str | None = None,
                 restart_delay: float = RESTART_DELAY, map_path: Path | None = None) -> None:
        pose = start if start is not None else world.start
        if pose is None:
            pose = Pose(world.origin[0] + world.width_m / 2,
                        world.origin[1] + world.height_m / 2, 0.0)
        self.world, self.start, self.config, self.seed = world, pose, config, seed
        self.faults = faults
        self.map_path = map_path
        self.robot = SimRobot(world, config.robot.model, start=pose, faults=faults, seed=seed)
        self.run_id = run_id or new_run_id()
        self.log_dir, self.state_dir = log_dir, state_dir
        self.restart_delay = restart_delay
        self.killed_at: float | None = None
        self.first_log: McapLog | None = None
        self.logs: list[McapLog] = []
        self.daemon: Daemon = self._build(KillableSimTransport(self.robot), self.run_id,
                                          resume=False)

    @property
    def radius(self) -> float:
        return self.robot.spec.radius

    def _open_log(self, name: str, resume: Checkpoint | None) -> McapLog | None:
        if self.log_dir is None:
            return None
        # A restarted run's log holds the checkpoint it resumed from: replay needs it.
        mcap = open_log(self.config, self.log_dir, name, {
            "map": self.world.name, "start": f"{self.start.x},{self.start.y},{self.start.theta}",
            "faults": self.faults.model_dump_json(), "planner_seed": str(self.seed),
            **map_record(self.map_path), **resume_metadata(resume)})
        log_world(mcap, self.world, self.robot.time)
        self.logs.append(mcap)
        return mcap

    def _build(self, transport: SimTransport, log_name: str, resume: bool) -> Daemon:
        store = CheckpointStore(self.state_dir)
        checkpoint = store.load() if resume else None
        if checkpoint is None:
            store.clear()
        mcap = self._open_log(log_name, checkpoint)
        robot = self.robot
        daemon = build_daemon(self.config, transport, clock=transport.clock, log=mcap,
                              run_id=self.run_id, heading=self.start.theta,
                              truth=lambda: robot.true_pose, lockstep=True, seed=self.seed,
                              checkpoint=store, resume=checkpoint,
                              origin=Pose(self.start.x, self.start.y, 0.0))
        self._store, self._log, self._transport = store, mcap, transport
        return daemon

    async def run(self) -> SimOutcome:
        wall = time.perf_counter()
        first = await asyncio.to_thread(self._run_killable)
        if first is not None:  # finished before the kill
            return self._outcome(first, wall)
        self._wait_for_restart()
        self.daemon = self._build(SimTransport(self.robot), f"{self.run_id}-restart1",
                                  resume=True)
        try:
            result = await self.daemon.run()
        finally:
            if self._log is not None:
                self._log.close()
        self._store.end(checkpoint_status(result.reason, result.finished))
        return self._outcome(result, wall)

    def _run_killable(self) -> RunResult | None:
        """The first daemon on its own loop; None when it was killed."""
        loop = asyncio.new_event_loop()
        daemon, transport, mcap = self.daemon, self._transport, self._log
        assert isinstance(transport, KillableSimTransport)
        kill_at = self.faults.kill_at

        def kill(robot: SimRobot) -> None:
            if kill_at is not None and robot.time >= kill_at and not transport.severed:
                self.killed_at = robot.time
                transport.sever()
                _silence_log(mcap)
                loop.stop()
                robot.on_tick = None

        self.robot.on_tick = kill
        main = loop.create_task(daemon.run(), name="btheta-killable-run")
        try:
            loop.run_until_complete(main)
        except RuntimeError:
            if self.killed_at is None:
                loop.close()
                raise
            log.warning("daemon killed", t=self.killed_at)
            _bury(loop, main, daemon, transport, mcap)
            return None
        except BaseException:
            loop.close()
            raise
        finally:
            self.robot.on_tick = None
        loop.close()
        if mcap is not None:
            mcap.close()
        self._store.end(checkpoint_status(main.result().reason, main.result().finished))
        return main.result()

    def _wait_for_restart(self) -> None:
        """The robot alone: it keeps its last command until the new daemon starts."""
        robot = self.robot
        end = robot.time + self.restart_delay
        while robot.time < end:
            robot.advance()
        robot.read_output()  # what it sent to a dead process is gone

    def judge(self) -> CoverageReport:
        return judge(self.world, self.robot.trajectory, (self.start.x, self.start.y),
                     self.radius)

    def _outcome(self, result: RunResult, wall: float) -> SimOutcome:
        paths: list[Path] = []
        for mcap in self.logs:
            paths.extend(mcap.paths_written)
        return SimOutcome(result, self.judge(), time.perf_counter() - wall, paths)


__all__ = ["RESTART_DELAY", "KillableSimTransport", "RestartingSimSession"]

