"""ProcessMcapLog: the run's MCAP log written by a forked child process, on the other core.

The log costs about a quarter of a simulated frame's work at `--speed max` (JSON text of
three messages, the MCAP records, zstd, fsync). Here the daemon's process only checks
what the writer would refuse (a bad time, a NaN pose: `LogWriteError` at once, as
McapLog raises it), appends the call to a batch and sends the batch, pickled, down a
pipe every BATCH_RECORDS calls; the child applies the calls, in order, to the McapLog it
inherited, so the file holds the same records in the same order as an in-process McapLog
would write (`tools/compare_logs.py`). Messages other than the per-frame ones are encoded
to JSON in the daemon's process, so their errors too are raised where the call is made.

Durability: `maybe_flush` sends the batch with a flush request when the caller's clock says
`flush_interval` has passed (the child ends the chunk and fsyncs), so a killed daemon still
loses at most about a flush interval. `flush()` (and `log()` at error level) waits until
the child has flushed. When the daemon dies without `close()`, the child reads the end of
the pipe, finishes the file (summary, footer) and exits. The child ignores SIGINT and
SIGTERM (sent to the whole process group by a terminal or systemd): it ends with the pipe.

An error in the child (disk full) is reported back and raised as `LogWriteError` by the
next batch sent, flush or close. `paths_written` is exact after `close()`; before, it
lists the files up to the last flush the child confirmed.
"""

from __future__ import annotations

import contextlib
import math
import os
import pickle
import signal
import weakref
from collections.abc import Mapping
from multiprocessing import Pipe
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from btheta_daemon.daemon import messages
from btheta_daemon.daemon.errors import LogWriteError
from btheta_daemon.daemon.mcap_writer import McapLog

# Calls sent per batch: a frame's records and its command are two, so 256 are about 128
# frames (some 2 ms of work at --speed max, 2 s at real time, where maybe_flush sends
# sooner). One pickled batch is ~50 kB.
BATCH_RECORDS = 256
# The pipe's buffer, bytes (Linux F_SETPIPE_SZ; the default 64 kB holds about one batch):
# room for the child to fall a few batches behind without stalling the daemon.
PIPE_BYTES = 1 << 20
_F_SETPIPE_SZ = 1031  # fcntl.h on Linux
# Record kinds (the first item of each call in a batch).
_JSON, _FRAME, _COMMAND, _FLUSH, _CLOSE = range(5)
# Replies from the child: an acknowledged flush or close (with its part number), an error.
_ACK, _ERROR = "ack", "error"


def _finite(pose: tuple[float, float, float]) -> bool:
    x, y, theta = pose
    return math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)


def _widen(connection: Connection) -> None:
    # A bigger buffer only spares stalls; a kernel that refuses it works as well.
    with contextlib.suppress(OSError, ImportError):
        import fcntl
        fcntl.fcntl(connection.fileno(), _F_SETPIPE_SZ, PIPE_BYTES)


class ProcessMcapLog(McapLog):
    """McapLog's interface and files; the writing done by a child process (see above)."""

    def __init__(self, directory: Path, run_id: str, metadata: Mapping[str, str],
                 rotate_bytes: int, flush_interval: float,
                 packet_names: Mapping[int, str] | None = None) -> None:
        # The first file is created here, so a log that cannot start fails at once.
        super().__init__(directory, run_id, metadata, rotate_bytes, flush_interval,
                         packet_names)
        calls_out, calls_in = Pipe(duplex=False)
        replies_out, replies_in = Pipe(duplex=False)
        _widen(calls_in)
        pid = os.fork()
        if pid == 0:  # the child: write until the pipe ends, never return
            status = 1
            try:
                calls_in.close()
                replies_out.close()
                status = _serve(self, calls_out, replies_in)
            finally:
                os._exit(status)
        calls_out.close()
        replies_in.close()
        file = self._live()
        file.stream.close()  # the child's now; its buffer was flushed with the header
        self._file = None
        self._pid = pid
        self._calls = calls_in
        self._replies = replies_out
        self._batch: list[tuple[Any, ...]] = []
        self._closed = False
        # A log dropped without close(): end the pipe, so the child finishes the file.
        self._finalizer = weakref.finalize(self, _abandon, calls_in, pid)

    # --- what the daemon calls ---------------------------------------------------------
    def write_json(self, topic: str, t: float, data: bytes, schema: str) -> None:
        self._add((_JSON, topic, messages.time_ns(t), data, schema), 1)

    def frame(self, t: float, values: Mapping[int, int], pose: tuple[float, float, float],
              truth: tuple[float, float, float] | None = None) -> None:
        messages.time_ns(t)  # raises for a time the log cannot hold
        if not _finite(pose) or (truth is not None and not _finite(truth)):
            messages.encode(messages.pose_message(t, *pose, "odom"))
            if truth is not None:
                messages.encode(messages.pose_message(t, *truth, "map"))
        if type(values) is not dict:  # a frame's values are a dict; anything else is copied
            values = dict(values)
        self._add((_FRAME, t, values, pose, truth), 2 if truth is None else 3)

    def command(self, t: float, data: bytes, meaning: str) -> None:
        messages.time_ns(t)
        self._add((_COMMAND, t, data, meaning), 1)

    def flush(self, now: float | None = None) -> None:
        """Everything so far on disk (the child ends the chunk and fsyncs) when it returns."""
        self._request((_FLUSH, True))
        if now is not None:
            self._last_flush = now

    def _paced_flush(self, now: float) -> None:
        # The child flushes on its own: the daemon does not wait for the fsync.
        self._live_pipe()
        self._batch.append((_FLUSH, False))
        self._send()
        self._last_flush = now

    def close(self) -> None:
        """Finish the file (the child writes the summary and footer, then exits)."""
        if self._closed:
            return
        try:
            self._request((_CLOSE, True))
        finally:
            self._closed = True
            self._finalizer.detach()
            self._calls.close()
            self._replies.close()
            with contextlib.suppress(ChildProcessError):
                os.waitpid(self._pid, 0)

    # --- the pipe ------------------------------------------------------------------------
    def _live_pipe(self) -> None:
        if self._closed:
            raise LogWriteError(f"the log {self.current_path} is closed")

    def _add(self, record: tuple[Any, ...], count: int) -> None:
        self._live_pipe()
        batch = self._batch
        batch.append(record)
        self.message_count += count
        if len(batch) >= BATCH_RECORDS:
            self._send()

    def _send(self) -> None:
        if self._replies.poll():
            self._reply()  # only an error arrives unasked
        batch, self._batch = self._batch, []
        try:
            self._calls.send_bytes(pickle.dumps(batch, pickle.HIGHEST_PROTOCOL))
        except OSError as exc:
            raise LogWriteError(f"the log writer of {self.current_path} is gone: "
                                f"{exc.strerror}") from exc

    def _request(self, record: tuple[Any, ...]) -> None:
        """Send the batch ending with `record` and wait for the child's answer."""
        self._live_pipe()
        self._batch.append(record)
        self._send()
        self._reply()

    def _reply(self) -> None:
        try:
            kind, value = self._replies.recv()
        except (EOFError, OSError) as exc:
            raise LogWriteError(f"the log writer of {self.current_path} died") from exc
        if kind == _ERROR:
            raise LogWriteError(str(value))
        self._part = int(value)


def _abandon(calls: Connection, pid: int) -> None:
    calls.close()
    with contextlib.suppress(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)


def _serve(log: McapLog, calls: Connection, replies: Connection) -> int:
    """The child's loop: apply each batch to the inherited McapLog; exit status."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    with contextlib.suppress(ValueError):
        signal.set_wakeup_fd(-1)  # the parent's event loop is not ours
    error: str | None = None
    while True:
        try:
            batch: list[tuple[Any, ...]] = pickle.loads(calls.recv_bytes())
        except (EOFError, OSError):  # the daemon is gone: keep what it sent
            if error is None:
                with contextlib.suppress(LogWriteError):
                    McapLog.close(log)  # (log.close is the daemon side's)
            return 0
        if error is not None:  # every request hears of it until the daemon gives up
            if any(record[0] in (_FLUSH, _CLOSE) and record[-1] for record in batch):
                replies.send((_ERROR, error))
            if any(record[0] == _CLOSE for record in batch):
                return 1
            continue
        try:
            if _apply(log, batch, replies):
                return 0
        except LogWriteError as exc:
            error = str(exc)
            replies.send((_ERROR, error))


def _apply(log: McapLog, batch: list[tuple[Any, ...]], replies: Connection) -> bool:
    """One batch, in order; True once the log is closed."""
    frame, command, write_at = McapLog.frame, McapLog.command, McapLog._write_at
    for record in batch:
        kind = record[0]
        if kind == _FRAME:
            frame(log, *record[1:])
        elif kind == _COMMAND:
            command(log, *record[1:])
        elif kind == _JSON:
            write_at(log, *record[1:])
        elif kind == _FLUSH:
            McapLog.flush(log)
            if record[1]:
                replies.send((_ACK, log._part))
        else:
            McapLog.close(log)
            replies.send((_ACK, log._part))
            return True
    return False
