"""CLI command `btheta bench`: B-Theta*, BA* and BCD on maps, judged, tabulated, drawn."""

from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from btheta_daemon.commands.simulator import parse_start
from btheta_daemon.evaluation.bench import (
    DEFAULT_MAX_ACTIONS,
    DEFAULT_RADIUS,
    PLANNERS,
    PlannerName,
    Run,
    RunResult,
    default_start,
    run_planner,
    summarise,
)
from btheta_daemon.evaluation.draw import draw_run
from btheta_daemon.evaluation.tables import percent, results_table, summary_table
from btheta_daemon.pose import Pose
from btheta_daemon.sim.geometry import Clearance
from btheta_daemon.sim.judge import accessible_mask
from btheta_daemon.sim.world import WorldMap, load_map

DEFAULT_MAP_DIR = Path("maps")
PIPED_WIDTH = 160


def _planners(choice: str) -> tuple[PlannerName, ...]:
    if choice == "all":
        return PLANNERS
    for name in PLANNERS:
        if choice == name:
            return (name,)
    raise typer.BadParameter(f"planner must be one of {', '.join(PLANNERS)} or all, "
                             f"got {choice!r}")


def _maps(paths: Sequence[Path] | None) -> list[Path]:
    if paths:
        return list(paths)
    found = sorted(DEFAULT_MAP_DIR.glob("*.yaml"))
    if not found:
        raise typer.BadParameter(f"no MAP.yaml given and none in {DEFAULT_MAP_DIR}/ here")
    return found


def _one_line(r: RunResult) -> str:
    cut = "" if r.finished else " (cut)"
    return (f"{r.map} {r.planner}{cut}: coverage {percent(r.coverage)} %, "
            f"{r.path_length_d:.1f} d, {r.regions} regions, cpu {r.cpu_s:.2f} s")


def write_trajectory(run: Run, directory: Path) -> Path:
    """<map>-<planner>.csv: one `x,y` line per pose, metres, map frame."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{run.result.map}-{run.result.planner}.csv"
    path.write_text("".join(f"{x:.6f},{y:.6f}\n" for x, y in run.trace.points))
    return path


def write_png(world: WorldMap, run: Run, directory: Path) -> Path:
    """<map>-<planner>.png: the run drawn like the paper's figures."""
    directory.mkdir(parents=True, exist_ok=True)
    r = run.result
    title = (f"{r.map}  {r.planner}: coverage {percent(r.coverage)} %, "
             f"{r.path_length_d:.1f} d, {r.regions} regions")
    image = draw_run(world, run.trace, run.masks, starts=run.starts, ends=run.ends,
                     title=title)
    path = directory / f"{r.map}-{r.planner}.png"
    image.save(path)
    return path


def bench(
    maps: Annotated[list[Path] | None, typer.Argument(
        help="map YAML files (default: every maps/*.yaml here)")] = None,
    planner: Annotated[str, typer.Option(help="btheta, ba, bcd or all")] = "all",
    json_file: Annotated[Path | None, typer.Option("--json", help="write results here")
                         ] = None,
    trajectories: Annotated[Path | None, typer.Option(
        help="write <map>-<planner>.csv (x,y per pose) into this directory")] = None,
    png: Annotated[Path | None, typer.Option(help="draw each run into this directory")
                   ] = None,
    start: Annotated[str | None, typer.Option(
        help="x,y[,theta] start in the map frame (default: the map's start key)")] = None,
    seed: Annotated[int, typer.Option(help="planner seed (and random start)")] = 0,
    compare: Annotated[bool, typer.Option(
        help="count the k single-goal searches too (a second, untimed B-Theta* pass)")
                       ] = True,
    max_actions: Annotated[int, typer.Option(
        help="cut an online run after this many planner actions")] = DEFAULT_MAX_ACTIONS,
    repeat: Annotated[int, typer.Option(
        min=1, help="run each planner this many times: CPU is the least, the paths must "
                    "agree")] = 1,
) -> None:
    """Run the planners on maps against the ideal executor and judge their coverage."""
    chosen = _planners(planner)
    paths = _maps(maps)
    override = parse_start(start) if start is not None else None
    # Piped output (a file, CI) has no width; the 16-column table needs about 150.
    console = Console() if sys.stdout.isatty() else Console(width=PIPED_WIDTH)
    runs: list[RunResult] = []
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn())
    with Progress(*columns, console=console, transient=True) as progress:
        task = progress.add_task("bench", total=len(paths) * len(chosen))
        for path in paths:
            world = load_map(path)
            pose: Pose = override or default_start(world, DEFAULT_RADIUS, seed)
            clearance = Clearance(world)
            accessible = accessible_mask(world, (pose.x, pose.y), DEFAULT_RADIUS)
            for name in chosen:
                progress.update(task, description=f"{world.name} / {name}")
                run = run_planner(world, name, pose, seed=seed, compare=compare,
                                  max_actions=max_actions, clearance=clearance,
                                  accessible=accessible, repeat=repeat)
                runs.append(run.result)
                progress.console.print(_one_line(run.result))
                if trajectories is not None:
                    write_trajectory(run, trajectories)
                if png is not None:
                    write_png(world, run, png)
                progress.advance(task)
    console.print(results_table(runs))
    summaries = summarise(runs)
    console.print(summary_table(summaries))
    if json_file is not None:
        json_file.write_text(json.dumps({
            "runs": [r.to_json() for r in runs],
            "medians": [dataclasses.asdict(s) for s in summaries]}, indent=2))


def register(app: typer.Typer) -> None:
    """Add this module's commands to the app."""
    app.command("bench")(bench)
