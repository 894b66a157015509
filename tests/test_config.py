"""The config loader: defaults, the shipped config.toml, and one clear line per error."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from btheta_daemon.config import Config, load_config, parse_config, render_config
from btheta_daemon.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def test_shipped_config_equals_defaults() -> None:
    assert load_config(ROOT / "config.toml") == Config()


def test_none_gives_defaults() -> None:
    config = load_config(None)
    assert config.robot.model == "create2"
    assert config.robot.effective_baud == 115200


def test_create1_default_baud() -> None:
    assert parse_config({"robot": {"model": "create1"}}).robot.effective_baud == 57600


def test_render_round_trips(tmp_path: Path) -> None:
    config = parse_config({"robot": {"model": "create1", "baud": 19200}, "planner": {"seed": 7}})
    path = tmp_path / "c.toml"
    path.write_text(render_config(config))
    assert load_config(path) == config


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        ({"robot": {"modle": "create2"}}, "unknown key 'robot.modle'"),
        ({"robots": {}}, "unknown key 'robots'"),
        ({"robot": {"model": "create3"}}, "robot.model = 'create3'"),
        ({"robot": {"baud": 12345}}, "robot.baud = 12345"),
        ({"robot": {"baud": -1}}, "robot.baud = -1"),
        ({"robot": {"diameter": "wide"}}, "robot.diameter = 'wide'"),
        ({"drive": {"speed": 0.9}}, "drive.speed = 0.9"),
        ({"drive": {"speed": 0}}, "drive.speed = 0"),
        ({"planner": {"algorithm": "dijkstra"}}, "planner.algorithm = 'dijkstra'"),
        ({"planner": {"seed": -3}}, "planner.seed = -3"),
        ({"planner": {"boundary_turn_step": 120}}, "planner.boundary_turn_step = 120"),
        ({"planner": {"max_boundary_diameters": 0}}, "planner.max_boundary_diameters = 0"),
        ({"log": {"level": "loud"}}, "log.level = 'loud'"),
        ({"log": {"rotate_mb": 0}}, "log.rotate_mb = 0"),
        ({"paths": {"socket": 5}}, "paths.socket = 5"),
    ],
)
def test_each_bad_value_is_one_line_naming_key_and_value(
    data: dict[str, object], expected: str
) -> None:
    with pytest.raises(ConfigError) as info:
        parse_config(data, "cfg.toml")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("cfg.toml: ")
    assert expected in message


def test_bad_value_says_what_is_allowed() -> None:
    with pytest.raises(ConfigError, match="create2"):
        parse_config({"robot": {"model": "create3"}})
    with pytest.raises(ConfigError, match="115200"):
        parse_config({"robot": {"baud": 12345}})


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read config file"):
        load_config(tmp_path / "absent.toml")


def test_not_toml(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[robot\nmodel = ")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(path)


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "bin.toml"
    path.write_bytes(b"\xff\xfe\x00model")
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_config(path)


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=200))
def test_any_text_gives_config_or_config_error(text: str) -> None:
    import tomllib

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return
    try:
        parse_config(data)
    except ConfigError as exc:
        assert "\n" not in str(exc)


def _btheta(*args: str) -> subprocess.CompletedProcess[str]:
    code = "from btheta_daemon.cli import main; main()"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          timeout=60, check=False)


def test_cli_config_check_prints_effective_config() -> None:
    result = _btheta("config", "check", str(ROOT / "config.toml"))
    assert result.returncode == 0, result.stderr
    assert 'model = "create2"' in result.stdout


def test_cli_config_error_exits_78_with_one_line(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text('[robot]\nmodel = "roomba"\n')
    result = _btheta("config", "check", str(path))
    assert result.returncode == 78
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "robot.model = 'roomba'" in lines[0]
    assert "Traceback" not in result.stderr
