"""The daemon's sans-IO core rebuilt from a log's metadata: config, seed, planner-frame heading.

`btheta replay --check` drives these very objects (the runner's ResyncPilot: odometry,
safety supervisor, motion controller; and the B-Theta* planner), built with the same
session helpers the daemon uses, so the check exercises the daemon's code, not a copy.
A run restarted from a killed run's checkpoint logs that checkpoint (daemon/checkpoint.py
`resume_metadata`): its pilot and planner are rebuilt as build_daemon builds them on a
restart (pose marks to resume from; the journal replayed into the planner).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass

from btheta_daemon.config import Config, parse_config
from btheta_daemon.coverage.planner import BThetaPlanner
from btheta_daemon.daemon.checkpoint import (
    Checkpoint,
    CheckpointedPlanner,
    CheckpointError,
    resumed_from,
)
from btheta_daemon.daemon.connection import stream_ids
from btheta_daemon.daemon.resync import ResyncPilot
from btheta_daemon.daemon.safety import SafetyParams, SafetySupervisor
from btheta_daemon.daemon.session import motion_params, planner_params
from btheta_daemon.errors import ConfigError
from btheta_daemon.replay.errors import ReplayError


@dataclass(frozen=True)
class RunSetup:
    """What the metadata says about how the run was set up."""

    config: Config
    seed: int  # the planner's seed
    heading: float  # planner-frame heading of the odometry x axis (the start heading in a sim)
    start: tuple[float, float, float] | None  # map-frame start pose of a simulation
    resume: Checkpoint | None = None  # the checkpoint a restarted run went on from


def _floats(text: str, what: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError as exc:
        raise ReplayError(f"log metadata '{what}' = {text!r} is not a list of numbers") from exc


def run_setup(metadata: dict[str, str]) -> RunSetup:
    """The config (from its logged TOML), seed and start of a run."""
    try:
        config = parse_config(tomllib.loads(metadata.get("config", "")), "logged config")
    except (tomllib.TOMLDecodeError, ConfigError) as exc:
        raise ReplayError(f"the log's config cannot be used: {exc}") from exc
    seed_text = metadata.get("planner_seed", metadata.get("seed", str(config.planner.seed)))
    try:
        seed = int(seed_text)
    except ValueError as exc:
        raise ReplayError(f"log metadata seed = {seed_text!r} is not an integer") from exc
    start: tuple[float, float, float] | None = None
    if "start" in metadata:
        values = _floats(metadata["start"], "start")
        if len(values) != 3:
            raise ReplayError(f"log metadata start = {metadata['start']!r} is not x,y,theta")
        start = (values[0], values[1], values[2])
    if "heading" in metadata:
        heading = _floats(metadata["heading"], "heading")[0]
    else:
        # A simulation's odometry frame starts at the start pose with the map's axes
        # (daemon/session.py SimSession); a robot's planner frame is its odometry frame.
        heading = start[2] if start is not None else 0.0
    try:
        resume = resumed_from(metadata)
    except CheckpointError as exc:
        raise ReplayError(str(exc)) from exc
    return RunSetup(config, seed, heading, start, resume)


def build_pilot(setup: RunSetup) -> ResyncPilot:
    """The pilot as daemon/session.py build_daemon wires it (no checkpoint marks are kept:
    replay writes no state)."""
    model = setup.config.robot.model
    safety = SafetySupervisor(SafetyParams(stasis=model == "create2"))
    resume = setup.resume
    return ResyncPilot(model, motion_params(setup.config), safety, heading=setup.heading,
                       resume=resume.mark if resume is not None else None,
                       resume_start=resume.action_start.pose if resume is not None else None)


def build_planner(setup: RunSetup) -> BThetaPlanner:
    """The planner with the run's parameters and seed; a restarted run's replays the
    checkpoint's journal first (and refuses one its planner does not reproduce)."""
    if setup.resume is None:
        return BThetaPlanner(planner_params(setup.config), setup.seed)
    resume = setup.resume
    return CheckpointedPlanner(resume.params, resume.seed, None, resume)


def logged_stream_ids(setup: RunSetup) -> tuple[int, ...]:
    """The sensor packets the daemon asked the robot to stream."""
    robot = setup.config.robot
    return stream_ids(robot.model, robot.effective_baud)
