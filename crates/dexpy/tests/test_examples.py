"""The scripts of examples/ run (with short limits) and write their pictures."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO
from test_viz import assert_picture

pytest.importorskip("matplotlib")
EXAMPLES = REPO / "examples"


def run(script: str, *args: str, cwd: Path, timeout: float = 240) -> str:
    out = subprocess.run([sys.executable, str(EXAMPLES / script), *args], cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_solve_pencil(tmp_path: Path) -> None:
    # The pencil takes tens of seconds; with 8 s it may or may not solve: both paths draw.
    stdout = run("solve_pencil.py", "--time-limit", "8", "--frames", "8", "--out-dir", "o", cwd=tmp_path)
    out = tmp_path / "o"
    if "solved in" in stdout:
        assert_picture(out / "pencil_keyframes.png")
        assert (out / "pencil.gif").stat().st_size > 10_000 and (out / "pencil.json").stat().st_size > 1000
    else:
        assert "no solution within 8 s" in stdout
        assert_picture(out / "pencil_endpoints.png", min_ink=0.02)


def test_alpha_sweep(tmp_path: Path) -> None:
    stdout = run("alpha_sweep.py", "--alphas", "0.5,0.9", "--runs", "1", "--time-limit", "30", "--out-dir", "o", cwd=tmp_path)
    assert "alpha 0.50: 1/1 solved" in stdout and "alpha 0.90: 1/1 solved" in stdout
    with open(tmp_path / "o" / "alpha_sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(r["alpha"], r["seed"], r["solved"]) for r in rows] == [("0.5", "0", "True"), ("0.9", "0", "True")]
    assert_picture(tmp_path / "o" / "alpha_sweep.png", min_ink=0.02)
    assert_picture(tmp_path / "o" / "alpha_times.png", min_ink=0.02)


def test_grasp_quality(tmp_path: Path) -> None:
    stdout = run("grasp_quality.py", "--grasps", "6", "--out-dir", "o", cwd=tmp_path)
    assert "three at 120 degrees   force closure True" in stdout
    assert "three on one side      force closure False epsilon 0.0000" in stdout
    assert "6 grasps at the start pose" in stdout
    assert_picture(tmp_path / "o" / "sphere_grasps.png")
