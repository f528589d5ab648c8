"""Solves through Python: arrays, determinism, round trips through the file format, verify,
errors, the GIL released, Ctrl-C, and the overhead over the planner's own time."""

from __future__ import annotations

import gzip
import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import dexcore
from conftest import REPO, SCENES

ARRAYS = ["object_poses", "joints", "contact_mask", "contact_points", "contact_normals", "link_poses",
          "segment_index", "moving_finger"]


def test_sphere_solution_arrays(sphere_solution: dexcore.Solution) -> None:
    s = sphere_solution
    assert s.solved and s.status == "solved" and s.seed == 0
    n = len(s)
    assert n > 100
    assert s.object_poses.shape == (n, 7) and s.object_poses.dtype == np.float64
    assert s.joints.shape == (n, 4, 3) and s.joints.dtype == np.float64
    assert s.contact_mask.shape == (n, 4) and s.contact_mask.dtype == np.bool_
    assert s.contact_points.shape == (n, 4, 3) and s.contact_points.dtype == np.float64
    assert s.link_poses.shape == (n, 4, 3, 7) and s.link_poses.dtype == np.float64
    assert s.segment_index.shape == (n,) and s.segment_index.dtype == np.int64
    # Unit quaternions; the motion goes from the start pose to the goal pose.
    assert np.allclose(np.linalg.norm(s.object_poses[:, 3:], axis=1), 1.0)
    assert np.allclose(s.object_poses[0], [0, 0, 0.09, 1, 0, 0, 0], atol=1e-9)
    assert abs(abs(s.object_poses[-1, 4]) - 1.0) < 1e-6
    # Free fingers have NaN contacts, holding ones finite; every waypoint holds >= 3 fingers.
    assert np.array_equal(np.isfinite(s.contact_points[..., 0]), s.contact_mask)
    assert s.contact_mask.sum(axis=1).min() >= 3
    # Segments: kinds, the waypoint ranges, and regrasps lift exactly their finger.
    kinds = s.segment_kinds
    stats = s.stats
    assert kinds.count("transfer") == stats["transfers"] and kinds.count("regrasp") == stats["regrasps"]
    segs = s.segments
    assert segs[0]["first"] == 0 and segs[-1]["last"] == n - 1 and len(segs) == len(kinds)
    for seg in segs:
        idx = s.segment_index[seg["first"]: seg["last"] + 1]
        assert np.all(idx == segs.index(seg))
        if seg["kind"] == "regrasp":
            f = seg["finger"]
            inner = s.contact_mask[seg["first"] + 1: seg["last"], f]
            assert not inner.any(), "the regrasping finger is off the object inside its segment"
            assert np.allclose(s.object_poses[seg["first"]], s.object_poses[seg["last"]])
            assert np.all(s.moving_finger[seg["first"]: seg["last"] + 1] == f)
    # Joints move by at most 0.02 rad between waypoints (rule 8).
    assert np.nanmax(np.abs(np.diff(s.joints, axis=0))) <= 0.02 + 1e-9


def test_stats_are_the_planners(sphere_solution: dexcore.Solution) -> None:
    st = sphere_solution.stats
    assert set(st["time_s"]) == {"explore", "merge", "decompose", "smooth", "object_path", "reduce", "optimize",
                               "total"}
    assert st["time_s"]["total"] >= st["time_s"]["explore"] > 0
    for key in ("nodes_generated", "graph_nodes", "components", "merge_attempts", "decomposition_failures"):
        assert isinstance(st[key], int)
    assert st["alpha"] == pytest.approx(0.9)
    assert st["generation"]["successes"] >= st["nodes_generated"]


def test_same_seed_same_solution(sphere_scene: dexcore.Scene, sphere_solution: dexcore.Solution) -> None:
    again = dexcore.Planner(sphere_scene, seed=0).solve()
    for name in ARRAYS:
        a, b = getattr(sphere_solution, name), getattr(again, name)
        assert a.dtype == b.dtype and a.shape == b.shape
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), name
    assert sphere_solution.segment_kinds == again.segment_kinds
    assert sphere_solution.stats["nodes_generated"] == again.stats["nodes_generated"]


def test_json_round_trip(sphere_solution: dexcore.Solution, sphere_file: Path, tmp_path: Path) -> None:
    data = json.loads(sphere_file.read_text())
    assert data["format"] == "dexcore-trajectory/1" and data["scene"] == "sphere" and data["seed"] == 0
    assert len(data["waypoints"]) == len(sphere_solution)
    t = dexcore.Trajectory.load(sphere_file)
    assert t.format == "dexcore-trajectory/1" and t.solved and len(t) == len(sphere_solution)
    for name in ARRAYS:
        a, b = getattr(sphere_solution, name), getattr(t, name)
        assert a.dtype == b.dtype and a.shape == b.shape, name
        if a.dtype.kind == "f":
            # JSON holds the shortest decimal of each float; serde_json's default parser can
            # read it back one unit in the last place off.
            assert np.allclose(a, b, rtol=1e-14, atol=1e-15, equal_nan=True), name
        else:
            assert np.array_equal(a, b), name
    assert t.segments == sphere_solution.segments
    a, b = dict(t.stats), dict(sphere_solution.stats)
    assert a.pop("time_s") == pytest.approx(b.pop("time_s"), rel=1e-14)
    assert a.pop("object_path_length") == pytest.approx(b.pop("object_path_length"), rel=1e-14)
    assert a == b
    assert t.object["vertices"].shape[1] == 3 and len(t.fingers) == 4 and len(t.fingers[0]["links"]) == 3
    # Trajectory.to_json and from_json keep the file (to the last place, see above);
    # reproducible files are byte-identical.
    t.to_json(tmp_path / "copy.json")
    copy = dexcore.Trajectory.load(tmp_path / "copy.json")
    assert np.allclose(copy.link_poses, t.link_poses, rtol=1e-14, atol=1e-15)
    assert copy.segments == t.segments and copy.stats == t.stats and copy.seed == t.seed
    again = dexcore.Trajectory.from_json(t.dumps())
    assert np.allclose(again.object_poses, t.object_poses, rtol=1e-14, atol=1e-15) and len(again) == len(t)
    sphere_solution.to_json(tmp_path / "r1.json", reproducible=True)
    sphere_solution.to_json(tmp_path / "r2.json", reproducible=True)
    assert (tmp_path / "r1.json").read_bytes() == (tmp_path / "r2.json").read_bytes()
    assert json.loads((tmp_path / "r1.json").read_text())["stats"]["time_s"]["total"] == 0.0
    # A .gz name compresses; load tells the forms apart by their bytes, not their names.
    sphere_solution.to_json(tmp_path / "r.json.gz", reproducible=True)
    packed = (tmp_path / "r.json.gz").read_bytes()
    assert packed[:2] == b"\x1f\x8b" and gzip.decompress(packed) == (tmp_path / "r1.json").read_bytes()
    (tmp_path / "renamed.json").write_bytes(packed)
    assert dexcore.Trajectory.load(tmp_path / "renamed.json").segments == t.segments


def test_verify_accepts_the_solution_and_rejects_a_corruption(sphere_solution: dexcore.Solution, sphere_file: Path, tmp_path: Path) -> None:
    assert sphere_solution.verify() == []
    data = json.loads(sphere_file.read_text())
    data["waypoints"][5]["object_pose"]["position"][2] += 0.01  # a 1 cm jump
    t = dexcore.Trajectory.from_json(json.dumps(data))
    violations = t.verify()
    assert violations, "a 1 cm jump of the object must be reported"
    rules = {v.rule for v in violations}
    assert 8 in rules  # continuity
    jump = next(v for v in violations if v.rule == 8)
    assert jump.rule_name == "continuity" and jump.waypoint in (4, 5, 6)
    assert str(jump).startswith(f"waypoint {jump.waypoint}: rule 8 (continuity): ")


def test_trajectory_errors(tmp_path: Path) -> None:
    with pytest.raises(dexcore.TrajectoryError) as info:
        dexcore.Trajectory.load(SCENES / "sphere.toml")
    e = info.value
    assert isinstance(e, ValueError) and (e.line, e.column) == (1, 1)
    assert str(e) == f"{SCENES / 'sphere.toml'}:1:1: not a dexcore-trajectory/1 file: expected value at line 1 column 1"
    with pytest.raises(FileNotFoundError, match="cannot read"):
        dexcore.Trajectory.load(tmp_path / "none.json")
    cut = tmp_path / "cut.json.gz"
    cut.write_bytes(gzip.compress(b'{"format": "dexcore-trajectory/1"}')[:12])
    with pytest.raises(OSError, match="the trajectory is not a valid gzip stream") as broken:
        dexcore.Trajectory.load(cut)
    assert broken.value.file == str(cut)


def test_planner_arguments_are_checked(sphere_scene: dexcore.Scene) -> None:
    with pytest.raises(ValueError, match="alpha must lie strictly between 0 and 1, got 1.5"):
        dexcore.Planner(sphere_scene, alpha=1.5)
    with pytest.raises(ValueError, match="time_limit must be a positive number of seconds, got -1"):
        dexcore.Planner(sphere_scene).solve(time_limit=-1)
    with pytest.raises(ValueError, match="unknown method `rrt` \\(expected `gsn`, `classical` or `general`\\)"):
        dexcore.Planner(sphere_scene, method="rrt")


def test_the_classical_baseline_runs(sphere_scene: dexcore.Scene) -> None:
    planner = dexcore.Planner(sphere_scene, seed=0, method="classical")
    assert planner.method == "classical" and dexcore.Planner(sphere_scene).method == "gsn"
    s = planner.solve(time_limit=1.0)
    # It does not solve the sphere in a second (thesis 4.2.1: it is far slower), and it
    # never merges components the way Algorithm 4 does.
    assert not s.solved and s.stats["time_s"]["merge"] == 0.0 and s.stats["nodes_generated"] > 0


def test_a_run_out_of_time_is_not_an_error(pencil_scene: dexcore.Scene) -> None:
    s = dexcore.Planner(pencil_scene, seed=0).solve(time_limit=0.3)
    assert not s.solved and s.status == "no_solution_within_limits"
    assert s.stats["time_s"]["total"] == pytest.approx(0.3, abs=0.25)
    assert s.object_poses.shape == (0, 7) and s.joints.shape == (0, 4, 3)


def test_an_unreachable_auto_goal_is_a_planning_failure(tmp_path: Path) -> None:
    # No finger reaches the object at the goal: an `auto` grasp that cannot be found is a
    # failure of the search (as `dex solve`'s exit 3), found at once, not bad input.
    text = (SCENES / "sphere.toml").read_text().replace(
        'object_pose = { position = [0.0, 0.0, 0.09], rpy', 'object_pose = { position = [0.0, 0.0, 0.5], rpy')
    path = tmp_path / "far.toml"
    path.write_text(text)
    scene = dexcore.Scene.load(path)
    started = time.monotonic()
    solution = dexcore.Planner(scene, seed=0).solve(time_limit=10)
    assert not solution.solved
    assert time.monotonic() - started < 5


def test_solve_releases_the_gil(sphere_scene: dexcore.Scene) -> None:
    ticks = 0
    stop = threading.Event()

    def count() -> None:
        nonlocal ticks
        while not stop.is_set():
            ticks += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    start = time.perf_counter()
    dexcore.Planner(sphere_scene, seed=1).solve()
    elapsed = time.perf_counter() - start
    stop.set()
    t.join()
    # With the GIL held the counter could not run at all during the solve.
    assert ticks > 100 * elapsed, (ticks, elapsed)


INTERRUPT_SCRIPT = """
import sys, time, dexcore
scene = dexcore.Scene.load(sys.argv[1])
planner = dexcore.Planner(scene, seed=0)
print("solving", flush=True)
t = time.perf_counter()
try:
    planner.solve(time_limit=60)
    print("finished", flush=True)
except KeyboardInterrupt:
    print(f"interrupted {time.perf_counter() - t:.3f}", flush=True)
"""


def test_ctrl_c_interrupts_a_long_solve(tmp_path: Path) -> None:
    # The bulb without the object-path guide: the thesis's sampling does not find the bore
    # within a minute (BENCHMARKS.md), so the solve is still running when Ctrl-C comes.
    text = (SCENES / "bulb.toml").read_text().replace('file = "meshes/', f'file = "{SCENES}/meshes/')
    scene = tmp_path / "bulb_unguided.toml"
    scene.write_text(text.replace("\n[planner]\n", '\n[planner]\nguide = "none"\n', 1))
    p = subprocess.Popen([sys.executable, "-c", INTERRUPT_SCRIPT, str(scene)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None
    assert p.stdout.readline().strip() == "solving"
    time.sleep(1.5)
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=30)
    latency = time.perf_counter() - sent
    assert p.returncode == 0, err
    assert out.startswith("interrupted"), (out, err)
    assert latency < 3.0, f"the solve took {latency:.2f} s to stop"


def test_python_adds_little_to_the_planners_time(pencil_scene: dexcore.Scene) -> None:
    """The wall time of `solve()` against the planner's own total (issue: < 5 % overhead).
    The CLI comparison is in crates/dexpy/benches/overhead.py. The pencil (seed 0, about
    1.5 s): the sphere now solves in 7 ms, against which the fixed cost of handing the
    solution to Python (0.3-0.4 ms, measured) is 5 %; on the pencil it is 0.4 %."""
    planner = dexcore.Planner(pencil_scene, seed=0)
    ratios = []
    for _ in range(3):
        t = time.perf_counter()
        s = planner.solve()
        wall = time.perf_counter() - t
        ratios.append((wall - s.stats["time_s"]["total"]) / s.stats["time_s"]["total"])
    assert float(np.median(ratios)) < 0.05, ratios


def test_a_rolling_scene_solves_and_its_solution_verifies() -> None:
    # Thesis chapter 5: the contacts roll during transfers, and the file says so.
    scene = dexcore.Scene.load(SCENES / "sphere_rolling.toml")
    assert scene.contact_model["rolling"] is True
    solution = dexcore.Planner(scene, seed=0).solve(time_limit=30)
    assert solution.solved
    assert solution.verify() == []
