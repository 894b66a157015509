"""Markdown tables of the paper's evaluation from `btheta bench --json` files: per map, the
three planners side by side, and B-Theta*'s path split with its CPU time and Theta*'s
expansions. docs/evaluation.md holds its output.

    .venv/bin/python tools/evaluation_report.py BENCH.json [BENCH.json ...]

Runs of one map and planner in a later file replace those of an earlier one, so the
planners may come from separate bench runs (`--planner btheta`, `ba`, `bcd`).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections.abc import Sequence
from pathlib import Path

from btheta_daemon.evaluation.bench import RunResult, summarise
from btheta_daemon.evaluation.tables import percent

PLANNER_NAMES = {"btheta": "B-Theta*", "ba": "BA*", "bcd": "BCD"}


class ReportError(Exception):
    """A bench JSON file that cannot be read as one."""


def load_runs(paths: Sequence[Path]) -> dict[tuple[str, str], RunResult]:
    """(map, planner) -> run, the last file winning."""
    runs: dict[tuple[str, str], RunResult] = {}
    for path in paths:
        try:
            data = json.loads(path.read_text())
            for run in map(RunResult.from_json, data["runs"]):
                runs[(run.map, run.planner)] = run
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ReportError(f"{path}: not a `btheta bench --json` file ({exc})") from exc
    return runs


def _row(cells: Sequence[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def comparison(runs: dict[tuple[str, str], RunResult]) -> list[str]:
    """Coverage, length, regions and efficiency per map for every planner present."""
    summaries = summarise(list(runs.values()))
    planners = [summary.planner for summary in summaries]
    maps = sorted({k[0] for k in runs})
    head = ["map"] + [f"{PLANNER_NAMES[p]} {c}" for p in planners
                      for c in ("cov %", "length d", "regions", "effic.")]
    lines = [_row(head), _row(["---"] + ["---:"] * (len(head) - 1))]
    for name in maps:
        cells = [name]
        for p in planners:
            run = runs.get((name, p))
            cells += (["-"] * 4 if run is None else [
                percent(run.coverage), f"{run.path_length_d:.1f}", str(run.regions),
                f"{run.efficiency:.3f}"])
        lines.append(_row(cells))
    cells = ["median"]
    for summary in summaries:
        regions = statistics.median(
            run.regions for (_, planner), run in runs.items() if planner == summary.planner)
        cells += [percent(summary.coverage), f"{summary.path_length_d:.1f}", f"{regions:g}",
                  f"{summary.efficiency:.3f}"]
    lines.append(_row(cells))
    return lines


def btheta_detail(runs: dict[tuple[str, str], RunResult]) -> list[str]:
    """B-Theta*'s path by kind, planner CPU, and multi-goal against k single-goal expansions."""
    head = ["map", "boustrophedon d", "boundary d", "backtracking d", "cpu s",
            "expansions", "k single-goal", "ratio"]
    lines = [_row(head), _row(["---"] + ["---:"] * (len(head) - 1))]
    for (name, planner), run in sorted(runs.items()):
        if planner != "btheta":
            continue
        ratio = run.expansions_ratio
        lines.append(_row([
            name, f"{run.boustrophedon_d:.1f}", f"{run.boundary_d:.1f}",
            f"{run.backtracking_d:.1f}", f"{run.cpu_s:.2f}", str(run.expansions),
            str(run.single_goal_expansions or "-"), "-" if ratio is None else f"{ratio:.3f}"]))
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", type=Path, nargs="+", help="btheta bench --json output")
    args = parser.parse_args(argv)
    try:
        runs = load_runs(args.files)
    except ReportError as exc:
        print(f"evaluation_report: {exc}", file=sys.stderr)
        return 1
    if not runs:
        print("evaluation_report: the files hold no runs", file=sys.stderr)
        return 1
    print("\n".join(comparison(runs)))
    if any(planner == "btheta" for _, planner in runs):
        print()
        print("\n".join(btheta_detail(runs)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
