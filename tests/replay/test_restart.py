"""A run killed mid-way and restarted from its checkpoint (`btheta sim --fault kill_at=T`):
both logs pass `btheta replay --check`; the restarted one is rebuilt from the checkpoint its
log carries, and an altered command or journal in it is caught."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from btheta_daemon.cli import app
from btheta_daemon.daemon.checkpoint import RESUME_KEY
from btheta_daemon.daemon.log_extras import SOURCE_KEY
from btheta_daemon.daemon.mcap_log import McapLog
from btheta_daemon.replay.check import check_run
from btheta_daemon.replay.source import open_run
from tests.replay.logs import (
    BIG,
    Restarted,
    flip_command_byte,
    messages,
    metadata,
    rewrite,
)

DRIVE_DIRECT = 145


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

    alter = flip_command_byte(target, 2, 0x04)  # right wheel velocity, low byte

    altered = rewrite(restarted.restarted, ms, tmp_path, "altered", alter)
    out = CliRunner().invoke(app, ["replay", str(altered), "--check"])
    assert out.exit_code == 1, out.output
    line = next(x for x in out.output.splitlines() if "first divergence" in x)
    number = sum(1 for m in ms[:target + 1] if m[0] == "/oi/commands")
    assert f"t={ms[target][1]:.3f} s, command {number}:" in line


def _copy(source: Path, directory: Path, record: dict[str, str]) -> Path:
    """A copy of a log with the metadata `record`."""
    log = McapLog(directory, "copy", record, rotate_bytes=BIG, flush_interval=1.0)
    with log:
        for topic, t, obj, schema in messages(source):
            log.write(topic, t, obj, schema)
    return log.paths_written[0]


def _with_resume(source: Path, directory: Path, resume: dict[str, object] | None) -> Path:
    """A copy of the restarted log whose metadata holds `resume` (None: no checkpoint)."""
    record = metadata(source)
    del record[RESUME_KEY]
    if resume is not None:
        record[RESUME_KEY] = json.dumps(resume)
    return _copy(source, directory, record)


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


def test_a_log_written_by_other_code_says_so(restarted: Restarted, tmp_path: Path) -> None:
    ours = check_run(open_run(restarted.restarted)).notes
    assert not any("other btheta code" in n for n in ours)
    record = metadata(restarted.restarted)
    record[SOURCE_KEY] = "0" * len(record[SOURCE_KEY])
    notes = check_run(open_run(_copy(restarted.restarted, tmp_path, record))).notes
    assert any(f"other btheta code wrote this log (source {record[SOURCE_KEY]}" in n
               for n in notes)
