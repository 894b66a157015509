"""Whole runs of the daemon over SimTransport in lockstep, judged on the TRUE trajectory."""

from __future__ import annotations

import asyncio
import os
import signal
from pathlib import Path

import pytest

from btheta_daemon.config import Config
from btheta_daemon.daemon.mcap_log import read_log
from btheta_daemon.daemon.primitives import WheelCommand
from btheta_daemon.daemon.session import SimSession
from btheta_daemon.oi.sensor_frame import SensorFrame
from btheta_daemon.sim.faults import parse_faults
from btheta_daemon.sim.kinematics import STOPPED
from btheta_daemon.sim.modes import OIMode
from btheta_daemon.sim.world import WorldMap
from tests.daemon.worlds import room_with_box

pytestmark = pytest.mark.slow


@pytest.fixture
def world(tmp_path: Path) -> WorldMap:
    return room_with_box(tmp_path)


def _assert_left_clean(session: SimSession) -> None:
    robot = session.robot
    assert robot.oi_mode is OIMode.PASSIVE  # back in Passive: charging allowed
    assert robot.wheel_velocities == STOPPED
    assert not robot.streaming
    assert not session.transport.is_open


async def test_complete_run_covers_the_room(world: WorldMap, tmp_path: Path) -> None:
    session = SimSession(Config(), world, log_dir=tmp_path / "runs")
    outcome = await session.run()
    result = outcome.result
    assert result.finished and result.reason == "finished"
    assert outcome.report.coverage >= 0.98  # judged on the simulator's true path
    assert outcome.report.coverage_allowance >= 0.995
    assert outcome.report.max_penetration_m < 1e-6
    assert result.stream.checksum_errors == 0 and result.stream.bytes_dropped == 0
    assert result.frames > 1000 and result.actions > 10
    _assert_left_clean(session)
    topics = {entry.topic for entry in read_log(outcome.log_paths[0])}
    assert {"/oi/sensors", "/oi/commands", "/pose", "/sim/ground_truth",
            "/btheta/actions", "/btheta/observations", "/btheta/mode"} <= topics


async def test_lockstep_runs_are_deterministic(world: WorldMap) -> None:
    config = Config.model_validate({"planner": {"max_duration": 30.0}})
    first = await SimSession(config, world).run()
    second = await SimSession(config, world).run()
    assert first.result.trajectory == second.result.trajectory
    assert first.result.duration == second.result.duration


async def test_sigterm_mid_run_leaves_the_robot_passive(world: WorldMap,
                                                       tmp_path: Path) -> None:
    session = SimSession(Config(), world, log_dir=tmp_path)
    loop = asyncio.get_running_loop()
    loop.add_signal_handler(signal.SIGTERM, session.daemon.request_stop, "SIGTERM")
    sent = False

    def kill_later(_: object) -> None:
        nonlocal sent
        if session.robot.time > 8.0 and not sent:
            sent = True
            os.kill(os.getpid(), signal.SIGTERM)

    session.robot.on_tick = kill_later
    try:
        outcome = await session.run()
    finally:
        loop.remove_signal_handler(signal.SIGTERM)
    assert sent and outcome.result.reason == "SIGTERM" and not outcome.result.finished
    _assert_left_clean(session)
    entries = list(read_log(outcome.log_paths[0]))
    assert any(e.topic == "/oi/sensors" for e in entries)
    commands = [e.obj for e in entries if e.topic == "/oi/commands"]
    # The last words to the robot: wheels 0, stream off, Start (back to Passive).
    assert [c["bytes"] for c in commands[-3:]] == [[145, 0, 0, 0, 0], [148, 0], [128]]


def _record_frames(session: SimSession) -> list[tuple[SensorFrame, WheelCommand]]:
    """Every frame the pilot saw with the command it answered (after safety)."""
    pilot, seen = session.daemon.pilot, []
    original = pilot.on_frame

    def on_frame(frame: SensorFrame, now: float):  # type: ignore[no-untyped-def]
        tick = original(frame, now)
        seen.append((frame, tick.command))
        return tick

    pilot.on_frame = on_frame  # type: ignore[method-assign]
    return seen


@pytest.mark.parametrize(("fault", "reason"), [
    ("wheel_drop_at=4", "wheel_drop"),
    ("stuck_wheel=left@4", "overcurrent"),
])
async def test_hazard_stops_the_wheels_in_the_same_frame(world: WorldMap, fault: str,
                                                         reason: str) -> None:
    session = SimSession(Config(), world, faults=parse_faults([fault]))
    seen = _record_frames(session)
    outcome = await session.run()
    assert outcome.result.reason.startswith(reason)
    first = next(i for i, (frame, _) in enumerate(seen)
                 if (frame.values[7] & 0x0C) or (frame.values[14] & 0x18))
    assert all(command.is_stop for _, command in seen[first:])
    _assert_left_clean(session)


async def test_cliff_is_treated_as_an_edge(world: WorldMap) -> None:
    config = Config.model_validate({"planner": {"max_duration": 20.0}})
    session = SimSession(config, world, faults=parse_faults(["cliff_at=5"]))
    seen = _record_frames(session)
    outcome = await session.run()
    first = next(i for i, (frame, _) in enumerate(seen) if frame.values[9])
    # Never forward over the edge: from the cliff frame on, no wheel goes forward.
    assert all(c.right <= 0 and c.left <= 0 for _, c in seen[first:])
    assert not outcome.result.finished
    _assert_left_clean(session)


async def test_silent_robot_ends_the_run(world: WorldMap) -> None:
    session = SimSession(Config(), world, faults=parse_faults(["silent_at=3"]))
    outcome = await session.run()
    kinds = [e.kind.value for e in outcome.result.events]
    assert kinds[:2] == ["link_silent", "link_lost"]
    silent = outcome.result.events[0]
    assert 3.0 < silent.time <= 3.0 + 0.1 + 0.05  # noticed within the 100 ms budget
    assert outcome.result.reason.startswith("link_lost")


async def test_a_run_with_a_follow_that_gave_up_says_so(world: WorldMap, tmp_path: Path
                                                         ) -> None:
    """A finished run whose planner gave up a boundary follow (here: follows capped at two
    diameters by planner.max_boundary_diameters) logs a warning: the floor beyond it was
    only looked for from the edges of what was swept."""
    config = Config.model_validate({"planner": {"max_boundary_diameters": 2.0}})
    session = SimSession(config, world, log_dir=tmp_path / "runs")
    outcome = await session.run()
    assert outcome.result.stats is not None and outcome.result.stats.boundary_aborts > 0
    notes = [str(e.obj) for e in read_log(outcome.log_paths[0]) if e.topic == "/log"]
    assert outcome.result.finished
    assert any("gave up before closing" in note for note in notes)
    # The floor the given-up follows left open was found from the edges of the swept.
    assert outcome.report.coverage >= 0.98
