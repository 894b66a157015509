"""The run's MCAP log: every sensor frame, command, pose, mode change, path and model, as JSON.

Usage (the runner owns the clock; nothing here reads it)::

    log = McapLog(directory, run_id, metadata=run_metadata(render_config(config), seed),
                  rotate_bytes=64 << 20, flush_interval=1.0,
                  packet_names={i: s.name for i, s in PACKETS.items()})
    log.sensors(t, frame.values)            # /oi/sensors        btheta.OiSensors
    log.command(t, data, "Drive(200, 0)")   # /oi/commands       btheta.OiCommand
    log.pose(t, x, y, theta)                # /pose              foxglove.PoseInFrame ("odom")
    log.ground_truth(t, x, y, theta)        # /sim/ground_truth  foxglove.PoseInFrame ("map")
    log.transform(t, "map", "odom", x0, y0, th0)  # /tf         foxglove.FrameTransform
    log.mode(t, "boundary", {"why": ...})   # /btheta/mode       btheta.Mode
    log.paths(t, [("boustrophedon", pts)])  # /btheta/paths      foxglove.SceneUpdate
    log.model(t, {"M": m, "B": b}, 0.34, (x0, y0))   # /btheta/model  foxglove.Grid
    log.log(t, "warning", "bump", "motion") # /log               foxglove.Log
    log.raw("/btheta/actions", t, {...})    # any topic          btheta.Json (or a named schema)
    log.maybe_flush(now)                    # call often; flushes every flush_interval of `now`
    log.close()

`t` is seconds of the daemon's clock (>= 0), written as the log time in ns. `now` in
`maybe_flush` may be any monotonic clock (the runner's wall clock): it only paces flushing.

Durability: messages gather in a chunk (CHUNK_SIZE); `flush()` ends the chunk, writes it and
fsyncs the file, so a killed daemon loses at most what came after the last flush (about
`flush_interval`). `log()` at level error or worse flushes at once. `flush()` costs one fsync
(milliseconds on an SD card): called from the event loop once a second it is acceptable.

Rotation: when a file reaches `rotate_bytes` it is finished and `<run_id>-NNN.mcap` with the
next NNN is started; every file is a complete MCAP with its own schemas, channels and the
"btheta.run" metadata record (plus "part"), so each one opens on its own.
"""

from __future__ import annotations

import os
import platform
from collections.abc import Mapping, Sequence
from importlib import metadata as package_metadata
from pathlib import Path
from typing import IO, Any

import numpy.typing as npt

from btheta_daemon.daemon import messages
from btheta_daemon.daemon.durable import fsync_directory
from btheta_daemon.daemon.errors import LogWriteError
from btheta_daemon.daemon.mcap_chunks import ChunkedMcapWriter

# Small chunks so a flush (which ends the chunk) is cheap and a truncated file loses little.
CHUNK_SIZE = 64 * 1024
METADATA_NAME = "btheta.run"
SCHEMA_ENCODING = "jsonschema"
MESSAGE_ENCODING = "json"
PROFILE = ""
LIBRARY = "btheta"
# Log levels (foxglove.LogLevel) that flush at once: ERROR and FATAL.
FLUSH_LEVEL = 4

TOPIC_SENSORS = "/oi/sensors"
TOPIC_COMMANDS = "/oi/commands"
TOPIC_POSE = "/pose"
TOPIC_GROUND_TRUTH = "/sim/ground_truth"
TOPIC_MODE = "/btheta/mode"
TOPIC_PATHS = "/btheta/paths"
TOPIC_MODEL = "/btheta/model"
TOPIC_LOG = "/log"
TOPIC_TF = "/tf"


# Distributions whose versions go into every log, so a run can be reproduced.
VERSIONED = ("btheta", "numpy", "scipy", "pydantic", "mcap")


def run_metadata(config_toml: str, seed: int, **extra: str) -> dict[str, str]:
    """The "btheta.run" record: the config as TOML, the seed, versions, and any extras."""
    record = {"config": config_toml, "seed": str(seed), "python": platform.python_version(),
              "platform": platform.platform()}
    for name in VERSIONED:
        try:
            record[f"version.{name}"] = package_metadata.version(name)
        except package_metadata.PackageNotFoundError:
            record[f"version.{name}"] = "not installed"
    return {**record, **extra}


def part_path(directory: Path, run_id: str, part: int) -> Path:
    """The file of one part of a run: `<directory>/<run_id>-NNN.mcap`."""
    return directory / f"{run_id}-{part:03d}.mcap"


class _File:
    """One open MCAP file: its writer and the schema / channel ids registered in it."""

    def __init__(self, path: Path, metadata: Mapping[str, str]) -> None:
        self.path = path
        try:
            self.stream: IO[bytes] = open(path, "xb")  # noqa: SIM115 (closed in finish())
        except OSError as exc:
            raise LogWriteError(f"cannot create log file {path}: {exc.strerror}") from exc
        self.writer = ChunkedMcapWriter(self.stream, CHUNK_SIZE)
        self.writer.start(profile=PROFILE, library=LIBRARY)
        self.writer.add_metadata(METADATA_NAME, dict(metadata))
        self.schemas: dict[str, int] = {}
        self.channels: dict[tuple[str, str], int] = {}
        # The channel ids of McapLog.frame's records (sensors, pose[, ground truth]) once
        # its first frame has registered them, by whether the frame carried ground truth.
        self.frame_channels: dict[bool, tuple[int, ...]] = {}
        self._sized_at = -1  # chunk count when size was last compared (-1: never)
        self.flush()
        fsync_directory(path.parent)  # so the new file's name survives a power cut too

    def channel(self, topic: str, schema: str) -> int:
        key = (topic, schema)
        channel = self.channels.get(key)
        if channel is None:
            if schema not in self.schemas:
                self.schemas[schema] = self.writer.register_schema(
                    schema, SCHEMA_ENCODING, messages.schema_text(schema))
            channel = self.channels[key] = self.writer.register_channel(
                topic, MESSAGE_ENCODING, self.schemas[schema])
        return channel

    def size(self) -> int:
        return self.stream.tell()

    def reached(self, limit: int) -> bool:
        """size() >= limit, asked of the stream only when a chunk was written since the
        last time (messages go to the open chunk; the file grows a chunk at a time)."""
        chunks = self.writer.chunk_count
        if chunks == self._sized_at:
            return False
        self._sized_at = chunks
        return self.size() >= limit

    def flush(self) -> None:
        self.writer.flush()
        os.fsync(self.stream.fileno())

    def finish(self) -> None:
        self.writer.finish()
        self.stream.flush()
        os.fsync(self.stream.fileno())
        self.stream.close()


class McapLog:
    """A run's MCAP log, rotated by size and flushed on a schedule the caller drives."""

    def __init__(self, directory: Path, run_id: str, metadata: Mapping[str, str],
                 rotate_bytes: int, flush_interval: float,
                 packet_names: Mapping[int, str] | None = None) -> None:
        if rotate_bytes <= CHUNK_SIZE:
            raise LogWriteError(f"log rotation size must exceed {CHUNK_SIZE} bytes, "
                                f"not {rotate_bytes}")
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise LogWriteError(f"cannot create log directory {directory}: {exc.strerror}") from exc
        self.directory = directory
        self.run_id = run_id
        self.rotate_bytes = rotate_bytes
        self.flush_interval = flush_interval
        self._metadata = {str(k): str(v) for k, v in metadata.items()}
        self._names = dict(packet_names or {})
        # Precompiled encoders of the per-frame topics (messages.py).
        self._sensors: dict[tuple[int, ...], messages.SensorsEncoder] = {}
        self._poses: dict[str, messages.PoseEncoder] = {}
        self._truth = messages.PoseEncoder("map")
        self._odom = messages.PoseEncoder("odom")
        self._commands = messages.CommandEncoder()
        self._part = 0
        self._file: _File | None = self._open(0)
        self._last_flush: float | None = None
        self._path_count = 0
        self.message_count = 0

    @property
    def paths_written(self) -> list[Path]:
        """Every file of this run so far, in order (the last one is being written)."""
        return [part_path(self.directory, self.run_id, i) for i in range(self._part + 1)]

    @property
    def current_path(self) -> Path:
        """The file being written now."""
        return part_path(self.directory, self.run_id, self._part)

    def _open(self, part: int) -> _File:
        metadata = {**self._metadata, "run_id": self.run_id, "part": str(part)}
        path = part_path(self.directory, self.run_id, part)
        try:
            return _File(path, metadata)
        except OSError as exc:
            raise LogWriteError(f"cannot start log file {path}: {exc.strerror}") from exc

    def _live(self) -> _File:
        if self._file is None:
            raise LogWriteError(f"the log {self.current_path} is closed")
        return self._file

    def write(self, topic: str, t: float, obj: Mapping[str, object], schema: str) -> None:
        """Write one message (a JSON object valid for the bundled `schema`) at time t."""
        self.write_json(topic, t, messages.encode(obj), schema)

    def write_json(self, topic: str, t: float, data: bytes, schema: str) -> None:
        """Write one message already encoded as JSON (valid for `schema`) at time t."""
        self._write_at(topic, messages.time_ns(t), data, schema)

    def _write_at(self, topic: str, ns: int, data: bytes, schema: str) -> None:
        file = self._live()
        try:
            file.writer.add_message(file.channel(topic, schema), ns, data)
            self.message_count += 1
            if file.reached(self.rotate_bytes):
                self._rotate()
        except OSError as exc:
            raise LogWriteError(f"cannot write log file {file.path}: {exc.strerror}") from exc

    def _rotate(self) -> None:
        self._live().finish()
        self._part += 1
        self._file = self._open(self._part)

    def sensors(self, t: float, values: Mapping[int, int]) -> None:
        """A decoded sensor frame (packet id -> value) on /oi/sensors."""
        keys = tuple(values)
        encoder = self._sensors.get(keys)
        if encoder is None:
            encoder = self._sensors[keys] = messages.SensorsEncoder(keys, self._names)
        self.write_json(TOPIC_SENSORS, t, encoder.encode(t, values), "btheta.OiSensors")

    def frame(self, t: float, values: Mapping[int, int], pose: tuple[float, float, float],
              truth: tuple[float, float, float] | None = None) -> None:
        """One stream frame's records at once (the hot path): sensors(t, values),
        pose(t, *pose) and, in a simulation, ground_truth(t, *truth)."""
        file = self._live()
        ns = messages.time_ns(t)
        keys = tuple(values)
        encoder = self._sensors.get(keys)
        if encoder is None:
            encoder = self._sensors[keys] = messages.SensorsEncoder(keys, self._names)
        add = file.writer.add_message
        try:
            ids = file.frame_channels.get(truth is not None)
            if ids is None:  # the file's first frame: register the channels as they are used
                ids = self._first_frame(file, ns, t, encoder.encode_at(ns, t, values), pose,
                                        truth)
            else:
                add(ids[0], ns, encoder.encode_at(ns, t, values))
                add(ids[1], ns, self._odom.encode_at(ns, t, *pose))
                if truth is not None:
                    add(ids[2], ns, self._truth.encode_at(ns, t, *truth))
            self.message_count += len(ids)
            if file.reached(self.rotate_bytes):
                self._rotate()
        except OSError as exc:
            raise LogWriteError(f"cannot write log file {file.path}: {exc.strerror}") from exc

    def _first_frame(self, file: _File, ns: int, t: float, sensors: bytes,
                     pose: tuple[float, float, float],
                     truth: tuple[float, float, float] | None) -> tuple[int, ...]:
        """frame()'s records, each channel registered just before its first message (where
        the record order of the file puts it); returns the channel ids for later frames."""
        add, channel = file.writer.add_message, file.channel
        ids = [channel(TOPIC_SENSORS, "btheta.OiSensors")]
        add(ids[0], ns, sensors)
        ids.append(channel(TOPIC_POSE, "foxglove.PoseInFrame"))
        add(ids[1], ns, self._odom.encode_at(ns, t, *pose))
        if truth is not None:
            ids.append(channel(TOPIC_GROUND_TRUTH, "foxglove.PoseInFrame"))
            add(ids[2], ns, self._truth.encode_at(ns, t, *truth))
        file.frame_channels[truth is not None] = found = tuple(ids)
        return found

    def command(self, t: float, data: bytes, meaning: str) -> None:
        """Bytes sent to the robot, with what they mean, on /oi/commands."""
        ns = messages.time_ns(t)
        self._write_at(TOPIC_COMMANDS, ns, self._commands.encode_at(ns, data, meaning),
                       "btheta.OiCommand")

    def pose(self, t: float, x: float, y: float, theta: float, frame_id: str = "odom") -> None:
        """The odometry pose estimate on /pose."""
        encoder = self._poses.get(frame_id)
        if encoder is None:
            encoder = self._poses[frame_id] = messages.PoseEncoder(frame_id)
        self.write_json(TOPIC_POSE, t, encoder.encode(t, x, y, theta), "foxglove.PoseInFrame")

    def ground_truth(self, t: float, x: float, y: float, theta: float) -> None:
        """The simulator's true pose (frame "map") on /sim/ground_truth."""
        self.write_json(TOPIC_GROUND_TRUTH, t, self._truth.encode(t, x, y, theta),
                        "foxglove.PoseInFrame")

    def transform(self, t: float, parent: str, child: str, x: float, y: float,
                  theta: float) -> None:
        """Frame `child` in frame `parent` on /tf, e.g. "odom" (the start pose) in "map".

        Foxglove's 3D panel needs it to draw /pose ("odom") and /sim/ground_truth ("map")
        together; log it once at the start (and again if the relation changes).
        """
        self.write(TOPIC_TF, t, messages.transform_message(t, parent, child, x, y, theta),
                   "foxglove.FrameTransform")

    def mode(self, t: float, mode: str, detail: Mapping[str, object]) -> None:
        """A mode change or planner decision on /btheta/mode."""
        self.write(TOPIC_MODE, t, messages.mode_message(t, mode, detail), "btheta.Mode")

    def paths(self, t: float, paths: Sequence[tuple[str, Sequence[messages.Point]]],
              frame_id: str = "odom", entity_id: str | None = None) -> None:
        """Planned paths as coloured lines on /btheta/paths.

        Without `entity_id` each call adds a new scene entity (the picture accumulates);
        with one, the call replaces the entity of that id.
        """
        if entity_id is None:
            self._path_count += 1
            entity_id = f"path-{self._path_count:06d}"
        self.write(TOPIC_PATHS, t, messages.paths_message(t, paths, entity_id, frame_id),
                   "foxglove.SceneUpdate")

    def model(self, t: float, layers: Mapping[str, npt.ArrayLike], cell_size: float,
              origin: messages.Point, frame_id: str = "odom") -> None:
        """The planner's models (e.g. {"M": ..., "B": ...}, uint8 [iy, ix]) on /btheta/model."""
        self.write(TOPIC_MODEL, t,
                   messages.grid_message(t, layers, cell_size, origin, frame_id),
                   "foxglove.Grid")

    def log(self, t: float, level: int | str, message: str, name: str) -> None:
        """A text log line on /log; error and fatal lines are flushed at once."""
        obj = messages.log_message(t, level, message, name)
        self.write(TOPIC_LOG, t, obj, "foxglove.Log")
        if obj["level"] >= FLUSH_LEVEL:
            self.flush()

    def raw(self, topic: str, t: float, obj: Mapping[str, Any],
            schema: str = "btheta.Json") -> None:
        """Any JSON object on any topic (the runner's extras: observations, actions)."""
        self.write(topic, t, obj, schema)

    def flush(self, now: float | None = None) -> None:
        """End the current chunk, write it and fsync; `now` (any clock) restarts the pacing."""
        file = self._live()
        try:
            file.flush()
        except OSError as exc:
            raise LogWriteError(f"cannot flush log file {file.path}: {exc.strerror}") from exc
        if now is not None:
            self._last_flush = now

    def maybe_flush(self, now: float) -> bool:
        """Flush if `flush_interval` has passed on the caller's clock since the last flush."""
        if self._last_flush is None:
            self._last_flush = now
            return False
        if now - self._last_flush < self.flush_interval:
            return False
        self._paced_flush(now)
        return True

    def _paced_flush(self, now: float) -> None:
        """maybe_flush's flush once the interval has passed (a subclass may not wait)."""
        self.flush(now)

    def close(self) -> None:
        """Finish the file (summary, indexes, footer); later writes raise LogWriteError."""
        if self._file is None:
            return
        file, self._file = self._file, None
        try:
            file.finish()
        except OSError as exc:
            raise LogWriteError(f"cannot finish log file {file.path}: {exc.strerror}") from exc

    def __enter__(self) -> McapLog:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
