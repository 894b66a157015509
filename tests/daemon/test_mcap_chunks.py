"""ChunkedMcapWriter writes exactly the bytes mcap.writer.Writer writes, and files that read."""

from __future__ import annotations

import io

from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from btheta_daemon.daemon.mcap_chunks import ChunkedMcapWriter

# One step of a log: ("schema",), ("channel", schema pick), ("message", channel pick, time
# step, size), ("flush",).
_step = st.one_of(
    st.tuples(st.just("schema")),
    st.tuples(st.just("channel"), st.integers(0, 5)),
    st.tuples(st.just("message"), st.integers(0, 5), st.integers(-3, 50), st.integers(0, 300)),
    st.tuples(st.just("flush")),
)


class _Library:
    """mcap.writer.Writer behind ChunkedMcapWriter's interface (the reference)."""

    def __init__(self, out: io.BytesIO, chunk_size: int, compress: bool) -> None:
        self._w = Writer(out, chunk_size=chunk_size,
                         compression=CompressionType.ZSTD if compress else CompressionType.NONE)

    def start(self, profile: str, library: str) -> None:
        self._w.start(profile=profile, library=library)

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self._w.add_metadata(name, data)

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        return int(self._w.register_schema(name, encoding, data))

    def register_channel(self, topic: str, encoding: str, schema_id: int) -> int:
        return int(self._w.register_channel(topic, encoding, schema_id))

    def add_message(self, channel_id: int, log_time: int, data: bytes) -> None:
        self._w.add_message(channel_id, log_time=log_time, data=data, publish_time=log_time)

    def flush(self) -> None:
        self._w.flush()  # type: ignore[no-untyped-call]

    def finish(self) -> None:
        self._w.finish()  # type: ignore[no-untyped-call]


def _replay(steps: list[tuple[object, ...]], chunk_size: int, compress: bool,
            library: bool) -> bytes:
    out = io.BytesIO()
    writer: _Library | ChunkedMcapWriter = (
        _Library(out, chunk_size, compress) if library
        else ChunkedMcapWriter(out, chunk_size, compress=compress))
    writer.start("", "btheta")
    writer.add_metadata("btheta.run", {"seed": "3"})
    schemas: list[int] = []
    channels: list[int] = []
    clock = 1_000
    data = bytes(range(256)) * 2
    for step in steps:
        kind, args = step[0], [int(a) for a in step[1:]]  # type: ignore[call-overload]
        if kind == "schema":
            schemas.append(writer.register_schema(f"s{len(schemas)}", "jsonschema",
                                                  b'{"type":"object"}'))
        elif kind == "channel" and schemas:
            channels.append(writer.register_channel(f"/t{len(channels)}", "json",
                                                    schemas[args[0] % len(schemas)]))
        elif kind == "message" and channels:
            clock = max(0, clock + args[1])
            writer.add_message(channels[args[0] % len(channels)], clock, data[:args[2]])
        elif kind == "flush":
            writer.flush()
    writer.finish()
    return out.getvalue()


@settings(max_examples=60, deadline=None)
@given(st.lists(_step, max_size=60), st.sampled_from([64, 300, 4096]), st.booleans())
def test_same_bytes_as_the_mcap_library(steps: list[tuple[object, ...]], chunk_size: int,
                                        compress: bool) -> None:
    ours = _replay(steps, chunk_size, compress, library=False)
    assert ours == _replay(steps, chunk_size, compress, library=True)
    reader = make_reader(io.BytesIO(ours))
    read = list(reader.iter_messages())
    wanted = sum(1 for s in steps if s[0] == "message")
    assert len(read) <= wanted
    summary = reader.get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == len(read)


def test_messages_read_back_in_order() -> None:
    out = io.BytesIO()
    writer = ChunkedMcapWriter(out, 256)
    writer.start("", "btheta")
    schema = writer.register_schema("s", "jsonschema", b"{}")
    a = writer.register_channel("/a", "json", schema)
    b = writer.register_channel("/b", "json", schema)
    for k in range(100):
        writer.add_message(a if k % 3 else b, 1000 * k, f'{{"k":{k}}}'.encode())
        if k == 50:
            writer.flush()
    writer.finish()
    got = [(channel.topic, message.log_time, message.data)
           for _, channel, message in make_reader(io.BytesIO(out.getvalue())).iter_messages()]
    assert got == [("/a" if k % 3 else "/b", 1000 * k, f'{{"k":{k}}}'.encode())
                   for k in range(100)]
