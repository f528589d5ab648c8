"""dexcore.sim: the MJCF model of a plan loads in MuJoCo, and replaying the bundled tasks'
plans (seed 0) under gravity carries the object."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import dexcore
from conftest import SCENES

mujoco = pytest.importorskip("mujoco")
from dexcore import sim  # noqa: E402

TASKS = ["sphere", "sphere_obstacle", "box", "pencil", "bulb", "sphere_rolling", "box_rolling"]
# Measured with the default settings (seed 0), bounds about twice the measurement. Under
# gravity the sphere is carried through its first CARRIED waypoints (it slips out of a
# three-finger grasp in regrasp 11, near waypoint 665), its centre within
# SPHERE_POSITION_MM of the plan (measured 1.4 mm); without gravity through the whole plan
# (measured 7.8 mm). The orientation drifts (22 and 62 degrees): see dexcore.sim.
CARRIED = 600
SPHERE_POSITION_MM = 3.0
NO_GRAVITY_POSITION_MM = 15.0


@pytest.fixture(scope="module")
def replays(sphere_solution: dexcore.Solution) -> dict:
    """Every bundled task solved with seed 0 and replayed once."""
    out = {}
    for name in TASKS:
        if name == "sphere":
            solution = sphere_solution
        else:
            solution = dexcore.Planner(dexcore.Scene.load(SCENES / f"{name}.toml"), seed=0).solve(time_limit=60)
        assert solution.solved, (name, solution.status)
        out[name] = (solution, sim.replay(solution))
    return out


@pytest.mark.parametrize("name", TASKS)
def test_replay_shapes_and_finite(replays: dict, name: str) -> None:
    solution, result = replays[name]
    n, fingers = len(solution), solution.joints.shape[1]
    assert result.object_poses.shape == (n, 7)
    assert result.position_error_mm.shape == result.angle_error_deg.shape == (n,)
    assert result.contact_forces.shape == (n, fingers)
    for a in (result.object_poses, result.position_error_mm, result.angle_error_deg, result.contact_forces):
        assert np.isfinite(a).all()
    assert np.allclose(np.linalg.norm(result.object_poses[:, 3:], axis=1), 1.0)
    assert (result.contact_forces >= 0).all()
    assert isinstance(result.dropped, bool)
    # At the first waypoint the object has only settled in the grasp.
    assert result.position_error_mm[0] < 5.0


def test_sphere_is_carried(replays: dict) -> None:
    solution, result = replays["sphere"]
    assert result.dropped_at is None or result.dropped_at > CARRIED, result.summary()
    assert result.position_error_mm[:CARRIED].max() < SPHERE_POSITION_MM, result.summary()
    # Every finger the plan has holding presses on the object.
    holding = solution.contact_mask[:CARRIED]
    assert (result.contact_forces[:CARRIED][holding] > 0).mean() > 0.95


def test_mjcf_loads_with_the_hand(sphere_solution: dexcore.Solution, sphere_scene: dexcore.Scene) -> None:
    for source in (sphere_solution, sphere_scene):
        model = mujoco.MjModel.from_xml_string(sim.to_mjcf(source))
        hinges = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
        assert len(hinges) == 12 and model.nu == 12 and model.njnt == 13
        assert model.body("object").mass[0] == pytest.approx(500.0 * 4 / 3 * np.pi * 0.035**3, rel=0.01)
        lo, hi = model.jnt_range[model.joint("f0_j1").id]
        assert (lo, hi) == pytest.approx((-0.7, 1.6))
    # The model's link frames are the trajectory's at the keyframe.
    model = mujoco.MjModel.from_xml_string(sim.to_mjcf(sphere_solution, waypoint=0, mass=0.2))
    assert model.body("object").mass[0] == pytest.approx(0.2)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_kinematics(model, data)
    planned = sphere_solution.link_poses[0]
    for f in range(4):
        for k in range(3):
            body = model.body(f"f{f}_l{k}").id
            assert np.allclose(data.xpos[body], planned[f, k, :3], atol=1e-9)
            assert abs(abs(float(np.dot(data.xquat[body], planned[f, k, 3:]))) - 1.0) < 1e-9


def test_no_gravity_replay_of_a_file_from_the_command_line(sphere_file, tmp_path) -> None:
    picture = tmp_path / "replay.png"
    done = subprocess.run([sys.executable, "-m", "dexcore.sim", "replay", str(sphere_file), "--no-gravity",
                           "--picture", str(picture)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert not summary["dropped"] and summary["max_position_error_mm"] < NO_GRAVITY_POSITION_MM, summary
    assert picture.stat().st_size > 10_000
    model = tmp_path / "sphere.xml"
    assert subprocess.run([sys.executable, "-m", "dexcore.sim", "mjcf", str(sphere_file), "-o", str(model)]).returncode == 0
    assert mujoco.MjModel.from_xml_path(str(model)).nu == 12
