"""Stream (148) frames: strict sans-IO parsing on the client side, encoding on the robot side.

Frame (spec pp. 21-22): [19][n][id 1][data 1...][id 2][data 2...]...[checksum], where n
counts the bytes between itself and the checksum and the low byte of the sum of every
byte, header and checksum included, is 0. A group id appears once, followed by the data
of all its members. The parser accepts a frame only when n is exactly the length the
requested list implies, every id is the requested one at its position, and the checksum
passes; on any mismatch it looks for the next header ONE byte after the false start, so a
real frame hidden inside garbage is never skipped.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from functools import cache
from operator import itemgetter
from typing import Final

from btheta_daemon.oi.errors import StreamListError
from btheta_daemon.oi.packets import PACKETS, RobotModel, packet_ids
from btheta_daemon.oi.sensor_frame import SensorFrame
from btheta_daemon.oi.sensors import member_values

HEADER: Final = 19  # stream frame header byte (spec p. 22)
MAX_N: Final = 255  # n is one byte, so a frame body cannot be longer
STREAM_PERIOD_MS: Final = 15  # one frame every 15 ms (p. 21)
BITS_PER_BYTE: Final = 10  # 8N1 on the wire: start bit, 8 data bits, stop bit (p. 22)


@dataclass(frozen=True, slots=True)
class FrameLayout:
    """The precompiled shape of one stream frame for a request list."""

    ids: tuple[int, ...]
    members: tuple[int, ...]
    n: int
    size: int
    id_offsets: tuple[tuple[int, int], ...]  # (offset from the header, expected id)
    data: struct.Struct  # whole frame; header, n, ids and checksum are pad bytes
    full: struct.Struct  # whole frame with ids, for encoding


@cache
def frame_layout(ids: tuple[int, ...], model: RobotModel) -> FrameLayout:
    """Layout of a stream frame (cached); raises StreamListError if it cannot be framed."""
    if not ids:
        raise StreamListError("a stream needs at least one packet id (148 0 stops it)")
    members: list[int] = []
    offsets: list[tuple[int, int]] = []
    data_fmt, full_fmt, offset = ">xx", ">BB", 2
    for rid in ids:
        sub = packet_ids(rid, model)
        codes = "".join(PACKETS[pid].struct_code for pid in sub)
        offsets.append((offset, rid))
        offset += 1 + sum(PACKETS[pid].size for pid in sub)
        data_fmt += "x" + codes
        full_fmt += "B" + codes
        members.extend(sub)
    n = offset - 2
    if n > MAX_N:
        raise StreamListError(
            f"stream list {list(ids)} needs {n} bytes per frame; at most {MAX_N} fit")
    return FrameLayout(ids, tuple(members), n, offset + 1, tuple(offsets),
                       struct.Struct(data_fmt + "x"), struct.Struct(full_fmt + "B"))


def stream_frame_size(ids: Iterable[int], model: RobotModel = "create2") -> int:
    """Total bytes of one frame: header, n, ids, data and checksum."""
    return frame_layout(tuple(ids), model).size


def max_frame_bytes(baud: int) -> int:
    """Longest frame that fits the 15 ms slot at this baud rate (172 at 115200, p. 22).

    A longer frame eventually corrupts the stream, so check `stream_frame_size` against it.
    """
    return baud * STREAM_PERIOD_MS // (1000 * BITS_PER_BYTE)


def encode_stream_frame(ids: Iterable[int], values: Mapping[int, int],
                        model: RobotModel = "create2") -> bytes:
    """The frame the robot sends for this list and these packet values (robot side)."""
    layout = frame_layout(tuple(ids), model)
    fields: list[int] = [HEADER, layout.n]
    data = iter(member_values(layout.members, values))
    for rid in layout.ids:
        fields.append(rid)
        fields.extend(next(data) for _ in packet_ids(rid, model))
    body = layout.full.pack(*fields, 0)
    checksum = -sum(body) & 0xFF  # makes the byte sum of the frame 0 mod 256 (p. 22)
    return body[:-1] + bytes((checksum,))


def _byte_getter(offsets: tuple[int, ...]
                 ) -> Callable[[bytes | bytearray | memoryview], tuple[int, ...]]:
    """A function returning the bytes at these offsets as a tuple (itemgetter, any length)."""
    if len(offsets) == 1:
        only = offsets[0]
        return lambda data: (data[only],)
    return itemgetter(*offsets)


@dataclass(frozen=True, slots=True)
class StreamStats:
    """Counters: good frames, frames failing only the checksum, false starts, bytes dropped.

    Every false start (a 19 that did not begin a good frame) counts one resync, checksum
    failures included; bytes_dropped counts each discarded byte once.
    """

    frames: int
    checksum_errors: int
    resyncs: int
    bytes_dropped: int


class StreamParser:
    """Client side of the stream: feed received bytes, get the SensorFrames they complete."""

    def __init__(self, ids: Iterable[int], model: RobotModel = "create2") -> None:
        self._layout = frame_layout(tuple(ids), model)
        self._model: RobotModel = model
        # The id bytes of a frame, read at their offsets in one call, and what they must be.
        offsets = self._layout.id_offsets
        self._ids = _byte_getter(tuple(off for off, _ in offsets))
        self._expected = tuple(rid for _, rid in offsets)
        self._buf = bytearray()
        self._frames = 0
        self._checksum_errors = 0
        self._resyncs = 0
        self._dropped = 0

    @property
    def ids(self) -> tuple[int, ...]:
        return self._layout.ids

    @property
    def frame_size(self) -> int:
        return self._layout.size

    @property
    def stats(self) -> StreamStats:
        return StreamStats(self._frames, self._checksum_errors, self._resyncs, self._dropped)

    @property
    def buffered(self) -> int:
        """Bytes held back waiting for the rest of a possible frame."""
        return len(self._buf)

    def reset(self) -> None:
        """Drop any partial frame (e.g. after the stream was restarted)."""
        self._dropped += len(self._buf)
        self._buf.clear()

    def feed(self, data: bytes | bytearray | memoryview) -> list[SensorFrame]:
        """Frames completed by these bytes, oldest first; garbage is counted, never raised."""
        lay = self._layout
        if not self._buf and len(data) == lay.size and self._whole(data):
            # The usual read: exactly one good frame and nothing held back.
            self._frames += 1
            return [SensorFrame(dict(zip(lay.members, lay.data.unpack(data), strict=True)),
                                self._model)]
        buf = self._buf
        buf += data
        frames: list[SensorFrame] = []
        n, size = lay.n, lay.size
        unpack, members, model = lay.data.unpack, lay.members, self._model
        end = len(buf)
        pos = 0
        while True:
            start = buf.find(HEADER, pos)
            if start < 0:
                self._dropped += end - pos
                pos = end
                break
            self._dropped += start - pos
            pos = start
            if start + 1 >= end:
                break
            if buf[start + 1] != n:
                pos = self._false_start(start)
                continue
            if start + size > end:
                break
            frame = buf[start:start + size]
            if self._ids(frame) != self._expected:
                pos = self._false_start(start)
                continue
            if sum(frame) & 0xFF:
                self._checksum_errors += 1
                pos = self._false_start(start)
                continue
            frames.append(SensorFrame(dict(zip(members, unpack(frame), strict=True)), model))
            pos = start + size
        del buf[:pos]
        self._frames += len(frames)
        return frames

    def _whole(self, data: bytes | bytearray | memoryview) -> bool:
        """True if data (one frame's length) is exactly one good frame."""
        return (data[0] == HEADER and data[1] == self._layout.n
                and self._ids(data) == self._expected and not sum(data) & 0xFF)

    def _false_start(self, start: int) -> int:
        """Count a header that began no frame; resume the search one byte after it."""
        self._resyncs += 1
        self._dropped += 1
        return start + 1
