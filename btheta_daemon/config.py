"""The daemon's configuration: pydantic models for config.toml and a loader that explains errors."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError
from pydantic_core import ErrorDetails

from btheta_daemon.errors import ConfigError

# Default baud rates of the two robots (Create 2 OI spec p. 4; Create 1 OI manual p. 4).
DEFAULT_BAUD = {"create2": 115200, "create1": 57600}
# Baud rates the OI Baud command (129) can select (spec p. 9).
ALLOWED_BAUDS = (300, 600, 1200, 2400, 4800, 9600, 14400, 19200, 28800, 38400, 57600, 115200)


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class RobotConfig(_Section):
    model: Literal["create2", "create1"] = "create2"
    port: str = "/dev/irobot"
    baud: int = Field(default=0, ge=0)
    diameter: float = Field(default=0.34, gt=0.1, le=1.0)

    @property
    def effective_baud(self) -> int:
        return self.baud or DEFAULT_BAUD[self.model]


class DriveConfig(_Section):
    # 0.5 m/s is the OI's velocity limit (spec p. 13).
    speed: float = Field(default=0.2, gt=0.0, le=0.5)
    boundary_speed: float = Field(default=0.1, gt=0.0, le=0.5)
    turn_speed: float = Field(default=0.1, gt=0.0, le=0.5)
    backoff: float = Field(default=0.01, ge=0.0, le=0.2)


class PlannerConfig(_Section):
    seed: int = Field(default=0, ge=0)
    algorithm: Literal["btheta", "ba"] = "btheta"
    boundary_turn_step: float = Field(default=5.0, gt=0.0, le=90.0)
    max_boundary_diameters: float = Field(default=20_000.0, gt=0.0)
    max_duration: float = Field(default=0.0, ge=0.0)


class PathsConfig(_Section):
    log_dir: Path = Path("/var/log/btheta")
    state_dir: Path = Path("/var/lib/btheta")
    socket: Path = Path("/run/btheta/control.sock")


class LogConfig(_Section):
    rotate_mb: float = Field(default=64.0, gt=0.0)
    flush_interval: float = Field(default=1.0, gt=0.0, le=60.0)
    level: Literal["debug", "info", "warning", "error"] = "info"


class Config(_Section):
    robot: RobotConfig = RobotConfig()
    drive: DriveConfig = DriveConfig()
    planner: PlannerConfig = PlannerConfig()
    paths: PathsConfig = PathsConfig()
    log: LogConfig = LogConfig()


def _describe(error: ErrorDetails, source: str) -> str:
    key = ".".join(str(part) for part in error["loc"])
    if error["type"] == "extra_forbidden":
        return f"{source}: unknown key '{key}'"
    message = error["msg"]
    if message.startswith("Input should be "):
        message = "must be " + message.removeprefix("Input should be ")
    return f"{source}: {key} = {error.get('input')!r}: {message}"


def parse_config(data: dict[str, Any], source: str = "config") -> Config:
    """Validate a parsed TOML table; the first problem becomes one ConfigError line."""
    try:
        config = Config.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise ConfigError(_describe(errors[0], source) + more) from exc
    if config.robot.baud and config.robot.baud not in ALLOWED_BAUDS:
        allowed = ", ".join(str(b) for b in ALLOWED_BAUDS)
        raise ConfigError(f"{source}: robot.baud = {config.robot.baud}: "
                          f"must be 0 (the model's default) or one of {allowed}")
    return config


def load_config(path: Path | None) -> Config:
    """Read a config file; None gives the defaults."""
    if path is None:
        return Config()
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read config file: {exc.strerror}") from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: config file is not UTF-8 text") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from exc
    return parse_config(data, str(path))


def render_config(config: Config) -> str:
    """The effective configuration as TOML, every key shown."""
    lines: list[str] = []
    for section, model in config:
        lines.append(f"[{section}]")
        for key, value in model:
            lines.append(f"{key} = {_toml_value(value)}")
        lines.append("")
    return "\n".join(lines)


def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    return '"' + str(value).replace("\\", "\\\\").replace('"', '\\"') + '"'
