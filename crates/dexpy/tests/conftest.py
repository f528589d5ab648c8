"""Shared fixtures: the repository's scenes and one sphere solve (seed 0) for the session."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

import dexcore

REPO = Path(__file__).resolve().parents[3]
SCENES = REPO / "scenes"


def dex_binary() -> Path | None:
    """The `dex` program built by `cargo test --release` (or `cargo build`), if any."""
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("release", "debug"):
        p = target / profile / "dex"
        if p.is_file():
            return p
    found = shutil.which("dex")
    return Path(found) if found else None


@pytest.fixture(scope="session")
def sphere_scene() -> dexcore.Scene:
    return dexcore.Scene.load(SCENES / "sphere.toml")


@pytest.fixture(scope="session")
def ring5_scene() -> dexcore.Scene:
    """Five fingers, grasps by four: the general method (thesis 3.4), about a second a solve."""
    return dexcore.Scene.load(REPO / "tests" / "fixtures" / "ring5_sphere.toml")


@pytest.fixture(scope="session")
def pencil_scene() -> dexcore.Scene:
    return dexcore.Scene.load(SCENES / "pencil.toml")


@pytest.fixture(scope="session")
def sphere_solution(sphere_scene: dexcore.Scene) -> dexcore.Solution:
    solution = dexcore.Planner(sphere_scene, seed=0).solve(time_limit=60)
    assert solution.solved, solution.stats
    return solution


@pytest.fixture(scope="session")
def sphere_file(sphere_solution: dexcore.Solution, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("traj") / "sphere.json"
    sphere_solution.to_json(path)
    return path
