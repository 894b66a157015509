"""Runs that end badly replay too: how they ended is told, and --check still holds."""

from __future__ import annotations

from pathlib import Path

import pytest

from btheta_daemon.replay.check import check_run
from btheta_daemon.replay.replayed import replay_log
from btheta_daemon.replay.source import open_run
from btheta_daemon.sim.faults import parse_faults
from tests.replay.logs import record_run


@pytest.mark.parametrize(("fault", "ended"), [
    ("wheel_drop_at=3", "safety stop (wheel_drop"),
    # The robot falls silent: the watchdog stops the wheels, then the run ends.
    ("silent_at=2", "link lost (link_lost"),
    # A lossy link: frames lost (the watchdog stops the wheels if a burst of them is long
    # enough), the run completes.
    ("drop=0.02", "completed"),
    # Corrupt bytes: frames fail their checksum, a few pass it and the guard rejects
    # them; --check held only while the live watchdog happened to run between every
    # two logged frames.
    ("corrupt=0.03", "completed"),
])
def test_a_run_ended_by_a_fault(fault: str, ended: str, tmp_path: Path) -> None:
    run = record_run(tmp_path, faults=parse_faults([fault]))
    s = replay_log(run.log).summary
    assert s.ended.startswith(ended), s.ended
    name, value = fault.split("=")
    assert s.faults == (f"{name}={float(value)}",)
    assert s.frames == run.outcome.result.stream.frames
    if fault.startswith(("drop", "corrupt")):
        assert "bytes dropped" in s.stream and " 0 frames missing" not in s.stream
    else:
        assert s.safety
    result = check_run(open_run(run.log))
    assert result.ok, result.divergence
