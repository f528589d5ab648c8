"""A solution's quality, its time stamps and the per-finger timeline: the same figures in
Python as in the core (stats, file, bench), and pictures that match the segments."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import dexcore

QUALITY_KEYS = {"regrasps", "transfers", "waypoints", "object_path_length", "object_translation_m",
                "object_rotation_rad", "fingertip_travel_m", "execution_time_s", "regrasps_per_finger",
                "regrasp_bound", "regrasp_bound_per_finger", "regrasp_ratio"}


def test_quality_is_the_solutions(sphere_solution: dexcore.Solution) -> None:
    q = sphere_solution.quality
    assert q is not None and set(q) == QUALITY_KEYS
    st = sphere_solution.stats
    assert st["quality"] == q
    assert (q["regrasps"], q["transfers"]) == (st["regrasps"], st["transfers"])
    assert q["waypoints"] == len(sphere_solution)
    assert sum(q["regrasps_per_finger"]) == q["regrasps"]
    assert sum(q["regrasp_bound_per_finger"]) == q["regrasp_bound"]
    assert all(r >= b for r, b in zip(q["regrasps_per_finger"], q["regrasp_bound_per_finger"]))
    assert q["object_path_length"] == pytest.approx(st["object_path_length"])
    # The sphere turns by pi in place: no translation, at least pi of rotation.
    assert q["object_translation_m"] < 1e-9 and q["object_rotation_rad"] >= np.pi - 1e-6
    # Fingertip travel recomputed from the link poses would need the tip offsets; its scale
    # is checked instead: every finger moves, less than a metre each.
    assert 0.05 < q["fingertip_travel_m"] < 4.0
    if q["regrasp_bound"] == 0:
        assert q["regrasp_ratio"] is None
    else:
        assert q["regrasp_ratio"] == pytest.approx(q["regrasps"] / q["regrasp_bound"])


def test_times_are_stamped_within_the_limits(sphere_solution: dexcore.Solution, sphere_file: Path) -> None:
    t = sphere_solution.times
    assert t is not None and t.shape == (len(sphere_solution),) and t.dtype == np.float64
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert t[-1] == pytest.approx(sphere_solution.quality["execution_time_s"])
    # Every joint within the default 2 rad/s.
    q = sphere_solution.joints
    speed = np.abs(np.diff(q, axis=0)) / np.diff(t)[:, None, None]
    assert np.nanmax(speed) <= 2.0 * (1 + 1e-9)
    loaded = dexcore.Trajectory.load(sphere_file)
    assert np.array_equal(loaded.times, t)
    assert loaded.quality == sphere_solution.quality
    assert all(list(f["velocity_limits"]) == [2.0, 2.0, 2.0] for f in loaded.fingers)
    assert loaded.verify() == []


def test_a_file_without_time_stamps_has_no_times(sphere_file: Path) -> None:
    import json

    data = json.loads(sphere_file.read_text())
    for w in data["waypoints"]:
        del w["t"]
    del data["stats"]["quality"]
    old = dexcore.Trajectory.from_json(json.dumps(data))
    assert old.times is None and old.quality is None
    assert old.verify() == []


def test_bench_records_carry_the_quality(sphere_scene: dexcore.Scene, sphere_solution: dexcore.Solution) -> None:
    (row,) = dexcore.bench([sphere_scene], runs=1)
    q = sphere_solution.quality
    for key in ("regrasp_bound", "regrasp_ratio", "waypoints", "execution_time_s", "fingertip_travel_m",
                "object_rotation_rad"):
        assert row[key] == (pytest.approx(q[key]) if q[key] is not None else None), key
    (s,) = dexcore.summarize([row])
    assert s["regrasps"]["median"] == q["regrasps"]
    assert s["execution_time"]["median"] == pytest.approx(q["execution_time_s"])
    assert s["zero_bounds"] == (1 if q["regrasp_bound"] == 0 else 0)


def test_timeline_bars_match_the_segments(sphere_solution: dexcore.Solution, tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from dexcore import viz

    bars = viz.timeline_bars(sphere_solution)
    t = sphere_solution.times
    segments = sphere_solution.segments
    assert sorted(bars) == list(range(4))
    for f, spans in bars.items():
        regrasps = [(t[s["first"]], t[s["last"]]) for s in segments if s["kind"] == "regrasp" and s["finger"] == f]
        assert [(a, b) for k, a, b in spans if k == "regrasp"] == regrasps
        # Holds and regrasps alternate and cover the whole motion without gap.
        assert spans[0][1] == 0.0 and spans[-1][2] == t[-1]
        assert all(x[2] == y[1] for x, y in zip(spans, spans[1:]))
        assert all(x[0] != y[0] for x, y in zip(spans, spans[1:]))
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    try:
        assert viz.plot_timeline(sphere_solution, ax=ax) is None
        # One bar collection per finger and kind present; its rectangles are the spans.
        drawn = sorted(len(c.get_paths()) for c in ax.collections)
        expected = sorted(n for spans in bars.values() for n in
                          (sum(1 for k, _, _ in spans if k == kind) for kind in ("hold", "regrasp")) if n)
        assert drawn == expected
    finally:
        plt.close(fig)
    out = viz.plot_timeline(sphere_solution, tmp_path / "timeline.png")
    assert out is not None and out.stat().st_size > 5_000


def test_real_time_animation(sphere_solution: dexcore.Solution, tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from PIL import Image

    from dexcore import viz

    t = sphere_solution.times
    steps = viz.frame_indices_in_time(t, 6)
    assert steps[0] == 0 and steps[-1] == len(t) - 1 and len(steps) <= 6
    # Evenly spaced in time, not in waypoints: each chosen waypoint is the first at or after
    # its target time.
    targets = np.linspace(0, t[-1], 6)
    assert [int(np.searchsorted(t, x)) for x in targets] == steps
    out = viz.animate(sphere_solution, tmp_path / "real.gif", frames=6, size=2.5, real_time=True, speed=4.0)
    gif = Image.open(out)
    assert gif.n_frames == len(steps)
    # Played at the plan's pace (four times faster): the frames' durations add up to T / 4.
    total_ms = 0
    for k in range(gif.n_frames):
        gif.seek(k)
        total_ms += gif.info["duration"]
    assert total_ms == pytest.approx(1000 * t[-1] / 4 * gif.n_frames / (gif.n_frames - 1), rel=0.1)
    import json

    data = json.loads(sphere_solution.trajectory().dumps())
    for w in data["waypoints"]:
        del w["t"]
    with pytest.raises(ValueError, match="no time stamps"):
        viz.animate(dexcore.Trajectory.from_json(json.dumps(data)), tmp_path / "x.gif", real_time=True)


def test_the_regrasp_reduction_is_reported_and_can_be_skipped(sphere_scene: dexcore.Scene) -> None:
    planner = dexcore.Planner(sphere_scene, seed=1)
    reduced = planner.solve()
    kept = planner.solve(keep_regrasps=True)
    assert reduced.solved and kept.solved
    r = reduced.stats["reduction"]
    assert "reduction" not in kept.stats
    # The reduction starts from the very plan kept with keep_regrasps.
    assert r["regrasps_before"] == kept.stats["regrasps"]
    assert r["regrasps_after"] == reduced.stats["regrasps"] <= kept.stats["regrasps"]
    assert r["replaced"] == (reduced.stats["regrasps"] < kept.stats["regrasps"])
    assert reduced.verify() == [] and kept.verify() == []
    (row,) = dexcore.bench([sphere_scene], runs=1, seed_base=1)
    assert (row["regrasps"], row["regrasps_decomposed"]) == (r["regrasps_after"], r["regrasps_before"])
    (row,) = dexcore.bench([sphere_scene], runs=1, seed_base=1, keep_regrasps=True)
    assert (row["regrasps"], row["regrasps_decomposed"]) == (kept.stats["regrasps"], None)


def test_an_optimising_solve_keeps_a_better_plan_and_plots_its_cost_over_time(sphere_scene: dexcore.Scene,
                                                                              tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from dexcore import viz

    planner = dexcore.Planner(sphere_scene, seed=1)
    plain = planner.solve()
    optimised = planner.solve(optimize=600.0, optimize_rounds=4)
    assert "optimize" not in plain.stats
    o = optimised.stats["optimize"]
    # Seed 1's first solution is the plain solve's; rounds 1-4 all end in time, and round 1
    # (the first decomposition reduced onto fresh landings) finds fewer regrasps (measured: 11 -> 9).
    assert o["first"]["regrasps"] == plain.stats["regrasps"]
    assert (o["rounds_solved"], o["rounds_cut"], o["round_limit"]) == (4, 0, 4)
    assert o["best"]["regrasps"] == optimised.stats["regrasps"] < plain.stats["regrasps"]
    assert optimised.verify() == []
    curve = viz.cost_curve(optimised)
    assert curve[0]["round"] == 0 and curve[-1]["round"] == o["best_round"]
    assert [p["regrasps"] for p in curve] == sorted((p["regrasps"] for p in curve), reverse=True)
    out = viz.plot_cost_over_time(optimised, tmp_path / "cost.png")
    assert out is not None and out.stat().st_size > 5000
    with pytest.raises(ValueError, match="not an optimising solve"):
        viz.plot_cost_over_time(plain, tmp_path / "none.png")
    (row,) = dexcore.bench([sphere_scene], runs=1, seed_base=1, optimize=600.0, optimize_rounds=4)
    assert (row["regrasps_first"], row["regrasps"], row["optimize_rounds"]) == (
        plain.stats["regrasps"], optimised.stats["regrasps"], 4)
    with pytest.raises(ValueError, match="optimize must be a positive number of seconds"):
        planner.solve(optimize=-1.0)
    with pytest.raises(ValueError, match="optimize_rounds must be at least 1"):
        planner.solve(optimize=1.0, optimize_rounds=0)
    with pytest.raises(ValueError, match="optimize_rounds needs optimize"):
        planner.solve(optimize_rounds=3)
