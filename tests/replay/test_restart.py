"""A run killed mid-way and restarted from its checkpoint (`btheta sim --fault kill_at=T`):
both logs pass `btheta replay --check`; the restarted one is rebuilt from the checkpoint its
log carries, and an altered command or journal in it is caught."""

from __future__ import annotations

import asyncio
import base64
import json
from dataclasses import dataclass
from pathlib import Path

import pytest
from typer.testing import CliRunner

from btheta_daemon.cli import app
from btheta_daemon.config import Config
from btheta_daemon.daemon.checkpoint import RESUME_KEY
from btheta_daemon.daemon.mcap_log import McapLog
from btheta_daemon.daemon.session import SimOutcome
from btheta_daemon.daemon.sim_restart import RestartingSimSession
from btheta_daemon.replay.check import check_run
from btheta_daemon.replay.source import open_run
from btheta_daemon.sim.faults import parse_faults
from btheta_daemon.sim.world import load_map
from tests.replay.logs import BIG, SEED, Message, messages, metadata, rewrite, tiny_map

# Simulated seconds: well into the run on the tiny map, past several planner steps.
KILL_AT = 8.0
DRIVE_DIRECT = 145


@dataclass(frozen=True)
class Restarted:
    killed: Path
    restarted: Path
    outcome: SimOutcome
    session: RestartingSimSession


@pytest.fixture(scope="module")
def restarted(tmp_path_factory: pytest.TempPathFactory) -> Restarted:
    directory = tmp_path_factory.mktemp("restarted")
    map_path = tiny_map(directory)
    session = RestartingSimSession(Config(), load_map(map_path),
                                   faults=parse_faults([f"kill_at={KILL_AT}"]),
                                   log_dir=directory / "runs", state_dir=directory / "state",
                                   seed=SEED, map_path=map_path)
    outcome = asyncio.run(session.run())
    killed, second = outcome.log_paths
    return Restarted(killed, second, outcome, session)


def test_both_logs_of_a_killed_and_restarted_run_check_clean(restarted: Restarted) -> None:
    assert restarted.session.killed_at is not None and restarted.outcome.result.finished
    first = check_run(open_run(restarted.killed))
    assert first.ok, first.divergence
    assert first.frames > 0 and any("cut off" in n for n in first.notes)
    second = check_run(open_run(restarted.restarted))
    assert second.ok, second.divergence
    run = restarted.outcome.result
    assert second.frames == run.stream.frames and second.actions == run.actions
    journalled = restarted.session.daemon.planner
    assert getattr(journalled, "replayed", 0) > 0
    assert any(f"replayed {journalled.replayed} journalled steps" in n  # type: ignore[attr-defined]
               for n in second.notes)
    commands = [m for m in messages(restarted.restarted) if m[0] == "/oi/commands"]
    assert second.commands == len(commands)


def test_both_logs_pass_from_the_cli(restarted: Restarted) -> None:
    for log in (restarted.killed, restarted.restarted):
        out = CliRunner().invoke(app, ["replay", str(log), "--check"])
        assert out.exit_code == 0, out.output
        assert "every command reproduced byte for byte" in out.output


def test_an_altered_command_after_the_restart_is_caught(restarted: Restarted,
                                                        tmp_path: Path) -> None:
    ms = messages(restarted.restarted)
    moving = [i for i, m in enumerate(ms) if m[0] == "/oi/commands"
              and m[2]["bytes"][0] == DRIVE_DIRECT and m[2]["bytes"][2]]
    target = moving[len(moving) // 3]

    def alter(i: int, m: Message) -> Message:
        if i != target:
            return m
        data = bytearray(base64.b64decode(m[2]["data"]))
        data[2] ^= 0x04  # right wheel velocity, low byte
        obj = {**m[2], "data": base64.b64encode(bytes(data)).decode(), "bytes": list(data)}
        return (m[0], m[1], obj, m[3])

    altered = rewrite(restarted.restarted, ms, tmp_path, "altered", alter)
    out = CliRunner().invoke(app, ["replay", str(altered), "--check"])
    assert out.exit_code == 1, out.output
    line = next(x for x in out.output.splitlines() if "first divergence" in x)
    number = sum(1 for m in ms[:target + 1] if m[0] == "/oi/commands")
    assert f"t={ms[target][1]:.3f} s, command {number}:" in line


def _with_resume(source: Path, directory: Path, resume: dict[str, object] | None) -> Path:
    """A copy of the restarted log whose metadata holds `resume` (None: no checkpoint)."""
    record = metadata(source)
    del record[RESUME_KEY]
    if resume is not None:
        record[RESUME_KEY] = json.dumps(resume)
    log = McapLog(directory, "copy", record, rotate_bytes=BIG, flush_interval=1.0)
    with log:
        for topic, t, obj, schema in messages(source):
            log.write(topic, t, obj, schema)
    return log.paths_written[0]


def test_a_journal_the_planner_does_not_reproduce_is_a_divergence(
        restarted: Restarted, tmp_path: Path) -> None:
    resume = json.loads(metadata(restarted.restarted)[RESUME_KEY])
    step = resume["journal"][-1]["a"]
    if "points" in step:
        step["points"] = [*step["points"][:-1], [9.0, 9.0]]
    else:
        key = "heading" if "heading" in step else "distance"
        step[key] += 0.25
    result = check_run(open_run(_with_resume(restarted.restarted, tmp_path, resume)))
    assert result.divergence is not None
    assert "journal" in result.divergence.what


def test_without_its_checkpoint_the_restarted_log_diverges(restarted: Restarted,
                                                          tmp_path: Path) -> None:
    # What the check would do without the checkpoint in the log: the fresh planner's
    # first action is not the interrupted one. Proves the checkpoint is what makes it pass.
    result = check_run(open_run(_with_resume(restarted.restarted, tmp_path, None)))
    assert result.divergence is not None
