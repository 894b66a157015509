"""tools/evaluation_report.py: bench JSON files into the evaluation's markdown tables."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType

import pytest

from btheta_daemon.evaluation.bench import RunResult

TOOL = Path(__file__).resolve().parents[2] / "tools" / "evaluation_report.py"


def _tool() -> ModuleType:
    spec = importlib.util.spec_from_file_location("evaluation_report", TOOL)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _run(name: str, planner: str, coverage: float, length: float) -> dict[str, object]:
    """What `btheta bench --json` writes for one run."""
    return RunResult(
        map=name, planner=planner, start=(0.5, 0.5, 0.0),  # type: ignore[arg-type]
        coverage=coverage, coverage_allowance=coverage, accessible_area_m2=10.0,
        path_length_d=length, boustrophedon_d=length / 2, boundary_d=length / 4,
        backtracking_d=length / 4, regions=3, efficiency=100.0 / length,
        max_penetration_m=0.0, cpu_s=0.5, expansions=10, single_goal_expansions=40,
        actions=100, finished=True).to_json()


def _write(path: Path, runs: list[dict[str, object]]) -> Path:
    path.write_text(json.dumps({"runs": runs, "medians": []}))
    return path


def test_planners_from_separate_files_sit_side_by_side_and_a_later_run_wins(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    first = _write(tmp_path / "a.json", [_run("m1", "btheta", 0.99, 200.0),
                                         _run("m2", "btheta", 0.98, 400.0)])
    second = _write(tmp_path / "b.json", [_run("m1", "bcd", 0.95, 100.0),
                                          _run("m2", "btheta", 0.999, 300.0)])
    assert _tool().main([str(first), str(second)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("| map | B-Theta* cov % |") and "BCD cov %" in out[0]
    assert out[2] == "| m1 | 99.00 | 200.0 | 3 | 0.500 | 95.00 | 100.0 | 3 | 1.000 |"
    assert out[3] == "| m2 | 99.90 | 300.0 | 3 | 0.333 | - | - | - | - |"
    # Medians over the runs each planner has: B-Theta* of 200 and 300 d.
    assert out[4].startswith("| median | 99.45 | 250.0 | 3 |")
    assert "| m2 | 150.0 | 75.0 | 75.0 | 0.50 | 10 | 40 | 0.250 |" in out


def test_a_file_that_is_no_bench_output_is_one_line_on_stderr(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{\"rows\": []}")
    assert _tool().main([str(bad)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a `btheta bench --json` file" in err
