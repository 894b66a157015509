"""How much of each map B-Theta* covers when its boundary follows give up, with frontier
exploration on and off: the planner's recovery from follows that never close, measured on
the ideal executor (every follow longer than --cap diameters is given up).

    .venv/bin/python tools/capped_follows.py [--cap 10] [--daemon] [MAP.yaml ...]

Without maps it runs the paper maps paper-300-01..04, paper-400-01..02, office and
two-rooms. One row per map: coverage and path length (diameters) with frontiers on, the
frontiers it explored, and coverage and path length with them off. With --daemon each
map is cleaned instead by the daemon and a simulated Create (odometry drifts, the
battery runs down; config planner.max_boundary_diameters = --cap, frontiers on): one row
per map with coverage, path length, frontiers explored and how the run ended.
"""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import sys
from pathlib import Path

import numpy as np

from btheta_daemon.config import Config
from btheta_daemon.coverage.params import PlannerParams
from btheta_daemon.daemon.session import SimSession
from btheta_daemon.evaluation.bench import DEFAULT_RADIUS, default_start
from btheta_daemon.log_setup import configure_logging
from btheta_daemon.sim.errors import MapError
from btheta_daemon.sim.executor import run_ideal
from btheta_daemon.sim.judge import judge
from btheta_daemon.sim.world import load_map

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_MAPS = [*(f"paper-300-0{k}" for k in range(1, 5)), "paper-400-01", "paper-400-02",
                "office", "two-rooms"]


def run(path: Path, cap: float, frontiers: bool) -> tuple[float, float, int]:
    """Coverage, path length (diameters) and frontiers explored of one run."""
    world = load_map(path)
    start = default_start(world, DEFAULT_RADIUS, 0)
    params = dataclasses.replace(PlannerParams(diameter=2 * DEFAULT_RADIUS),
                                 max_boundary_diameters=cap, frontiers=frontiers)
    result = run_ideal(world, start, params, seed=0)
    report = judge(world, np.asarray(result.trajectory), (start.x, start.y), DEFAULT_RADIUS)
    return report.coverage, report.path_length_d, result.stats.frontier_visits


def run_daemon(path: Path, cap: float) -> tuple[float, float, int, str]:
    """Coverage, path length (diameters), frontiers explored and the end reason of one
    daemon run on the simulated Create."""
    config = Config.model_validate({"planner": {"max_boundary_diameters": cap}})
    outcome = asyncio.run(SimSession(config, load_map(path), map_path=path).run())
    stats = outcome.result.stats
    explored = stats.frontier_visits if stats is not None else 0
    return (outcome.report.coverage, outcome.report.path_length_d, explored,
            outcome.result.reason)


def daemon_rows(maps: list[Path], cap: float) -> int:
    # Every capped run warns that follows gave up: that is the point here.
    configure_logging("error", sys.stderr)
    print("map | cov % | length d | explored | ended")
    worst = 1.0
    for path in maps:
        try:
            cov, length, explored, reason = run_daemon(path, cap)
        except MapError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        worst = min(worst, cov)
        print(f"{path.stem} | {100 * cov:.2f} | {length:.1f} | {explored} | {reason}",
              flush=True)
    print(f"lowest coverage: {100 * worst:.2f} %")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("maps", nargs="*", type=Path)
    parser.add_argument("--cap", type=float, default=10.0,
                        help="diameters after which a boundary follow gives up")
    parser.add_argument("--daemon", action="store_true",
                        help="clean with the daemon and a simulated Create instead")
    args = parser.parse_args(argv)
    maps = args.maps or [ROOT / "maps" / f"{name}.yaml" for name in DEFAULT_MAPS]
    print(f"follows capped at {args.cap:g} d")
    if args.daemon:
        return daemon_rows(maps, args.cap)
    print("map | frontiers on: cov % | length d | explored | frontiers off: cov % | length d")
    worst = {True: 1.0, False: 1.0}
    for path in maps:
        try:
            on = run(path, args.cap, True)
            off = run(path, args.cap, False)
        except MapError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        worst = {True: min(worst[True], on[0]), False: min(worst[False], off[0])}
        print(f"{path.stem} | {100 * on[0]:.2f} | {on[1]:.1f} | {on[2]} | "
              f"{100 * off[0]:.2f} | {off[1]:.1f}", flush=True)
    print(f"lowest coverage: {100 * worst[True]:.2f} % with frontiers, "
          f"{100 * worst[False]:.2f} % without")
    return 0


if __name__ == "__main__":
    sys.exit(main())
