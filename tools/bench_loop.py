"""Measure the daemon's loop: per-frame work, event-loop stalls under Theta*, dropped frames.

Usage: .venv/bin/python tools/bench_loop.py [--map maps/paper-400-01.yaml] [--seconds S]
       [--full]

1. Tick handling time: a lockstep simulated run for S simulated seconds (default 120) with
   the MCAP log on; p50 / p99 / max of the per-frame work (odometry, safety, motion, the
   command write and the log records), as wall time (on a busy machine it includes being
   preempted) and as the thread's CPU time. Targets: p99 < 1 ms.
2. Event-loop stalls: the daemon drives the simulated robot in real time (speed 1) while a
   large multi-goal Theta* search (a 160 x 160 cell model, corner to corner) runs in
   `asyncio.to_thread`, as the planner's searches do; a probe task sleeping 1 ms records
   how late it wakes. Targets: no stall > 5 ms, no frame dropped (StreamParser stats).
   The same probe runs for 2 s before the search with nothing else to do: the lag a
   loaded machine adds by itself (judge the stall figure against it).
3. --full: the wall time of `btheta sim --speed max` on the map (target < 60 s).
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Awaitable
from pathlib import Path
from typing import TypeVar

from btheta_daemon.config import Config
from btheta_daemon.coverage.theta_star import theta_star
from btheta_daemon.daemon.runner import think_in_thread
from btheta_daemon.daemon.session import SimSession
from btheta_daemon.sim.world import load_map

DEFAULT_MAP = Path("maps/paper-400-01.yaml")
P99_TARGET_MS = 1.0
STALL_TARGET_MS = 5.0
WALL_TARGET_S = 60.0
PROBE_PERIOD = 0.001  # s: the lag probe's sleep
SEARCH_SIDE = 160  # cells per side of the synthetic model the search runs on
NOISE_SECONDS = 2.0  # s of probing with no search, for the machine's own wake-up lag
_T = TypeVar("_T")


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


async def tick_times(map_path: Path, seconds: float) -> None:
    world = load_map(map_path)
    config = Config.model_validate({"planner": {"max_duration": seconds}})
    with tempfile.TemporaryDirectory() as tmp:
        session = SimSession(config, world, log_dir=Path(tmp), measure_ticks=True)
        outcome = await session.run()
    for label, times in (("wall", outcome.result.tick_times),
                         ("thread CPU", outcome.result.tick_cpu_times)):
        ticks = [t * 1000.0 for t in times]
        p99 = _percentile(ticks, 0.99)
        print(f"tick handling, {label} ({len(ticks)} frames, {seconds:g} s simulated, log on): "
              f"p50 {statistics.median(ticks):.3f} ms, p99 {p99:.3f} ms, "
              f"max {max(ticks):.3f} ms "
              f"(target p99 < {P99_TARGET_MS} ms: {'met' if p99 < P99_TARGET_MS else 'MISSED'})")


def _search() -> int:
    side = SEARCH_SIDE
    passable = {(i, j) for i in range(side) for j in range(side)
                if not (side // 3 <= i <= 2 * side // 3 and j < side - 5)}
    goals = [(side - 1, 0), (side - 1, 1)]
    result = theta_star(passable, (0, 0), goals)
    return result.expansions


async def _probe(lags: list[float], stop: asyncio.Event) -> None:
    loop = asyncio.get_running_loop()
    while not stop.is_set():
        before = loop.time()
        await asyncio.sleep(PROBE_PERIOD)
        lags.append(loop.time() - before - PROBE_PERIOD)


async def _lags_during(task: Awaitable[_T]) -> tuple[_T, list[float]]:
    """What `task` returns, and how late the 1 ms probe woke while it ran."""
    lags: list[float] = []
    stop = asyncio.Event()
    probe = asyncio.create_task(_probe(lags, stop), name="bench-probe")
    try:
        return await task, lags
    finally:
        stop.set()
        await probe


async def stalls(map_path: Path) -> None:
    world = load_map(map_path)
    config = Config.model_validate({"planner": {"max_duration": 60.0}})
    session = SimSession(config, world, speed=1.0)
    run = asyncio.create_task(session.run(), name="bench-run")
    await asyncio.sleep(1.0)  # the run is under way: frames flowing, robot driving
    # The same probe with no search running: how late the machine itself wakes the loop
    # (on a shared machine, other processes' load; nothing the daemon can change).
    _, idle = await _lags_during(asyncio.sleep(NOISE_SECONDS))
    frames_before = session.daemon.pilot.frames
    started = time.perf_counter()
    # As the daemon runs its planner.
    expansions, lags = await _lags_during(think_in_thread(_search))
    searched = time.perf_counter() - started
    frames = session.daemon.pilot.frames - frames_before
    session.daemon.request_stop("bench over")
    outcome = await run
    worst = max(lags) * 1000.0
    stats = outcome.result.stream
    expected = searched / 0.015
    print(f"Theta* search in a thread: {searched * 1000:.0f} ms, {expansions} expansions; "
          f"frames handled meanwhile {frames} (about {expected:.0f} due)")
    print(f"event-loop lag while searching: p99 {_percentile(lags, 0.99) * 1000:.2f} ms, "
          f"max {worst:.2f} ms (target < {STALL_TARGET_MS} ms: "
          f"{'met' if worst < STALL_TARGET_MS else 'MISSED'})")
    print(f"event-loop lag with no search ({NOISE_SECONDS:g} s, the machine's noise): "
          f"p99 {_percentile(idle, 0.99) * 1000:.2f} ms, max {max(idle) * 1000:.2f} ms; "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    print(f"stream: {stats.frames} frames, {stats.checksum_errors} bad checksums, "
          f"{stats.resyncs} resyncs, {stats.bytes_dropped} bytes dropped")


def full_run(map_path: Path) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        btheta = Path(sys.executable).parent / "btheta"
        done = subprocess.run([str(btheta), "sim", "--map",
                               str(map_path.resolve()), "--speed", "max"], cwd=tmp,
                              capture_output=True, text=True, check=False)
        wall = time.perf_counter() - started
    print(done.stdout[-2500:])
    if done.returncode not in (0, 1):
        print(done.stderr[-2000:])
    print(f"btheta sim --speed max on {map_path.name}: {wall:.1f} s wall "
          f"(target < {WALL_TARGET_S:g} s: {'met' if wall < WALL_TARGET_S else 'MISSED'})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", type=Path, default=DEFAULT_MAP)
    parser.add_argument("--seconds", type=float, default=120.0)
    parser.add_argument("--full", action="store_true", help="also time a full btheta sim")
    args = parser.parse_args()
    asyncio.run(tick_times(args.map, args.seconds))
    asyncio.run(stalls(args.map))
    if args.full:
        full_run(args.map)


if __name__ == "__main__":
    main()
