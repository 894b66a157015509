"""CLI commands `btheta run` (the daemon, what systemd starts) and `btheta sim` (one simulated run).

`btheta run` listens on the control socket and waits for `btheta start`; after a run it
leaves the robot in Passive and waits for the next start. `--now` starts a run at once and
exits when it ends (exit status 0 if the coverage finished). `btheta sim` runs the daemon
against a simulated robot on a map, shows progress, and judges the true trajectory.
"""

from __future__ import annotations

import asyncio
import math
import signal
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

import btheta_daemon
from btheta_daemon.config import load_config
from btheta_daemon.daemon.notify import Notifier
from btheta_daemon.daemon.outcome import fault_mode
from btheta_daemon.daemon.service import Service
from btheta_daemon.daemon.session import SimOutcome, SimSession, progress
from btheta_daemon.daemon.sim_restart import RestartingSimSession
from btheta_daemon.errors import ConfigError
from btheta_daemon.log_setup import configure_logging
from btheta_daemon.pose import Pose
from btheta_daemon.sim.faults import FaultConfig, parse_faults
from btheta_daemon.sim.world import load_map
from btheta_daemon.tasks import cancel_and_reap
from btheta_daemon.transport.serial import SerialTransport

DEFAULT_MAP = Path("maps/room.yaml")
DEFAULT_RUNS = Path("runs")
# How often the progress bar is refreshed, wall seconds.
PROGRESS_EVERY = 0.2

ConfigOption = Annotated[Path | None, typer.Option("--config", help="config.toml to use")]


def run(config: ConfigOption = None,
        now: Annotated[bool, typer.Option("--now", help="start a run at once, exit after it")
                       ] = False) -> None:
    """The daemon in the foreground: waits for `btheta start` on the control socket."""
    cfg = load_config(config)
    configure_logging(cfg.log.level)

    def transport() -> SerialTransport:
        return SerialTransport(cfg.robot.port, cfg.robot.effective_baud)

    service = Service(cfg, transport, notifier=Notifier.from_env(), start_now=now)
    raise typer.Exit(asyncio.run(service.serve()))


def find_map(path: Path | None) -> Path:
    """The map given, or the bundled room: ./maps/room.yaml, else the package's copy."""
    if path is not None:
        return path
    package = Path(btheta_daemon.__file__).resolve().parent
    for candidate in (DEFAULT_MAP, package / "data" / "maps" / "room.yaml",
                      package.parent / "maps" / "room.yaml"):
        if candidate.is_file():
            return candidate
    raise ConfigError("no map given and maps/room.yaml not found; pass --map PATH")


def parse_start(text: str) -> Pose:
    """'x,y' or 'x,y,theta' (metres, radians) as a Pose; ConfigError when malformed."""
    try:
        parts = [float(p) for p in text.split(",")]
    except ValueError as exc:
        raise ConfigError(f"--start {text!r}: expected x,y[,theta] in metres, radians") from exc
    if len(parts) not in (2, 3) or not all(math.isfinite(p) for p in parts):
        raise ConfigError(f"--start {text!r}: expected x,y[,theta] in metres, radians")
    return Pose(*parts)


def parse_speed(text: str) -> float | None:
    """'max' = lockstep (as fast as the machine goes); N = N times real time."""
    if text == "max":
        return None
    try:
        speed = float(text)
    except ValueError as exc:
        raise ConfigError(f"--speed {text!r}: expected 'max' or a factor such as 1 or 20"
                          ) from exc
    if not (math.isfinite(speed) and speed > 0):
        raise ConfigError(f"--speed {text!r}: the factor must be positive")
    return speed


def sim(
    map_path: Annotated[Path | None, typer.Option("--map", help="map YAML (default: the room)")
                        ] = None,
    start: Annotated[str | None, typer.Option(help="start pose x,y[,theta] (m, rad)")] = None,
    speed: Annotated[str, typer.Option(help="'max' (lockstep) or N times real time")
                     ] = "max",
    log: Annotated[Path | None, typer.Option("--log", help="MCAP log file (default ./runs/)")
                   ] = None,
    seed: Annotated[int, typer.Option(help="planner and simulator seed")] = 0,
    fault: Annotated[list[str] | None, typer.Option(
        help="fault NAME=VALUE, repeatable (stuck_wheel=left@T sets its time too): "
        + ", ".join(FaultConfig.model_fields))] = None,
    config: ConfigOption = None,
) -> None:
    """Clean a map with the daemon and a simulated Create; judge the true trajectory."""
    cfg = load_config(config)
    configure_logging("warning")
    map_file = find_map(map_path)
    world = load_map(map_file)
    pose = parse_start(start) if start is not None else None
    faults = parse_faults(fault or [])
    pace = parse_speed(speed)
    log_dir = DEFAULT_RUNS if log is None else log.parent
    run_id = None if log is None else log.stem
    session: SimSession | RestartingSimSession
    if faults.kill_at is not None:
        if pace is not None:
            raise ConfigError("--fault kill_at needs --speed max (lockstep)")
        session = RestartingSimSession(cfg, world, start=pose, faults=faults, seed=seed,
                                       log_dir=log_dir, state_dir=log_dir / "state",
                                       run_id=run_id, map_path=map_file)
    else:
        session = SimSession(cfg, world, start=pose, speed=pace, faults=faults, seed=seed,
                             log_dir=log_dir, run_id=run_id, map_path=map_file)
    outcome = asyncio.run(_run_with_progress(session))
    Console().print(summary_table(session, outcome))
    raise typer.Exit(0 if outcome.result.finished else 1)


async def _run_with_progress(session: SimSession | RestartingSimSession) -> SimOutcome:
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, session.daemon.request_stop, sig.name)
    columns = (TextColumn("[bold]{task.description}"), BarColumn(),
               TextColumn("{task.percentage:>5.1f} % of M  {task.fields[sim]}"),
               TimeElapsedColumn())
    with Progress(*columns, transient=True) as bar:
        task = bar.add_task(session.world.name, total=100.0, sim="")
        updater = asyncio.create_task(_update(bar, task, session), name="btheta-sim-progress")
        try:
            return await session.run()
        finally:
            await cancel_and_reap(updater, "run over")
            for sig in (signal.SIGTERM, signal.SIGINT):
                loop.remove_signal_handler(sig)


async def _update(bar: Progress, task: object,
                  session: SimSession | RestartingSimSession) -> None:
    world = session.world
    while True:
        bar.update(task, completed=100.0 * progress(session.daemon, world),  # type: ignore[arg-type]
                   sim=f"sim {session.robot.time:,.0f} s")
        await asyncio.sleep(PROGRESS_EVERY)


def summary_table(session: SimSession | RestartingSimSession, outcome: SimOutcome) -> Table:
    """The run's figures: coverage from the judge on the TRUE trajectory, and the costs."""
    result, report = outcome.result, outcome.report
    table = Table(title=f"btheta sim: {session.world.name}", show_header=False)
    table.add_column("figure", style="bold")
    table.add_column("value")
    stats = result.stats
    rows = [
        ("ended", result.reason),
        ("status", fault_mode(result.reason) or ("complete" if result.finished else "stopped")),
        ("coverage (true path)", f"{100 * report.coverage:.2f} %"),
        ("coverage, 2 cm allowance", f"{100 * report.coverage_allowance:.2f} %"),
        ("accessible area", f"{report.accessible_m2:.2f} m²"),
        ("path length", f"{report.path_length_m:.1f} m ({report.path_length_d:.0f} d)"),
        ("worst penetration", f"{1000 * report.max_penetration_m:.2f} mm"),
        ("duration (sim)", _hms(result.duration)),
        ("regions", str(stats.regions) if stats is not None else "-"),
        ("boundary follows", "-" if stats is None else (
            f"{stats.boundary_loops} closed, {stats.boundary_stops} stopped on a known "
            f"boundary, {stats.boundary_aborts} gave up")),
        ("gap sweep", "-" if stats is None else (
            f"{stats.gap_visits} patch visits, {stats.frontier_visits} frontiers explored")),
        ("actions", str(result.actions)),
        ("planner time", f"{result.planner_time:.2f} s"),
        ("wall time", f"{outcome.wall_time:.1f} s"),
        ("stream frames", f"{result.stream.frames} ({result.stream.checksum_errors} bad "
                          f"checksums, {result.stream.bytes_dropped} bytes dropped)"),
        ("log", ", ".join(str(p) for p in outcome.log_paths) or "-"),
    ]
    for name, value in rows:
        table.add_row(name, value)
    return table


def _hms(seconds: float) -> str:
    s = round(seconds)
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


def register(app: typer.Typer) -> None:
    """Add `run` and `sim` to the app."""
    app.command("run")(run)
    app.command("sim")(sim)
