"""Assembling a run: the parts a Daemon needs, for a real robot or a simulated one.

`build_daemon` wires a transport to the pilot, planner and log with the settings from the
config; `SimSession` adds a SimRobot on a map behind a SimTransport, runs one complete run
and judges the TRUE trajectory (the simulator's pose, never odometry).
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from btheta_daemon.config import Config, render_config
from btheta_daemon.coverage.params import PlannerParams
from btheta_daemon.coverage.planner import BThetaPlanner
from btheta_daemon.daemon.checkpoint import (
    Checkpoint,
    CheckpointedPlanner,
    CheckpointStore,
    PoseMark,
)
from btheta_daemon.daemon.clock import Clock, MonotonicClock
from btheta_daemon.daemon.connection import RobotConnection
from btheta_daemon.daemon.log_extras import log_world, source_metadata
from btheta_daemon.daemon.log_process import ProcessMcapLog
from btheta_daemon.daemon.mcap_log import McapLog
from btheta_daemon.daemon.mcap_writer import run_metadata
from btheta_daemon.daemon.notify import Notifier
from btheta_daemon.daemon.primitives import MotionParams
from btheta_daemon.daemon.reconnect import Reconnector
from btheta_daemon.daemon.recorder import Recorder
from btheta_daemon.daemon.resync import ResyncPilot
from btheta_daemon.daemon.runner import Daemon, RunResult
from btheta_daemon.daemon.safety import SafetyParams, SafetySupervisor
from btheta_daemon.oi.odometry import WHEEL_BASE_MM
from btheta_daemon.oi.packets import PACKETS
from btheta_daemon.pose import Pose
from btheta_daemon.sim.faults import FaultConfig
from btheta_daemon.sim.judge import CoverageReport, judge
from btheta_daemon.sim.robot import SimRobot
from btheta_daemon.sim.world import WorldMap
from btheta_daemon.transport.base import Transport
from btheta_daemon.transport.sim import SimTransport

_MB = 1 << 20


def new_run_id(now: datetime | None = None) -> str:
    """A sortable, file-name-safe id: the UTC start time."""
    stamp = (now or datetime.now(UTC)).strftime("%Y%m%dT%H%M%S.%fZ")
    return f"run-{stamp}"


def motion_params(config: Config) -> MotionParams:
    drive = config.drive
    return MotionParams(speed=drive.speed, boundary_speed=drive.boundary_speed,
                        turn_speed=drive.turn_speed, backoff=drive.backoff,
                        wheel_base=WHEEL_BASE_MM[config.robot.model] / 1000.0)


def planner_params(config: Config) -> PlannerParams:
    return PlannerParams(diameter=config.robot.diameter, algorithm=config.planner.algorithm,
                         boundary_turn_step=config.planner.boundary_turn_step,
                         max_boundary_diameters=config.planner.max_boundary_diameters)


def map_record(map_path: Path | None) -> dict[str, str]:
    """The metadata naming the map file, so `btheta replay` finds the map to judge on."""
    return {} if map_path is None else {"map_path": str(map_path.resolve())}


def open_log(config: Config, directory: Path, run_id: str, extra: Mapping[str, str], *,
             writer: type[McapLog] = McapLog) -> McapLog:
    """The run's log with `extra` metadata; `writer=ProcessMcapLog` has a child process
    write it."""
    # Every log names the code that wrote it, so `replay --check` can tell an edited
    # install from a real divergence.
    metadata = run_metadata(render_config(config), config.planner.seed,
                            **{**source_metadata(), **extra})
    return writer(directory, run_id, metadata,
                   rotate_bytes=int(config.log.rotate_mb * _MB),
                   flush_interval=config.log.flush_interval,
                   packet_names={pid: spec.name for pid, spec in PACKETS.items()})


def build_daemon(config: Config, transport: Transport, *, clock: Clock | None = None,
                 log: McapLog | None, run_id: str, heading: float = 0.0,
                 truth: Callable[[], Pose] | None = None, lockstep: bool = False,
                 notifier: Notifier | None = None, seed: int | None = None,
                 measure_ticks: bool = False, checkpoint: CheckpointStore | None = None,
                 resume: Checkpoint | None = None, origin: Pose | None = None) -> Daemon:
    """The daemon for one run over `transport` (the robot's heading in the planner frame).

    With a CheckpointStore every planner step is checkpointed; with `resume` (a checkpoint
    of a killed run) the run goes on from it: same run id, seed and planner params.
    """
    model = config.robot.model
    baud = config.robot.effective_baud
    clock = clock or MonotonicClock()
    connection = RobotConnection(transport, model, baud)
    safety = SafetySupervisor(SafetyParams(stasis=model == "create2"))
    pilot = ResyncPilot(model, motion_params(config), safety, heading=heading,
                        marks=checkpoint,
                        resume=resume.mark if resume is not None else None,
                        resume_start=resume.action_start.pose if resume is not None else None)
    params = planner_params(config) if resume is None else resume.params
    seed = (config.planner.seed if seed is None else seed) if resume is None else resume.seed
    planner: BThetaPlanner
    if checkpoint is None:
        planner = BThetaPlanner(params, seed)
    else:
        planner = CheckpointedPlanner(params, seed, checkpoint, resume)
        start = resume.action_start if resume is not None else PoseMark(
            pilot.pose, None, clock.now())
        checkpoint.start(run_id, seed, params, start,
                         restarts=resume.restarts + 1 if resume is not None else 0,
                         journal=resume.journal if resume is not None else ())
    recorder = Recorder(log, truth, origin)
    sleep = getattr(clock, "sleep", None) or asyncio.sleep
    connection.recover = Reconnector(
        connection, sleep, pilot.resync,
        note=lambda level, message: recorder.note(clock.now(), level, message),
        reopen=not isinstance(transport, SimTransport), now=clock.now)
    return Daemon(connection=connection, pilot=pilot, planner=planner,
                  clock=clock, recorder=recorder, run_id=run_id,
                  lockstep=lockstep, notifier=notifier, measure_ticks=measure_ticks,
                  max_duration=config.planner.max_duration)


@dataclass
class SimOutcome:
    result: RunResult
    report: CoverageReport
    wall_time: float
    log_paths: list[Path]


class SimSession:
    """A simulated robot on a map, the daemon driving it, and the judge at the end."""

    def __init__(self, config: Config, world: WorldMap, *, start: Pose | None = None,
                 speed: float | None = None, faults: FaultConfig | None = None,
                 seed: int = 0, log_dir: Path | None = None, run_id: str | None = None,
                 measure_ticks: bool = False, map_path: Path | None = None) -> None:
        pose = start if start is not None else world.start
        if pose is None:
            pose = Pose(world.origin[0] + world.width_m / 2,
                        world.origin[1] + world.height_m / 2, 0.0)
        self.world = world
        self.start = pose
        self.config = config
        self.robot = SimRobot(world, config.robot.model, start=pose, faults=faults, seed=seed)
        self.transport = SimTransport(self.robot, speed=speed)
        self.run_id = run_id or new_run_id()
        fault_text = (faults or FaultConfig()).model_dump_json()
        # A simulation at --speed max spends a quarter of its frame on the log: a child
        # process writes it on the other core (daemon/log_process.py).
        self.log = None if log_dir is None else open_log(
            config, log_dir, self.run_id, {
                "map": world.name, "start": f"{pose.x},{pose.y},{pose.theta}",
                "faults": fault_text,
                # the planner's seed here, not config.planner.seed
                "planner_seed": str(seed), **map_record(map_path)},
            writer=ProcessMcapLog)
        if self.log is not None:
            log_world(self.log, world, self.robot.time)
        robot = self.robot
        # The odometry frame starts at the start pose with the map's axes, like the ideal
        # executor's planner frame, so both runs plan the same lanes.
        self.daemon = build_daemon(config, self.transport, clock=self.transport.clock,
                                   log=self.log, run_id=self.run_id, heading=pose.theta,
                                   truth=lambda: robot.true_pose, lockstep=speed is None,
                                   seed=seed, measure_ticks=measure_ticks,
                                   origin=Pose(pose.x, pose.y, 0.0))

    @property
    def radius(self) -> float:
        return self.robot.spec.radius

    async def run(self) -> SimOutcome:
        wall = time.perf_counter()
        try:
            result = await self.daemon.run()
        finally:
            if self.log is not None:
                self.log.close()
        report = self.judge()
        paths = self.log.paths_written if self.log is not None else []
        return SimOutcome(result, report, time.perf_counter() - wall, list(paths))

    def judge(self) -> CoverageReport:
        return judge(self.world, self.robot.trajectory, (self.start.x, self.start.y),
                     self.radius)


def progress(daemon: Daemon, world: WorldMap) -> float:
    """A coverage estimate in [0, 1] for a progress bar: planner cells over the free area."""
    free = float((~world.occupied).sum()) * world.resolution ** 2
    cell = daemon.planner.params.diameter
    return min(1.0, daemon.cells * cell * cell / free) if free > 0 else 0.0

