"""The bench on a tiny map with the real planners, the ideal executor and the judge."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from rich.console import Console
from typer.testing import CliRunner

import btheta_daemon.evaluation.bench as bench_module
from btheta_daemon.cli import app
from btheta_daemon.evaluation.bench import (
    BenchError,
    Run,
    RunResult,
    default_start,
    run_planner,
    summarise,
)
from btheta_daemon.evaluation.tables import results_table, summary_table
from btheta_daemon.pose import Pose
from btheta_daemon.sim.world import WorldMap, load_map, save_map

START = Pose(0.3, 0.3, 0.0)


def tiny_world() -> WorldMap:
    """3 m x 2 m, walled, a 0.5 m square obstacle in the middle."""
    occ = np.zeros((40, 60), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    occ[15:25, 25:35] = True
    return WorldMap(occupied=occ, resolution=0.05, name="tiny", start=START)


@pytest.fixture(scope="module")
def runs() -> dict[str, Run]:
    world = tiny_world()
    return {name: run_planner(world, name, START, seed=0)
            for name in ("btheta", "ba", "bcd")}


def test_every_planner_covers_most_of_the_tiny_map(runs: dict[str, Run]) -> None:
    for name, run in runs.items():
        r = run.result
        assert r.map == "tiny" and r.planner == name and r.finished
        assert 0.85 < r.coverage <= r.coverage_allowance <= 1.0, name
        assert r.accessible_area_m2 == pytest.approx(runs["bcd"].result.accessible_area_m2)
        assert r.path_length_d == pytest.approx(r.boustrophedon_d + r.boundary_d
                                                + r.backtracking_d)
        assert r.max_penetration_m < 1e-6
        assert r.cpu_s >= 0.0 and r.regions >= 1
        assert run.trace.points[0] == pytest.approx((START.x, START.y))


def test_only_b_theta_follows_boundaries_and_it_covers_the_most(
        runs: dict[str, Run]) -> None:
    btheta, ba, bcd = (runs[n].result for n in ("btheta", "ba", "bcd"))
    assert btheta.boundary_d > 0.0
    assert ba.boundary_d == 0.0 and bcd.boundary_d == 0.0
    assert btheta.coverage > max(ba.coverage, bcd.coverage)
    # The square obstacle splits the box into four BCD cells.
    assert bcd.regions == 4 and bcd.expansions is None


def wall_world() -> WorldMap:
    """3 m x 2 m, walled, a wall across from the west side leaving a gap at the east: one
    boustrophedon cannot sweep both halves, so the planner must backtrack."""
    occ = np.zeros((40, 60), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    occ[19:21, :46] = True
    return WorldMap(occupied=occ, resolution=0.05, name="wall", start=START)


def test_multi_goal_expansions_are_compared_with_single_goal_searches(
        runs: dict[str, Run]) -> None:
    btheta = run_planner(wall_world(), "btheta", START).result
    assert btheta.regions >= 2 and btheta.backtracking_d > 0.0
    assert btheta.expansions and btheta.single_goal_expansions
    ratio = btheta.expansions_ratio
    assert ratio is not None and 0.0 < ratio <= 1.0
    assert runs["ba"].result.expansions_ratio is None


def test_results_serialise_to_json(runs: dict[str, Run]) -> None:
    result = runs["btheta"].result
    data = json.loads(json.dumps(result.to_json()))
    assert data["planner"] == "btheta" and data["map"] == "tiny"
    assert data["coverage"] == result.coverage and data["start"] == [0.3, 0.3, 0.0]
    assert data["expansions_ratio"] == result.expansions_ratio


def test_medians_per_planner(runs: dict[str, Run]) -> None:
    results: list[RunResult] = [r.result for r in runs.values()]
    summaries = summarise([*results, runs["bcd"].result])
    assert [s.planner for s in summaries] == ["btheta", "ba", "bcd"]
    bcd = summaries[2]
    assert bcd.runs == 2 and bcd.coverage == pytest.approx(runs["bcd"].result.coverage)
    assert bcd.expansions_ratio is None


def test_a_repeated_run_is_the_same_run_timed_at_its_quickest(runs: dict[str, Run]) -> None:
    once = runs["btheta"]
    twice = run_planner(tiny_world(), "btheta", START, seed=0, repeat=3)
    assert twice.trace == once.trace
    figures = {k: v for k, v in twice.result.to_json().items() if k != "cpu_s"}
    assert figures == {k: v for k, v in once.result.to_json().items() if k != "cpu_s"}
    assert twice.result.single_goal_expansions == once.result.single_goal_expansions


def test_a_planner_that_drives_another_path_when_repeated_is_refused(
        monkeypatch: pytest.MonkeyPatch) -> None:
    real = bench_module._offline
    calls = []

    def drifting(*args: object) -> object:
        raw = real(*args)  # type: ignore[arg-type]
        calls.append(raw)
        if len(calls) == 1:
            return raw
        points = ((raw.trace.points[0][0] + 1e-9, raw.trace.points[0][1]),
                  *raw.trace.points[1:])
        return dataclasses.replace(raw, trace=dataclasses.replace(raw.trace, points=points))

    monkeypatch.setattr(bench_module, "_offline", drifting)
    with pytest.raises(BenchError, match="bcd drove another path on run 2 of 2"):
        run_planner(tiny_world(), "bcd", START, repeat=2)
    with pytest.raises(BenchError, match="repeat must be at least 1"):
        run_planner(tiny_world(), "bcd", START, repeat=0)


def test_a_map_without_start_gets_a_valid_seeded_one() -> None:
    world = tiny_world().with_start(None)
    a, b = default_start(world, 0.17, 1), default_start(world, 0.17, 1)
    assert a == b
    run = run_planner(world, "bcd", a)
    assert run.result.coverage > 0.85


def test_bench_command_writes_json_csv_and_png(tmp_path: Path) -> None:
    map_path = tmp_path / "tiny.yaml"
    save_map(tiny_world(), map_path)
    out = tmp_path / "out"
    result = CliRunner().invoke(app, [
        "bench", str(map_path), "--planner", "bcd", "--json", str(tmp_path / "r.json"),
        "--trajectories", str(out), "--png", str(out), "--start", "0.3,0.3,0"])
    assert result.exit_code == 0, result.output
    assert "medians" in result.output and "bcd" in result.output
    data = json.loads((tmp_path / "r.json").read_text())
    assert [r["planner"] for r in data["runs"]] == ["bcd"]
    lines = (out / "tiny-bcd.csv").read_text().splitlines()
    x, y = (float(v) for v in lines[0].split(","))
    assert (x, y) == pytest.approx((0.3, 0.3)) and len(lines) > 10
    with Image.open(out / "tiny-bcd.png") as image:
        assert image.width == 60 * 20


def test_bench_command_refuses_an_unknown_planner(tmp_path: Path) -> None:
    map_path = tmp_path / "tiny.yaml"
    save_map(tiny_world(), map_path)
    result = CliRunner().invoke(app, ["bench", str(map_path), "--planner", "astar"])
    assert result.exit_code != 0
    assert "planner must be one of" in result.output


def test_tables_show_every_run_and_the_medians(runs: dict[str, Run]) -> None:
    results = [r.result for r in runs.values()]
    console = Console(record=True, width=220)
    console.print(results_table(results))
    console.print(summary_table(summarise(results)))
    text = console.export_text()
    for r in results:
        assert f"{100 * r.coverage:.2f}" in text
    assert "medians per planner" in text


def test_the_bundled_room_is_covered_though_a_way_home_bumps_both_ways_round() -> None:
    # On maps/room.yaml the gap sweep is left off M after a patch (neither its way home
    # nor recentre gets the robot back); it then gets home over swept floor (the way
    # with the most margin) instead of ending with patches left (99.91 % before).
    world = load_map(Path(__file__).resolve().parents[2] / "maps" / "room.yaml")
    assert world.start is not None
    run = run_planner(world, "btheta", world.start, compare=False)
    assert run.result.coverage >= 0.9995


def test_bench_command_refuses_a_repeat_under_one(tmp_path: Path) -> None:
    map_path = tmp_path / "tiny.yaml"
    save_map(tiny_world(), map_path)
    result = CliRunner().invoke(app, ["bench", str(map_path), "--planner", "bcd",
                                      "--repeat", "0"])
    assert result.exit_code == 2
    assert "--repeat" in result.output
