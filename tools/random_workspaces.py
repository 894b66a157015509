"""Random closed workspaces through the ideal executor: the property test's rooms, many more.

    .venv/bin/python tools/random_workspaces.py [--seed 21] [--examples 150]

Draws rooms with the strategy of tests/coverage/test_planner.py (not derandomized: the seed
picks the draws), runs B-Theta* on each and prints the worst strict and 2 cm coverages,
plus every room below 99 %, unfinished or entered, with the arguments that rebuild it (for
an @example). The test itself draws six rooms; this is the search that finds new ones.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import tests.coverage.test_planner as planner_test
from btheta_daemon.pose import Pose
from btheta_daemon.sim.executor import run_ideal
from btheta_daemon.sim.geometry import Clearance
from btheta_daemon.sim.judge import judge
from btheta_daemon.sim.world import WorldMap
from tests.coverage.worlds import RADIUS, room

LOW = 0.99


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=21, help="hypothesis seed")
    parser.add_argument("--examples", type=int, default=150, help="rooms to draw")
    args = parser.parse_args()
    built: dict[int, tuple[Any, ...]] = {}

    def recording_room(*a: Any) -> WorldMap:
        world = room(*a)
        built[id(world)] = a
        return world

    # The strategy builds its rooms through this name.
    setattr(planner_test, "room", recording_room)  # noqa: B010
    results: list[tuple[float, float]] = []

    @seed(args.seed)
    @settings(max_examples=args.examples, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(planner_test.workspaces(), st.integers(0, 2**16))
    def draw(case: tuple[WorldMap, Pose], planner_seed: int) -> None:
        world, start = case
        if not Clearance(world).is_valid(start.x, start.y, RADIUS):
            return
        run = run_ideal(world, start, planner_test.PARAMS, seed=planner_seed,
                        max_actions=40_000)
        report = judge(world, run.trajectory, (start.x, start.y), RADIUS)
        results.append((report.coverage, report.coverage_allowance))
        if report.coverage < LOW or not run.finished or report.max_penetration_m > 1e-9:
            print(f"low: {report.coverage:.4%} strict, {report.coverage_allowance:.4%} 2 cm, "
                  f"finished {run.finished}, penetration {report.max_penetration_m:.2e} m: "
                  f"room{built.get(id(world))}, start ({start.x}, {start.y}), "
                  f"seed {planner_seed}", flush=True)

    draw()
    if not results:
        print("no room drawn")
        return 1
    strict = min(r[0] for r in results)
    allowance = min(r[1] for r in results)
    print(f"{len(results)} rooms: worst {strict:.3%} strict, {allowance:.3%} with 2 cm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
