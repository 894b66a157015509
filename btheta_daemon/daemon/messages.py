"""The JSON messages the MCAP log holds: pure builders, one per topic, plus the bundled schemas.

Every builder returns a plain dict that validates against the JSON Schema named next to it.
The `foxglove.*` schemas in `schemas/` are copies of the Foxglove well-known message types
(github.com/foxglove/foxglove-sdk, `schemas/jsonschema/`, MIT licence, Copyright (c) Foxglove
Technologies Inc.), so the Foxglove app draws these topics without a plug-in; the `btheta.*`
schemas are our own. Timestamps are `{sec, nsec}` of the daemon's clock; byte fields base64.

Schema per builder:
  sensors_message -> btheta.OiSensors     command_message -> btheta.OiCommand
  pose_message    -> foxglove.PoseInFrame mode_message    -> btheta.Mode
  paths_message   -> foxglove.SceneUpdate grid_message    -> foxglove.Grid
  log_message     -> foxglove.Log         transform_message -> foxglove.FrameTransform
"""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Callable, Mapping, Sequence
from functools import cache
from importlib import resources
from operator import itemgetter
from typing import Any

import numpy as np
import numpy.typing as npt

from btheta_daemon.daemon.errors import LogWriteError

JsonObject = dict[str, Any]
Point = tuple[float, float]

NS_PER_S = 1_000_000_000

# foxglove.LogLevel (foxglove.Log schema): UNKNOWN 0, DEBUG 1, INFO 2, WARNING 3, ERROR 4, FATAL 5.
LOG_LEVELS: dict[str, int] = {"unknown": 0, "debug": 1, "info": 2, "warning": 3, "warn": 3,
                              "error": 4, "critical": 5, "fatal": 5}
# foxglove.LineType LINE_STRIP and foxglove.NumericType UINT8 (SceneUpdate / Grid schemas).
LINE_STRIP = 0
UINT8 = 1
# RGBA (0..1) per action kind (coverage/actions.py kinds); anything else is drawn grey.
KIND_COLOURS: dict[str, tuple[float, float, float, float]] = {
    "boustrophedon": (0.12, 0.47, 0.71, 1.0),
    "boundary": (1.0, 0.50, 0.05, 1.0),
    "backtracking": (0.84, 0.15, 0.16, 1.0),
}
OTHER_COLOUR = (0.5, 0.5, 0.5, 1.0)
# Line width in metres: thin next to the 0.34 m robot, thick enough to see on a room map.
PATH_THICKNESS = 0.02


@cache
def schema_text(name: str) -> bytes:
    """The bundled JSON Schema called `name` (e.g. "foxglove.Grid"), as bytes."""
    try:
        return (resources.files("btheta_daemon.daemon") / "schemas" / f"{name}.json").read_bytes()
    except FileNotFoundError as exc:
        raise LogWriteError(f"no bundled JSON schema named '{name}'") from exc


def schema_json(name: str) -> JsonObject:
    """The bundled JSON Schema called `name`, parsed."""
    parsed: JsonObject = json.loads(schema_text(name))
    return parsed


def timestamp(t: float) -> JsonObject:
    """Seconds of the daemon clock as a Foxglove `time` ({sec, nsec}); t must be >= 0."""
    ns = time_ns(t)
    return {"sec": ns // NS_PER_S, "nsec": ns % NS_PER_S}


def time_ns(t: float) -> int:
    """Seconds -> integer nanoseconds (MCAP log time), refusing what a u64 cannot hold."""
    if not math.isfinite(t) or t < 0:
        raise LogWriteError(f"log time must be a finite number of seconds >= 0, not {t!r}")
    return round(t * NS_PER_S)


def _pose(x: float, y: float, theta: float) -> JsonObject:
    # A yaw about +z as a unit quaternion: (0, 0, sin(theta/2), cos(theta/2)).
    return {
        "position": {"x": float(x), "y": float(y), "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(theta / 2), "w": math.cos(theta / 2)},
    }


def sensors_message(t: float, values: Mapping[int, int], names: Mapping[int, str]) -> JsonObject:
    """btheta.OiSensors: packet id -> value, and name -> value for ids `names` knows.

    `clock` is t itself (JSON keeps a float exactly; the timestamp rounds to ns), so that
    `btheta replay --check` hands the safety timers the very times the daemon used.
    """
    packets = {str(pid): int(v) for pid, v in sorted(values.items())}
    named = {names.get(pid, f"packet_{pid}"): int(v) for pid, v in sorted(values.items())}
    return {"timestamp": timestamp(t), "clock": float(t), "packets": packets, "named": named}


def command_message(t: float, data: bytes, meaning: str) -> JsonObject:
    """btheta.OiCommand: the bytes as base64 and as integers, with their meaning."""
    return {"timestamp": timestamp(t), "data": base64.b64encode(data).decode("ascii"),
            "bytes": list(data), "meaning": meaning}


def pose_message(t: float, x: float, y: float, theta: float, frame_id: str) -> JsonObject:
    """foxglove.PoseInFrame of a planar pose."""
    return {"timestamp": timestamp(t), "frame_id": frame_id, "pose": _pose(x, y, theta)}


def transform_message(t: float, parent: str, child: str, x: float, y: float,
                      theta: float) -> JsonObject:
    """foxglove.FrameTransform: where frame `child` sits in frame `parent` (planar)."""
    pose = _pose(x, y, theta)
    return {"timestamp": timestamp(t), "parent_frame_id": parent, "child_frame_id": child,
            "translation": pose["position"], "rotation": pose["orientation"]}


def mode_message(t: float, mode: str, detail: Mapping[str, object]) -> JsonObject:
    """btheta.Mode: a mode change or planner decision and its details."""
    return {"timestamp": timestamp(t), "mode": mode, "detail": dict(detail)}


def _colour(kind: str) -> JsonObject:
    r, g, b, a = KIND_COLOURS.get(kind, OTHER_COLOUR)
    return {"r": r, "g": g, "b": b, "a": a}


def _line(kind: str, points: Sequence[Point]) -> JsonObject:
    return {
        "type": LINE_STRIP, "pose": _pose(0.0, 0.0, 0.0), "thickness": PATH_THICKNESS,
        "scale_invariant": False,
        "points": [{"x": float(px), "y": float(py), "z": 0.0} for px, py in points],
        "color": _colour(kind), "colors": [], "indices": [],
    }


def paths_message(t: float, paths: Sequence[tuple[str, Sequence[Point]]], entity_id: str,
                  frame_id: str) -> JsonObject:
    """foxglove.SceneUpdate: one entity holding a line strip per (kind, points) path.

    An entity replaces the earlier one with the same id, so a new id adds to the picture.
    """
    stamp = timestamp(t)
    entity = {
        "timestamp": stamp, "frame_id": frame_id, "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False,
        "metadata": [{"key": "kinds", "value": ",".join(kind for kind, _ in paths)}],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
        "lines": [_line(kind, points) for kind, points in paths],
        "triangles": [], "texts": [], "models": [],
    }
    return {"deletions": [], "entities": [entity]}


def grid_message(t: float, layers: Mapping[str, npt.ArrayLike], cell_size: float,
                 origin: Point, frame_id: str) -> JsonObject:
    """foxglove.Grid of uint8 layers (same shape, indexed [iy, ix], iy = 0 the bottom row).

    Each layer is one UINT8 field of the packed cells, in the order given; row 0 of the
    data is the row at `origin` (the grid's corner), which is Foxglove's convention too.
    """
    arrays = [np.asarray(a) for a in layers.values()]
    if not arrays:
        raise LogWriteError("a model grid needs at least one layer")
    shape = arrays[0].shape
    if len(shape) != 2 or any(a.shape != shape for a in arrays):
        raise LogWriteError(f"model layers must be 2-D and of one shape, got "
                            f"{[a.shape for a in arrays]}")
    packed: npt.NDArray[np.uint8] = np.stack([a.astype(np.uint8) for a in arrays], axis=-1)
    cols = shape[1]
    return {
        "timestamp": timestamp(t), "frame_id": frame_id,
        "pose": _pose(origin[0], origin[1], 0.0),
        "column_count": cols, "cell_size": {"x": float(cell_size), "y": float(cell_size)},
        "row_stride": cols * len(arrays), "cell_stride": len(arrays),
        "fields": [{"name": name, "offset": i, "type": UINT8} for i, name in enumerate(layers)],
        "data": base64.b64encode(np.ascontiguousarray(packed).tobytes()).decode("ascii"),
    }


def log_level(level: int | str) -> int:
    """A foxglove.LogLevel number from a number 0..5 or a name (debug, info, warning, ...)."""
    if isinstance(level, str):
        try:
            return LOG_LEVELS[level.lower()]
        except KeyError as exc:
            raise LogWriteError(f"unknown log level '{level}'") from exc
    if not 0 <= level <= max(LOG_LEVELS.values()):
        raise LogWriteError(f"log level must be 0..5, not {level}")
    return level


def log_message(t: float, level: int | str, message: str, name: str, file: str = "",
                line: int = 0) -> JsonObject:
    """foxglove.Log."""
    return {"timestamp": timestamp(t), "level": log_level(level), "message": message,
            "name": name, "file": file, "line": line}


def _to_json(value: object) -> object:
    # numpy scalars and arrays, tuples-as-lists are handled by json itself; anything else
    # becomes its text so a detail never stops the log.
    if isinstance(value, np.generic | np.ndarray):
        return value.tolist()
    return str(value)


def encode(obj: Mapping[str, object]) -> bytes:
    """Compact JSON bytes; NaN and infinities are refused (JSON has no spelling for them)."""
    try:
        return json.dumps(obj, separators=(",", ":"), allow_nan=False,
                          default=_to_json).encode("utf-8")
    except ValueError as exc:
        raise LogWriteError(f"cannot log a message holding NaN or infinity: {exc}") from exc


# --- precompiled encoders for the per-frame topics ---------------------------------------
# A frame logs a sensor message, two poses and a command (~400k frames on a large map), and
# json.dumps of those dicts costs ~70 us a frame. These write the same bytes as
# `encode(<builder>(...))` from %-templates compiled once per shape (tests compare them).

_STAMP = '{"timestamp":{"sec":%d,"nsec":%d}'


def _json_text(value: object) -> str:
    """A constant as compact JSON, escaped for a %-template."""
    return json.dumps(value, separators=(",", ":")).replace("%", "%%")


class SensorsEncoder:
    """`encode(sensors_message(t, values, names))` for frames with one fixed key order."""

    def __init__(self, keys: Sequence[int], names: Mapping[int, str]) -> None:
        self.keys = tuple(keys)
        order = sorted(self.keys)
        # The named map, as the builder's dict comprehension leaves it: first position of a
        # name, value of its last packet.
        named: dict[str, int] = {}
        for index, pid in enumerate(order):
            named[names.get(pid, f"packet_{pid}")] = order[index]
        packets = ",".join(f"{_json_text(str(pid))}:%d" for pid in order)
        labels = ",".join(f"{_json_text(name)}:%d" for name in named)
        self._template = (_STAMP + ',"clock":%r,"packets":{' + packets + '},"named":{'
                          + labels + "}}").encode("ascii")
        # Every integer of the template, packets then names, fetched in one call.
        self._ints = _getter([*order, *named.values()])

    def encode(self, t: float, values: Mapping[int, int]) -> bytes:
        return self.encode_at(time_ns(t), t, values)

    def encode_at(self, ns: int, t: float, values: Mapping[int, int]) -> bytes:
        """encode() with ns = time_ns(t) already worked out (and t thereby checked)."""
        return self._template % (ns // NS_PER_S, ns % NS_PER_S, float(t), *self._ints(values))


def _getter(keys: Sequence[int]) -> Callable[[Mapping[int, int]], tuple[int, ...]]:
    """A function returning the values of these keys as a tuple (itemgetter, any length)."""
    if len(keys) > 1:
        return itemgetter(*keys)
    return lambda values: tuple(values[key] for key in keys)


class PoseEncoder:
    """`encode(pose_message(t, x, y, theta, frame_id))` for one frame id."""

    def __init__(self, frame_id: str) -> None:
        self.frame_id = frame_id
        self._template = (_STAMP + ',"frame_id":' + _json_text(frame_id)
                          + ',"pose":{"position":{"x":%r,"y":%r,"z":0.0},'
                          '"orientation":{"x":0.0,"y":0.0,"z":%r,"w":%r}}}').encode("ascii")

    def encode(self, t: float, x: float, y: float, theta: float) -> bytes:
        return self.encode_at(time_ns(t), t, x, y, theta)

    def encode_at(self, ns: int, t: float, x: float, y: float, theta: float) -> bytes:
        """encode() with ns = time_ns(t) already worked out (and t thereby checked)."""
        x, y = float(x), float(y)
        half = theta / 2
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(half)):
            return encode(pose_message(t, x, y, theta, self.frame_id))  # raises as it does
        return self._template % (ns // NS_PER_S, ns % NS_PER_S, x, y, math.sin(half),
                                 math.cos(half))


# Distinct (bytes, meaning) commands whose JSON tail is kept (a run sends a few hundred).
COMMAND_CACHE = 4096


class CommandEncoder:
    """`encode(command_message(t, data, meaning))`, the tail cached per command."""

    def __init__(self) -> None:
        self._tails: dict[tuple[bytes, str], bytes] = {}

    def encode(self, t: float, data: bytes, meaning: str) -> bytes:
        return self.encode_at(time_ns(t), data, meaning)

    def encode_at(self, ns: int, data: bytes, meaning: str) -> bytes:
        """encode() with ns = time_ns(t) already worked out (and t thereby checked)."""
        key = (data, meaning)
        tail = self._tails.get(key)
        if tail is None:
            body = encode({"data": base64.b64encode(data).decode("ascii"),
                           "bytes": list(data), "meaning": meaning})
            tail = b"," + body[1:]
            if len(self._tails) >= COMMAND_CACHE:
                self._tails.clear()
            self._tails[key] = tail
        return b'{"timestamp":{"sec":%d,"nsec":%d}' % (ns // NS_PER_S, ns % NS_PER_S) + tail
