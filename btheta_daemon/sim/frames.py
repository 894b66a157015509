"""Precompiled robot-side encoders for the hot path: one struct pack per reply or frame.

The sans-IO codec's `encode_stream_frame` checks every value on every call; the simulator
sends a frame every 15 ms tick and keeps its values in range itself, so it compiles each
request once into a struct and an itemgetter over a flat value table indexed by packet id.
The layouts come from the codec (oi/sensors.data_layout, oi/stream.frame_layout), so both
sides agree byte for byte.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from operator import itemgetter
from typing import Any

from btheta_daemon.oi.packets import RobotModel, packet_ids
from btheta_daemon.oi.sensors import data_layout
from btheta_daemon.oi.stream import HEADER, frame_layout

# Value table layout: slots 0..255 hold packet values by id; CONST + c holds the constant c
# (frame header, n, ids), so a frame is one itemgetter over one list.
CONST = 256
TABLE_SIZE = CONST + 256
# Distance (19) and angle (20) restart from 0 each time they are sent (spec p. 27).
_RESET_ON_READ = frozenset({19, 20})


def new_table() -> list[int]:
    """A value table with every packet 0 and the constant slots filled."""
    return [0] * CONST + list(range(256))


def _getter(indices: Sequence[int]) -> Callable[[Sequence[int]], tuple[Any, ...]]:
    if len(indices) == 1:
        index = indices[0]
        return lambda table: (table[index],)
    return itemgetter(*indices)


class ReplyEncoder:
    """The data bytes of a 142 / 149 reply for one request list."""

    def __init__(self, ids: tuple[int, ...], model: RobotModel) -> None:
        layout = data_layout(ids, model)
        self.members = layout.members
        self.size = layout.size
        self.resets_counters = not _RESET_ON_READ.isdisjoint(layout.members)
        self._pack = layout.struct.pack
        self._get = _getter(layout.members)

    def encode(self, table: Sequence[int]) -> bytes:
        return self._pack(*self._get(table))


class FrameEncoder:
    """A complete stream frame (header, n, ids, data, checksum) for one request list."""

    def __init__(self, ids: tuple[int, ...], model: RobotModel) -> None:
        layout = frame_layout(ids, model)
        self.ids = ids
        self.members = layout.members
        self.size = layout.size
        self.resets_counters = not _RESET_ON_READ.isdisjoint(layout.members)
        indices = [CONST + HEADER, CONST + layout.n]
        for rid in ids:
            indices.append(CONST + rid)
            indices.extend(packet_ids(rid, model))
        indices.append(CONST)  # checksum slot (the constant 0), filled after packing
        self._pack_into = layout.full.pack_into
        self._get = _getter(indices)
        self._frame = bytearray(layout.size)  # packed into, frame after frame

    def encode(self, table: Sequence[int]) -> bytes:
        frame = self._frame
        self._pack_into(frame, 0, *self._get(table))
        frame[-1] = -sum(frame) & 0xFF  # byte sum 0 mod 256 (spec p. 22)
        return bytes(frame)
