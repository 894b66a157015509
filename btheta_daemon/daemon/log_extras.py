"""What a run's log carries besides the recorder's topics, for `btheta replay` and Foxglove.

- `source_metadata()`: the digest of the btheta source that ran ("source" in the log's
  metadata record). `btheta replay --check` rebuilds the daemon from the code installed
  when it runs; with other code (an update, a developer's edit) a divergence says nothing
  about the run, and comparing the digests tells which case it is.
- `log_world(log, world)`: a simulation's map on /map (foxglove.Grid in frame "map", one
  UINT8 field "occupied", 1 = wall), so Foxglove's 3D panel draws the room under /pose,
  /sim/ground_truth, /btheta/paths and /btheta/model (tools/foxglove-layout.json).
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

import numpy as np

from btheta_daemon.daemon.mcap_log import McapLog
from btheta_daemon.daemon.messages import grid_message
from btheta_daemon.sim.world import WorldMap

SOURCE_KEY = "source"
TOPIC_MAP = "/map"
MAP_FRAME = "map"
MAP_FIELD = "occupied"
# Metres the map lies below the planner's grids (/btheta/model, at z = 0): two planes at one
# height flicker in a 3D view.
MAP_BELOW = 0.01
# The package whose files make up the digest: every module and bundled schema.
_PACKAGE = Path(__file__).resolve().parents[1]
_SUFFIXES = (".py", ".json")
# Hex digits kept: 64 bits tell two versions apart and stay readable in a summary.
DIGEST_CHARS = 16


@functools.cache
def source_digest() -> str:
    """sha256 over the package's sources (relative path and bytes of each file, sorted)."""
    digest = hashlib.sha256()
    files = sorted(p for p in _PACKAGE.rglob("*") if p.suffix in _SUFFIXES and p.is_file())
    for path in files:
        digest.update(path.relative_to(_PACKAGE).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()[:DIGEST_CHARS]


def source_metadata() -> dict[str, str]:
    """The metadata entry naming the code that wrote the log."""
    return {SOURCE_KEY: source_digest()}


def log_world(log: McapLog, world: WorldMap, t: float = 0.0) -> None:
    """The map on /map, its pixel (0, 0) at the map's origin (iy = 0 the bottom row)."""
    occupied = np.asarray(world.occupied, dtype=np.uint8)
    message = grid_message(t, {MAP_FIELD: occupied}, world.resolution, world.origin,
                           MAP_FRAME)
    message["pose"]["position"]["z"] = -MAP_BELOW
    log.write(TOPIC_MAP, t, message, "foxglove.Grid")
