"""dexcore.bench: the statistics of `dex bench` (the same core code), rows that pandas takes."""

from __future__ import annotations

import csv
import subprocess

import pytest

import dexcore
from conftest import SCENES, dex_binary

COLUMNS = ["scene", "method", "alpha", "beta", "seed", "solved", "censored", "time_s", "explore_s", "merge_s",
           "decompose_s", "smooth_s", "nodes", "components", "transfers", "regrasps", "regrasp_bound",
           "regrasp_ratio", "waypoints", "object_path_length", "object_translation_m", "object_rotation_rad",
           "fingertip_travel_m", "execution_time_s", "regrasps_decomposed", "reduce_s", "regrasps_first",
           "optimize_s", "optimize_rounds"]


def test_bench_rows(sphere_scene: dexcore.Scene, sphere_solution: dexcore.Solution) -> None:
    rows = dexcore.bench([sphere_scene, SCENES / "sphere.toml"], runs=1, time_limit=60)
    assert len(rows) == 2
    assert set(rows[0]) == set(COLUMNS)
    assert [(r["scene"], r["seed"]) for r in rows] == [("sphere", 0), ("sphere", 0)]
    assert all(r["solved"] and not r["censored"] and r["method"] == "gsn" and r["alpha"] is None for r in rows)
    # Seed 0 is the same run as the session's solve (deterministic planner).
    st = sphere_solution.stats
    for r in rows:
        assert (r["nodes"], r["transfers"], r["regrasps"]) == (st["nodes_generated"], st["transfers"], st["regrasps"])
        # The quality columns are the solution's own measures.
        q = st["quality"]
        for key in ("regrasp_bound", "waypoints", "execution_time_s", "fingertip_travel_m"):
            assert r[key] == pytest.approx(q[key]), key
        parts = r["explore_s"] + r["merge_s"] + r["decompose_s"] + r["smooth_s"]
        assert 0 < parts <= r["time_s"] + 1e-9


def test_threaded_records_are_the_serial_ones_of_dex_bench(sphere_scene: dexcore.Scene, tmp_path) -> None:
    """Python on two threads against `dex bench` (serial) on the same seeds: the same records."""
    threaded = dexcore.bench([sphere_scene], runs=2, seed_base=2, threads=2)
    dex = dex_binary()
    if dex is None:  # compare with a serial Python run instead
        serial = [{k: (str(v).lower() if isinstance(v, bool) else str(v)) for k, v in r.items()}
                  for r in dexcore.bench([sphere_scene], runs=2, seed_base=2)]
    else:
        out = tmp_path / "runs.csv"
        subprocess.run([str(dex), "bench", str(SCENES / "sphere.toml"), "--runs", "2", "--seed-base", "2", "--csv", str(out)],
                       check=True, capture_output=True)
        with open(out) as f:
            serial = list(csv.DictReader(f))
        assert list(serial[0]) == COLUMNS
    text = lambda v: str(v).lower() if isinstance(v, bool) else str(v)  # noqa: E731  (as the CSV writes it)
    assert len(serial) == len(threaded) == 2
    for a, b in zip(serial, threaded):
        for key in ("scene", "method", "seed", "solved", "censored", "nodes", "components", "transfers", "regrasps",
                    "regrasp_bound", "waypoints"):
            assert a[key] == text(b[key]), key


def test_alpha_lists_methods_and_summaries(sphere_scene: dexcore.Scene) -> None:
    rows = dexcore.bench([sphere_scene], runs=1, alpha=[0.5, 0.9], method=["gsn", "classical"], time_limit=1.0)
    assert [(r["method"], r["alpha"]) for r in rows] == [("gsn", 0.5), ("gsn", 0.9), ("classical", 0.5), ("classical", 0.9)]
    for r in rows[2:]:
        # The classical baseline never merges components and does not solve the sphere in 1 s.
        assert r["merge_s"] == 0.0 and not r["solved"] and r["censored"] and r["nodes"] > 0
    summaries = dexcore.summarize(rows)
    assert [(s["method"], s["alpha"]) for s in summaries] == [(r["method"], r["alpha"]) for r in rows]
    assert all(s["runs"] == 1 for s in summaries)
    assert summaries[2]["censored"] == 1 and summaries[2]["solved"] == 0
    assert summaries[2]["time_all"]["max"] == pytest.approx(rows[2]["time_s"])


def test_beta_sweep_of_the_general_method(ring5_scene: dexcore.Scene) -> None:
    rows = dexcore.bench([ring5_scene], runs=1, beta=[0.2, 0.8], time_limit=30.0)
    assert [(r["method"], r["alpha"], r["beta"], r["solved"]) for r in rows] == [("general", None, 0.2, True),
                                                                                ("general", None, 0.8, True)]
    # The override is the solve's own beta: the same seed gives another run.
    assert (rows[0]["nodes"], rows[0]["components"]) != (rows[1]["nodes"], rows[1]["components"])
    assert [s["beta"] for s in dexcore.summarize(rows)] == [0.2, 0.8]
    planned = dexcore.Planner(ring5_scene, seed=0, beta=0.2).solve(time_limit=30.0)
    assert planned.stats["general"]["beta"] == 0.2 and planned.stats["nodes_generated"] == rows[0]["nodes"]
    assert dexcore.Planner(ring5_scene, seed=0).solve(time_limit=30.0).stats["general"]["beta"] == 0.8


def test_beta_is_refused_for_a_scene_planned_by_another_method(sphere_scene: dexcore.Scene,
                                                               ring5_scene: dexcore.Scene) -> None:
    reason = "applies only to the general method (thesis 3.4, Algorithm 6); scene sphere is planned by the gsn method"
    with pytest.raises(ValueError) as e:
        dexcore.bench([ring5_scene, sphere_scene], runs=1, beta=0.5)
    assert str(e.value) == f"beta {reason}"
    with pytest.raises(ValueError) as e:
        dexcore.Planner(sphere_scene, beta=0.5)
    assert str(e.value) == f"beta {reason}"
    with pytest.raises(ValueError) as e:
        dexcore.bench([ring5_scene], runs=1, beta=0.5, method="classical")
    assert str(e.value) == ("beta applies only to the general method (thesis 3.4, Algorithm 6); "
                            "scene ring5_sphere is planned by the classical method")
    with pytest.raises(ValueError, match="beta must lie strictly between 0 and 1, got 1"):
        dexcore.bench([ring5_scene], runs=1, beta=[0.5, 1.0])


def test_summary_and_dataframe(sphere_scene: dexcore.Scene) -> None:
    rows = dexcore.bench([sphere_scene], runs=1, alpha=0.5)
    assert rows[0]["alpha"] == 0.5 and rows[0]["solved"]
    rows += [dict(rows[0], seed=8, time_s=rows[0]["time_s"] + 1.0, explore_s=rows[0]["explore_s"] + 1.0),
             dict(rows[0], seed=9, solved=False, censored=True, time_s=60.0)]
    (s,) = dexcore.summarize(rows)
    assert (s["runs"], s["solved"], s["censored"]) == (3, 2, 1)
    t = rows[0]["time_s"]
    assert s["time_solved"] == pytest.approx({"min": t, "max": t + 1, "mean": t + 0.5, "median": t + 0.5})
    assert s["time_all"]["max"] == 60.0 and s["time_all"]["median"] == pytest.approx(t + 1)
    assert s["split"][0] == pytest.approx(rows[0]["explore_s"] + 0.5)
    pandas = pytest.importorskip("pandas")
    df = pandas.DataFrame(rows)
    assert len(df) == 3 and set(df.columns) == set(COLUMNS) and df["solved"].sum() == 2


def test_grasp_generation(sphere_scene: dexcore.Scene) -> None:
    r = dexcore.grasp_generation(sphere_scene, runs=4, seed=0, sampler="grasp_first")
    assert r["scene"] == "sphere" and r["runs"] == 4 and r["valid"] == 4
    assert r["stats"]["successes"] == 4 and r["stats"]["attempts"] > 4
    assert r["time_per_valid_s"] == pytest.approx(r["time_s"] / 4)
    assert r["sampler"] == "grasp_first" and r["setup_s"] > 0.0
    # Grasp-first draws stable contact sets: none is rejected as unstable.
    assert r["stats"]["unstable"] == 0
    thesis = dexcore.grasp_generation(sphere_scene, runs=4, seed=0)
    assert thesis["sampler"] == "pose_first" and thesis["stats"]["unstable"] > 0
    with pytest.raises(ValueError, match="unknown sampler `magic`, expected grasp_first or pose_first"):
        dexcore.grasp_generation(sphere_scene, runs=1, sampler="magic")


def test_bench_arguments() -> None:
    with pytest.raises(ValueError, match="runs must be at least 1"):
        dexcore.bench([SCENES / "sphere.toml"], runs=0)
    with pytest.raises(ValueError, match="unknown method `rrt` \\(expected `gsn`, `classical` or `general`\\)"):
        dexcore.bench([SCENES / "sphere.toml"], runs=1, method="rrt")
    with pytest.raises(ValueError, match="alpha must lie strictly between 0 and 1, got 1.2"):
        dexcore.bench([SCENES / "sphere.toml"], runs=1, alpha=[0.5, 1.2])
    with pytest.raises(FileNotFoundError):
        dexcore.bench([SCENES / "nosuch.toml"], runs=1)
    with pytest.raises(ValueError, match="a run lacks `censored`"):
        dexcore.summarize([{"scene": "x", "method": "gsn", "alpha": None, "beta": None, "seed": 0, "solved": True}])
