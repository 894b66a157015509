"""An MCAP writer whose per-message cost is one struct pack: the run log's hot path.

`mcap.writer.Writer` builds a `Message` dataclass and a dozen small stream writes per
message (about 6 us each; the daemon logs four messages per 15 ms frame, ~400k frames on a
large map). This writer packs a message record straight into the open chunk's bytearray and
keeps the chunk's message index as plain lists; every other record (header, schemas,
channels, chunks, indexes, statistics, summary, footer) is serialised by the mcap package's
own record classes, in the same order and layout as its Writer (with chunking, ZSTD or no
compression, all indexes, repeated schemas and channels, statistics, summary offsets and
CRCs on, data CRC off), so the file is byte for byte what `mcap.writer.Writer` writes.
"""

from __future__ import annotations

import struct
import zlib
from typing import IO

import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

MAGIC = bytes((137, 77, 67, 65, 80, 48, 13, 10))  # MCAP spec: "\x89MCAP0\r\n"
# Message record: opcode, record length, channel id, sequence, log time, publish time.
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_MESSAGE_FIELDS = _MESSAGE_HEAD.size - 9  # record length less the data
_FOOTER_HEAD = struct.Struct("<BQQQ")
# Message index record head: opcode, record length, channel id, byte length of the entries.
_INDEX_HEAD = struct.Struct("<BQHI")
_FOOTER_FIELDS = 8 + 8 + 4  # summary start, summary offset start, summary CRC


def _take(builder: RecordBuilder) -> bytes:
    """The builder's bytes so far (it starts over empty)."""
    return bytes(builder.end())  # type: ignore[no-untyped-call]


def _record_bytes(*records: McapRecord) -> bytes:
    builder = RecordBuilder()
    for record in records:
        record.write(builder)
    return _take(builder)


def _message_index(channel_id: int, entries: list[int]) -> bytes:
    """A MessageIndex record (what mcap.records.MessageIndex.write writes) in one pack."""
    size = 8 * len(entries)
    return (_INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 2 + 4 + size, channel_id, size)
            + struct.pack(f"<{len(entries)}Q", *entries))


class ChunkedMcapWriter:
    """Writes one MCAP file to a binary stream; the caller owns (and closes) the stream."""

    def __init__(self, stream: IO[bytes], chunk_size: int, compress: bool = True) -> None:
        self._stream = stream
        self._chunk_size = chunk_size
        self._compression = "zstd" if compress else ""
        # zstandard.compress(data) is ZstdCompressor(level=3).compress(data) (its docs), the
        # call mcap's Writer makes; one compressor for every chunk spares its set-up.
        self._zstd = zstandard.ZstdCompressor(level=3)
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk = bytearray()  # uncompressed records of the open chunk
        self._index: dict[int, list[int]] = {}  # channel -> time, offset, time, offset...
        self._chunk_start = 0
        self._chunk_end = 0
        self._chunk_messages = 0
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = {}  # messages per channel, in order of first use
        self._messages = 0
        self._start = 0
        self._end = 0
        self._chunk_count = 0

    @property
    def chunk_count(self) -> int:
        """Chunks written so far: between chunks the stream does not grow."""
        return self._chunk_count

    def start(self, profile: str, library: str) -> None:
        self._stream.write(MAGIC + _record_bytes(Header(profile, library)))

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        offset = self._stream.tell()
        record = _record_bytes(Metadata(name=name, metadata=data))
        self._stream.write(record)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(record),
                                                    name=name))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._schemas.append(schema)
        self._chunk += _record_bytes(schema)
        self._maybe_finish_chunk()
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        channel = Channel(id=len(self._channels) + 1, topic=topic,
                          message_encoding=message_encoding, metadata={},
                          schema_id=schema_id)
        self._channels.append(channel)
        self._chunk += _record_bytes(channel)
        self._maybe_finish_chunk()
        return channel.id

    def add_message(self, channel_id: int, log_time: int, data: bytes) -> None:
        """One message (sequence 0, publish time = log time) into the open chunk."""
        chunk = self._chunk
        if self._chunk_messages == 0:
            self._chunk_start = self._chunk_end = log_time
        elif log_time < self._chunk_start:
            self._chunk_start = log_time
        elif log_time > self._chunk_end:
            self._chunk_end = log_time
        index = self._index.get(channel_id)
        if index is None:
            index = self._index[channel_id] = []
        index += (log_time, len(chunk))
        self._chunk_messages += 1
        chunk += _MESSAGE_HEAD.pack(Opcode.MESSAGE, _MESSAGE_FIELDS + len(data), channel_id,
                                    0, log_time, log_time)
        chunk += data
        if len(chunk) > self._chunk_size:
            self._finish_chunk()

    def _maybe_finish_chunk(self) -> None:
        if len(self._chunk) > self._chunk_size:
            self._finish_chunk()

    def _finish_chunk(self) -> None:
        """Write the open chunk and its message indexes (a chunk without messages waits)."""
        if self._chunk_messages == 0:
            return
        # The file's statistics, gathered per chunk rather than per message.
        if self._messages == 0:
            self._start, self._end = self._chunk_start, self._chunk_end
        else:
            self._start = min(self._start, self._chunk_start)
            self._end = max(self._end, self._chunk_end)
        self._messages += self._chunk_messages
        counts = self._counts
        for channel_id, entries in self._index.items():
            counts[channel_id] = counts.get(channel_id, 0) + len(entries) // 2
        self._chunk_count += 1
        raw = bytes(self._chunk)
        data = self._zstd.compress(raw) if self._compression else raw
        stream = self._stream
        chunk_offset = stream.tell()
        record = _record_bytes(Chunk(compression=self._compression, data=data,
                                     message_start_time=self._chunk_start,
                                     message_end_time=self._chunk_end,
                                     uncompressed_crc=zlib.crc32(raw),
                                     uncompressed_size=len(raw)))
        stream.write(record)
        index_offset = chunk_offset + len(record)
        parts: list[bytes] = []
        offsets: dict[int, int] = {}
        position = index_offset
        for channel_id, entries in self._index.items():
            offsets[channel_id] = position
            part = _message_index(channel_id, entries)
            parts.append(part)
            position += len(part)
        indexes = b"".join(parts)
        stream.write(indexes)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=self._chunk_start, message_end_time=self._chunk_end,
            chunk_start_offset=chunk_offset, chunk_length=len(record),
            message_index_offsets=offsets, message_index_length=len(indexes),
            compression=self._compression, compressed_size=len(data),
            uncompressed_size=len(raw)))
        self._chunk = bytearray()
        self._index = {}
        self._chunk_messages = 0
        self._chunk_start = self._chunk_end = 0

    def flush(self) -> None:
        """End the open chunk (if it holds messages) and flush the stream (no fsync)."""
        self._finish_chunk()
        self._stream.flush()

    def finish(self) -> None:
        """The last chunk, data end, summary and footer; the stream stays open."""
        self._finish_chunk()
        stream = self._stream
        stream.write(_record_bytes(DataEnd(0)))
        summary_start = stream.tell()
        builder = RecordBuilder()
        offsets: list[SummaryOffset] = []
        stats = Statistics(
            attachment_count=0, channel_count=len(self._channels),
            channel_message_counts=dict(self._counts), chunk_count=self._chunk_count,
            message_count=self._messages, metadata_count=len(self._metadata_indexes),
            message_start_time=self._start, message_end_time=self._end,
            schema_count=len(self._schemas))
        groups: list[tuple[Opcode, list[McapRecord]]] = [
            (Opcode.SCHEMA, list(self._schemas)), (Opcode.CHANNEL, list(self._channels)),
            (Opcode.STATISTICS, [stats]), (Opcode.CHUNK_INDEX, list(self._chunk_indexes)),
            (Opcode.ATTACHMENT_INDEX, []), (Opcode.METADATA_INDEX, list(self._metadata_indexes)),
        ]
        for opcode, records in groups:
            group_start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(SummaryOffset(group_opcode=opcode,
                                         group_start=summary_start + group_start,
                                         group_length=builder.count - group_start))
        offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = _take(builder)
        crc = zlib.crc32(_FOOTER_HEAD.pack(Opcode.FOOTER, _FOOTER_FIELDS, summary_start,
                                           offset_start), zlib.crc32(summary))
        stream.write(summary)
        stream.write(_record_bytes(Footer(summary_start=summary_start,
                                          summary_offset_start=offset_start,
                                          summary_crc=crc)))
        stream.write(MAGIC)
