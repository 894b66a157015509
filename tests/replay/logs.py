"""Real logs for the replay tests: a lockstep `btheta sim` run on a tiny map, and rewrites."""

from __future__ import annotations

import asyncio
import base64
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader

from btheta_daemon.config import Config
from btheta_daemon.daemon.mcap_log import LogReader, McapLog
from btheta_daemon.daemon.session import SimOutcome, SimSession
from btheta_daemon.daemon.sim_restart import RestartingSimSession
from btheta_daemon.pose import Pose
from btheta_daemon.sim.faults import FaultConfig, parse_faults
from btheta_daemon.sim.world import WorldMap, load_map, save_map

# 1.0 m x 0.8 m inside 5 cm walls: a lockstep run takes a few seconds.
MAP_W_PX, MAP_H_PX, RESOLUTION = 20, 16, 0.05
START = Pose(0.3, 0.3, 0.0)
# The planner's (and simulator's) seed: not the config's planner.seed (0), so the check
# must take the seed the run really used from the log.
SEED = 5
# The rewrite keeps the chunking the daemon uses (64 MB rotation: never rotates here).
BIG = 64 << 20

Message = tuple[str, float, dict[str, Any], str]  # topic, t, object, schema name


@dataclass(frozen=True)
class Recorded:
    log: Path  # the run's first (only) part
    map_path: Path
    world: WorldMap
    outcome: SimOutcome


def tiny_map(directory: Path) -> Path:
    occupied = np.zeros((MAP_H_PX, MAP_W_PX), dtype=bool)
    occupied[[0, -1], :] = True
    occupied[:, [0, -1]] = True
    path = directory / "mini.yaml"
    save_map(WorldMap(occupied=occupied, resolution=RESOLUTION, start=START, name="mini"), path)
    return path


def record_run(directory: Path, config: Config | None = None,
               faults: FaultConfig | None = None, seed: int = SEED) -> Recorded:
    """A lockstep run of the daemon on the simulator (to its end), logged in `directory`."""
    map_path = tiny_map(directory)
    world = load_map(map_path)
    session = SimSession(config or Config(), world, log_dir=directory, faults=faults,
                         seed=seed, map_path=map_path)
    outcome = asyncio.run(session.run())
    return Recorded(outcome.log_paths[0], map_path, world, outcome)


@dataclass(frozen=True)
class Restarted:
    """A run killed at `kill_at` and restarted from its checkpoint: both logs."""

    killed: Path
    restarted: Path
    outcome: SimOutcome
    session: RestartingSimSession


def record_restarted_run(directory: Path, kill_at: float) -> Restarted:
    """`btheta sim --fault kill_at=T` on the tiny map, lockstep, to its end."""
    map_path = tiny_map(directory)
    session = RestartingSimSession(Config(), load_map(map_path),
                                   faults=parse_faults([f"kill_at={kill_at}"]),
                                   log_dir=directory / "runs", state_dir=directory / "state",
                                   seed=SEED, map_path=map_path)
    outcome = asyncio.run(session.run())
    killed, second = outcome.log_paths
    return Restarted(killed, second, outcome, session)


def messages(path: Path) -> list[Message]:
    """Every message of a log in file order, with its schema name."""
    out: list[Message] = []
    with open(path, "rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages(
                log_time_order=False):
            name = schema.name if schema is not None else "btheta.Json"
            out.append((channel.topic, message.log_time / 1e9, json.loads(message.data), name))
    return out


def metadata(path: Path) -> dict[str, str]:
    reader = LogReader(path)
    for _ in reader:
        pass
    record = dict(reader.metadata["btheta.run"])
    return {k: v for k, v in record.items() if k not in ("run_id", "part")}


def rewrite(source: Path, content: list[Message], directory: Path, run_id: str,
            change: Callable[[int, Message], Message] = lambda i, m: m,
            rotate_bytes: int = BIG) -> Path:
    """A copy of a log (its metadata and `content`, its messages) with message i replaced
    by change(i, message); returns its first part."""
    log = McapLog(directory, run_id, metadata(source), rotate_bytes=rotate_bytes,
                  flush_interval=1.0)
    with log:
        for i, message in enumerate(content):
            topic, t, obj, schema = change(i, message)
            log.write(topic, t, obj, schema)
    return log.paths_written[0]


def flip_command_byte(target: int, index: int, mask: int) -> Callable[[int, Message], Message]:
    """A `rewrite` edit: message `target` (an /oi/commands record) with byte `index` of its
    command XORed with `mask`, in both its base64 data and its byte list."""
    def alter(i: int, m: Message) -> Message:
        if i != target:
            return m
        data = bytearray(base64.b64decode(m[2]["data"]))
        data[index] ^= mask
        obj = {**m[2], "data": base64.b64encode(bytes(data)).decode(), "bytes": list(data)}
        return (m[0], m[1], obj, m[3])
    return alter
