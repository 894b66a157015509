"""Compare two runs' MCAP logs message by message: topic, log time and the data bytes.

Usage: .venv/bin/python tools/compare_logs.py A.mcap B.mcap [--ignore-topic TOPIC ...]

A rotated run is named by its first part (`<run_id>-000.mcap`); the parts after it
(`-001`, ...) are read on in order. Chunking may differ between two runs (the log flushes on
the wall clock), so records are compared as the message sequence each file holds, in the
order written, less the fields measured on the wall clock (the planner time in
/btheta/result). The "btheta.run" metadata is compared too, less the keys that differ
between any two runs (run id, part, source digest, the map file's absolute path). Exit
status 0 when identical, 1 otherwise. Used to show that a speed change leaves a run's
commands and messages as they were.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Iterator
from itertools import zip_longest
from pathlib import Path
from typing import NamedTuple

from mcap.reader import make_reader

# Metadata that names the run, the code or where it was run from rather than what it did.
VOLATILE_METADATA = frozenset({"run_id", "part", "source", "map_path"})
# Fields measured on the wall clock, left out of these topics' messages before comparing.
VOLATILE_FIELDS: dict[str, tuple[str, ...]] = {"/btheta/result": ("planner_time",)}
_PART = re.compile(r"^(?P<stem>.*)-(?P<part>\d{3})\.mcap$")


class Record(NamedTuple):
    topic: str
    log_time: int  # ns
    data: bytes


def run_parts(first: Path) -> list[Path]:
    """The file and, for a `-NNN.mcap` part, the run's later parts that exist."""
    match = _PART.match(first.name)
    if match is None:
        return [first]
    parts: list[Path] = []
    number = int(match["part"])
    while True:
        path = first.with_name(f"{match['stem']}-{number:03d}.mcap")
        if not path.exists():
            return parts
        parts.append(path)
        number += 1


def records(paths: list[Path]) -> Iterator[Record]:
    """Every message of the files in order: topic, log time and the raw data."""
    for path in paths:
        with path.open("rb") as stream:
            for _, channel, message in make_reader(stream).iter_messages(
                    log_time_order=False):
                yield Record(channel.topic, message.log_time,
                             _steady(channel.topic, bytes(message.data)))


def _steady(topic: str, data: bytes) -> bytes:
    """The message without its wall-clock fields (VOLATILE_FIELDS), else as it is."""
    fields = VOLATILE_FIELDS.get(topic)
    if not fields:
        return data
    obj = json.loads(data)
    for name in fields:
        obj.pop(name, None)
    return json.dumps(obj, sort_keys=True).encode()


def run_metadata(paths: list[Path]) -> dict[str, str]:
    """The first file's "btheta.run" metadata, without the volatile keys."""
    with paths[0].open("rb") as stream:
        for record in make_reader(stream).iter_metadata():
            if record.name == "btheta.run":
                return {k: v for k, v in record.metadata.items()
                        if k not in VOLATILE_METADATA}
    return {}


def compare(a: list[Path], b: list[Path], ignore: frozenset[str]) -> list[str]:
    """Differences between the two runs (empty when identical), at most a few lines."""
    problems: list[str] = []
    meta_a, meta_b = run_metadata(a), run_metadata(b)
    for key in sorted(meta_a.keys() | meta_b.keys()):
        if meta_a.get(key) != meta_b.get(key):
            problems.append(f"metadata {key!r}: {meta_a.get(key)!r} != {meta_b.get(key)!r}")
    count = 0
    mine = (r for r in records(a) if r.topic not in ignore)
    theirs = (r for r in records(b) if r.topic not in ignore)
    for index, (x, y) in enumerate(zip_longest(mine, theirs)):
        if x != y:
            problems.append(f"message {index}: {_show(x)} != {_show(y)}")
            break
        count += 1
    print(f"{count} messages compared")
    return problems


def _show(record: Record | None) -> str:
    if record is None:
        return "(end of log)"
    return f"{record.topic} @ {record.log_time} ns {record.data[:160]!r}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument("--ignore-topic", action="append", default=[],
                        help="a topic left out of the comparison (repeatable)")
    args = parser.parse_args()
    a, b = run_parts(args.a), run_parts(args.b)
    print(f"A: {', '.join(map(str, a))}\nB: {', '.join(map(str, b))}")
    problems = compare(a, b, frozenset(args.ignore_topic))
    for line in problems:
        print(line)
    print("identical" if not problems else "DIFFERENT")
    return 0 if not problems else 1


if __name__ == "__main__":
    sys.exit(main())
