"""`btheta replay --check`: the logged frames, replayed through the daemon's own core,
reproduce every logged command; one altered command byte is caught."""

from __future__ import annotations

import re
from pathlib import Path

from typer.testing import CliRunner

from btheta_daemon.cli import app
from btheta_daemon.replay.check import check_run
from btheta_daemon.replay.source import open_run
from tests.replay.logs import Message, Recorded, flip_command_byte, rewrite

DRIVE_DIRECT = 145


def test_check_reproduces_every_command(recorded: Recorded,
                                        recorded_messages: list[Message]) -> None:
    result = check_run(open_run(recorded.log))
    run = recorded.outcome.result
    assert result.ok, result.divergence
    assert result.frames == run.stream.frames and result.actions == run.actions
    logged = [m for m in recorded_messages if m[0] == "/oi/commands"]
    assert result.commands == len(logged)
    assert result.notes == ()


def test_check_passes_from_the_cli(recorded: Recorded) -> None:
    out = CliRunner().invoke(app, ["replay", str(recorded.log), "--check"])
    assert out.exit_code == 0, out.output
    assert "every command reproduced byte for byte" in out.output


def _moving_drive(ms: list[Message], after: int) -> int:
    """Index of the first Drive Direct with both wheels turning, at or after message `after`."""
    for i in range(after, len(ms)):
        topic, _, obj, _ = ms[i]
        if topic == "/oi/commands" and obj["bytes"][0] == DRIVE_DIRECT and obj["bytes"][2]:
            return i
    raise AssertionError("no moving Drive Direct in the log")


def test_one_altered_command_byte_is_the_first_divergence(
        recorded: Recorded, recorded_messages: list[Message], tmp_path: Path) -> None:
    ms = recorded_messages
    target = _moving_drive(ms, len(ms) // 2)
    _, t, original, _ = ms[target]

    alter = flip_command_byte(target, -1, 0x01)  # left wheel velocity, low byte

    altered = rewrite(recorded.log, ms, tmp_path, "altered", alter)
    out = CliRunner().invoke(app, ["replay", str(altered), "--check"])
    assert out.exit_code == 1, out.output
    line = next(x for x in out.output.splitlines() if "first divergence" in x)
    assert f"t={t:.3f} s" in line
    original_hex = bytes(original["bytes"]).hex(" ")
    changed = bytearray(original["bytes"])
    changed[-1] ^= 0x01
    match = re.search(r"expected (.*), got (.*)$", line)
    assert match is not None
    assert match[1].startswith(bytes(changed).hex(" "))
    assert match[2].startswith(original_hex)
    number = sum(1 for m in ms[:target + 1] if m[0] == "/oi/commands")
    assert f"command {number}:" in line


def test_a_planner_that_decides_differently_is_caught(
        recorded: Recorded, recorded_messages: list[Message], tmp_path: Path) -> None:
    # A logged action the planner would not take: the check names the action.
    ms = recorded_messages
    target = next(i for i, m in enumerate(ms) if m[0] == "/btheta/actions"
                  and m[2].get("action") == "advance" and m[2]["index"] > 5)

    def alter(i: int, m: Message) -> Message:
        return m if i != target else (m[0], m[1], {**m[2], "distance": 0.5}, m[3])

    result = check_run(open_run(rewrite(recorded.log, ms, tmp_path, "planner", alter)))
    assert result.divergence is not None
    assert result.divergence.what == f"action {ms[target][2]['index']}"
    assert "0.5" in result.divergence.expected


def _begin_frames(ms: list[Message], shift_index: int | None = None,
                  drop: bool = False) -> list[Message]:
    """The log with one action's `frame` moved a frame later, or every `frame` dropped."""
    out: list[Message] = []
    for topic, t, obj, schema in ms:
        if topic == "/btheta/actions" and "frame" in obj:
            if drop:
                obj = {k: v for k, v in obj.items() if k != "frame"}
            elif obj["index"] == shift_index:
                obj = {**obj, "frame": obj["frame"] + 1}
        out.append((topic, t, obj, schema))
    return out


def test_the_runner_logs_when_each_action_began(recorded_messages: list[Message]) -> None:
    actions = [m[2] for m in recorded_messages
               if m[0] == "/btheta/actions" and m[2]["action"] != "finished"]
    assert actions and all(isinstance(a["frame"], int) for a in actions)
    assert [a["frame"] for a in actions] == sorted(a["frame"] for a in actions)
    # and the exact clock of every frame (the timestamp is rounded to ns)
    frames = [(t, obj) for topic, t, obj, _ in recorded_messages if topic == "/oi/sensors"]
    assert all(abs(obj["clock"] - t) < 1e-9 for t, obj in frames)


def test_a_begin_frame_one_late_is_caught(recorded: Recorded,
                                          recorded_messages: list[Message],
                                          tmp_path: Path) -> None:
    late = rewrite(recorded.log, _begin_frames(recorded_messages, shift_index=20), tmp_path,
                   "late")
    result = check_run(open_run(late))
    assert result.divergence is not None and result.divergence.what.startswith("command")


def test_without_begin_frames_the_log_order_tells(recorded: Recorded,
                                                  recorded_messages: list[Message],
                                                  tmp_path: Path) -> None:
    # A log of a runner that did not log `frame` (exact in a lockstep simulation).
    bare = rewrite(recorded.log, _begin_frames(recorded_messages, drop=True), tmp_path, "bare")
    assert check_run(open_run(bare)).ok


def test_a_logged_pause_is_applied_at_its_frame(recorded: Recorded,
                                               recorded_messages: list[Message],
                                               tmp_path: Path) -> None:
    # This run was never paused: a pause record makes the replay stop the wheels there.
    ms = recorded_messages
    at = _moving_drive(ms, len(ms) // 3)
    # No `frame` field: the record's place in the log says when (before the frame at `at`).
    pause = ("/btheta/control", ms[at][1], {"command": "pause"}, "btheta.Json")
    paused = rewrite(recorded.log, [*ms[:at], pause, *ms[at:]], tmp_path, "paused")
    result = check_run(open_run(paused))
    assert result.divergence is not None
    assert result.divergence.t == ms[at][1]
    assert result.divergence.got.startswith("91 00 00 00 00")
