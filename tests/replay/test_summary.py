"""`btheta replay LOG`: the summary of a real lockstep run agrees with the run itself."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from btheta_daemon.cli import app
from btheta_daemon.replay.path import Window
from btheta_daemon.replay.replayed import Replayed, replay_log
from btheta_daemon.replay.summary import summary_lines
from tests.replay.logs import Message, Recorded, rewrite


def test_summary_matches_the_run_and_the_judge(recorded: Recorded, whole: Replayed) -> None:
    replayed = whole  # the map is found next to the log by its name
    s, result, report = replayed.summary, recorded.outcome.result, recorded.outcome.report
    assert replayed.world is not None and replayed.world.name == "mini"
    assert s.ended.startswith("completed") and result.finished
    assert s.frames == result.stream.frames and s.actions == result.actions
    assert s.duration == pytest.approx(result.duration, abs=0.02)
    assert s.coverage is not None
    assert s.coverage.coverage == pytest.approx(report.coverage, abs=2e-3)
    assert s.coverage.accessible_m2 == pytest.approx(report.accessible_m2)
    assert s.path_frame == "map"
    assert s.path_length == pytest.approx(sum(m for _, m in s.length_by_kind))
    assert s.path_length == pytest.approx(report.path_length_m, rel=0.02)
    lengths = dict(s.length_by_kind)
    assert lengths["boustrophedon"] > 0.5 and lengths["boundary"] > 0.0
    assert sum(n for _, n in s.actions_by_kind) == s.actions
    assert s.regions >= 1 and s.faults == () and s.warnings == ()
    # The runner's end record: its planner time and the stream parser's counters.
    assert s.planner_time == pytest.approx(result.planner_time)
    assert s.stream.startswith(f"{result.stream.frames} good frames, 0 bad checksums")


def test_cli_prints_the_summary(recorded: Recorded) -> None:
    result = CliRunner().invoke(app, ["replay", str(recorded.log), "--map",
                                      str(recorded.map_path)])
    assert result.exit_code == 0, result.output
    assert "completed" in result.output and "coverage:" in result.output
    assert "warning" not in result.output


def _moving_at(whole: Replayed, fraction: float) -> float:
    """Seconds from the start of the run at which the robot has driven `fraction` of its
    path (it is moving then: the window below holds some driving whatever the planner does
    before, such as turning on the spot for a while)."""
    samples, first_t = whole.data.truth, whole.data.first_t
    assert samples and first_t is not None
    total = sum(math.dist((a.x, a.y), (b.x, b.y)) for a, b in itertools.pairwise(samples))
    driven = 0.0
    for a, b in itertools.pairwise(samples):
        driven += math.dist((a.x, a.y), (b.x, b.y))
        if driven >= fraction * total:
            return b.t - first_t
    raise AssertionError("the run never drove that far")


def test_a_window_restricts_the_summary(recorded: Recorded, whole: Replayed) -> None:
    all_of_it = whole.summary
    start = math.floor(_moving_at(whole, 1 / 3))
    part = replay_log(recorded.log, window=Window(start, start + 20.0)).summary
    assert part.duration == pytest.approx(20.0, abs=0.02)
    assert part.frames == pytest.approx(20.0 / 0.015, abs=2)
    assert 0.0 < part.path_length < all_of_it.path_length
    assert part.actions < all_of_it.actions
    assert part.coverage is not None and all_of_it.coverage is not None
    assert part.coverage.coverage < all_of_it.coverage.coverage
    assert part.window == f"{start:g} s .. {start + 20:g} s"
    late = replay_log(recorded.log, window=Window(start=all_of_it.duration - 5.0)).summary
    assert late.duration == pytest.approx(5.0, abs=0.02)


def test_a_window_ending_before_it_starts_is_refused(recorded: Recorded) -> None:
    result = CliRunner().invoke(app, ["replay", str(recorded.log), "--from", "5",
                                      "--to", "2"])
    assert result.exit_code != 0
    assert "--to 2 is before --from 5" in str(result.exception)


def test_rotated_parts_replay_as_one_run(recorded: Recorded, recorded_messages: list[Message],
                                        whole: Replayed, tmp_path: Path) -> None:
    # 200 kB parts: the run's few MB become many files, each a complete MCAP.
    first = rewrite(recorded.log, recorded_messages, tmp_path, "rotated",
                    rotate_bytes=200_000)
    parts = sorted(tmp_path.glob("rotated-*.mcap"))
    assert len(parts) >= 3 and first == parts[0]
    expected = whole.summary
    for given in (first, tmp_path, tmp_path / "rotated.mcap"):
        s = replay_log(given).summary
        assert (s.frames, s.actions, s.run_id) == (expected.frames, expected.actions, "rotated")
        assert s.path_length == pytest.approx(expected.path_length)
        assert s.coverage is not None and whole.summary.coverage is not None
        assert s.coverage.coverage == whole.summary.coverage.coverage
    later = replay_log(parts[1])
    assert later.notes and "part 1" in later.notes[0]
    assert later.summary.frames < expected.frames


def test_summary_lines_are_aligned(whole: Replayed) -> None:
    lines = summary_lines(whole.summary)
    col = lines[0].index("run-")
    assert lines[0].startswith("run:")
    for line in lines:
        assert line[col - 1] == " " and line[col] != " ", line
    assert any(line.strip().startswith("boustrophedon:") for line in lines)


def test_a_logged_result_record_gives_planner_time_and_parser_counters(
        recorded: Recorded, recorded_messages: list[Message], tmp_path: Path) -> None:
    last_t = recorded_messages[-1][1]
    result = {"reason": "SIGTERM", "planner_time": 1.25, "actions": 3,
              "stream": {"frames": 10, "checksum_errors": 3, "resyncs": 2, "bytes_dropped": 40}}
    content = [*recorded_messages, ("/btheta/result", last_t, result, "btheta.Json")]
    s = replay_log(rewrite(recorded.log, content, tmp_path, "result")).summary
    assert s.planner_time == 1.25
    assert "3 bad checksums, 2 resyncs, 40 bytes dropped" in s.stream
    assert s.ended == "stopped (SIGTERM)"


def test_the_map_is_found_by_the_path_the_log_names(recorded: Recorded,
                                                    tmp_path: Path) -> None:
    moved = tmp_path / "elsewhere.mcap"  # no map next to it
    moved.write_bytes(recorded.log.read_bytes())
    replayed = replay_log(moved)
    assert replayed.summary.map_note == f"map {recorded.map_path.resolve()}"
    assert replayed.summary.coverage is not None
