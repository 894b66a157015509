"""ProcessMcapLog: the same files as McapLog, errors where the call is made, and a file
finished by the child when the daemon dies without closing its log."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from btheta_daemon.daemon.errors import LogWriteError
from btheta_daemon.daemon.log_process import BATCH_RECORDS, ProcessMcapLog
from btheta_daemon.daemon.mcap_log import LogReader, McapLog, read_log, run_files
from tests.daemon.test_mcap_log import METADATA, NAMES, write_everything

BIG = 64 << 20
ROTATE = 100_000
FRAMES = 3000


def write_run(log: McapLog) -> None:
    """Frames, commands and every other message kind, flushed now and then."""
    for i in range(FRAMES):
        t = i * 0.015
        log.frame(t, {7: i % 4, 43: i * 7 % 65536, 25: 1000 + i}, (i * 1e-3, 0.5, 0.1),
                  (i * 1e-3 + 1e-4, 0.5, 0.1) if i % 2 else None)
        log.command(t, bytes([145, 0, i % 200, 0, 100]), f"DriveDirect({i % 200}, 100)")
        if i % 500 == 0:
            write_everything(log, t)
        if i % 700 == 0:
            log.flush()


@pytest.mark.parametrize("rotate", [BIG, ROTATE])
def test_files_are_byte_for_byte_what_mcap_log_writes(tmp_path: Path, rotate: int) -> None:
    here, there = tmp_path / "in", tmp_path / "child"
    with McapLog(here, "run", METADATA, rotate, 1.0, NAMES) as plain:
        write_run(plain)
    with ProcessMcapLog(there, "run", METADATA, rotate, 1.0, NAMES) as forked:
        write_run(forked)
    assert forked.message_count == plain.message_count
    mine, theirs = run_files(here, "run"), run_files(there, "run")
    assert forked.paths_written == theirs
    assert [p.name for p in mine] == [p.name for p in theirs]
    assert (len(mine) > 1) == (rotate == ROTATE)
    for a, b in zip(mine, theirs, strict=True):
        assert a.read_bytes() == b.read_bytes()


def test_flush_puts_everything_on_disk(tmp_path: Path) -> None:
    log = ProcessMcapLog(tmp_path, "f", {}, BIG, 1.0)
    for i in range(BATCH_RECORDS // 3):  # less than a batch: still in this process
        log.pose(i * 0.1, float(i), 0.0, 0.0)
    log.flush()
    reader = LogReader(log.current_path)
    assert [e.obj["pose"]["position"]["x"] for e in reader] == [
        float(i) for i in range(BATCH_RECORDS // 3)]
    assert reader.truncated  # not closed yet
    log.close()
    reader = LogReader(log.current_path)
    assert len(list(reader)) == BATCH_RECORDS // 3 and reader.complete


def test_refusals_are_raised_by_the_call(tmp_path: Path) -> None:
    log = ProcessMcapLog(tmp_path, "bad", {}, BIG, 1.0)
    with pytest.raises(LogWriteError, match="NaN"):
        log.frame(0.0, {7: 0}, (math.nan, 0.0, 0.0))
    with pytest.raises(LogWriteError, match="NaN"):
        log.frame(0.0, {7: 0}, (0.0, 0.0, 0.0), (0.0, math.inf, 0.0))
    with pytest.raises(LogWriteError, match=">= 0"):
        log.command(-1.0, b"\x80", "Start")
    with pytest.raises(LogWriteError, match="log level"):
        log.log(0.0, "loud", "x", "y")
    log.frame(0.0, {7: 1}, (0.0, 0.0, 0.0))
    log.close()
    with pytest.raises(LogWriteError, match="closed"):
        log.frame(0.1, {7: 0}, (0.0, 0.0, 0.0))
    assert [e.topic for e in read_log(log.current_path)] == ["/oi/sensors", "/pose"]
    with pytest.raises(LogWriteError, match="cannot create log file"):
        ProcessMcapLog(tmp_path, "bad", {}, BIG, 1.0)


KILLED = textwrap.dedent("""
    import os, signal, sys
    from pathlib import Path
    from btheta_daemon.daemon.log_process import ProcessMcapLog
    log = ProcessMcapLog(Path(sys.argv[1]), "killed", {}, 64 << 20, 1.0)
    for i in range(2000):
        log.frame(i * 0.015, {7: i % 4}, (float(i), 0.0, 0.0))
        if i == 999:
            log.flush()
    os.kill(os.getpid(), signal.SIGKILL)
""")


def test_a_killed_daemon_leaves_a_finished_file(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-c", KILLED, str(tmp_path)], check=False,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == -9, done.stderr
    path = tmp_path / "killed-000.mcap"
    deadline = time.monotonic() + 30.0
    while True:  # the child finishes the file once it reads the end of the pipe
        reader = LogReader(path)
        xs = [e.obj["pose"]["position"]["x"] for e in reader if e.topic == "/pose"]
        if reader.complete or time.monotonic() > deadline:
            break
        time.sleep(0.05)
    assert reader.complete
    # Everything up to the flush, and every batch sent after it; only the last, unsent
    # batch (under BATCH_RECORDS frames) is lost with the process.
    assert xs == [float(i) for i in range(len(xs))]
    assert 2000 - BATCH_RECORDS < len(xs) <= 2000
