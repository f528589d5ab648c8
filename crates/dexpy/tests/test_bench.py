"""dexcore.bench: the statistics of `dex bench`, rows that pandas takes."""

from __future__ import annotations

import pytest

import dexcore
from conftest import SCENES

COLUMNS = {"scene", "seed", "solved", "time_s", "explore_s", "merge_s", "decompose_s", "smooth_s", "nodes"}


def test_bench_rows(sphere_scene: dexcore.Scene, sphere_solution: dexcore.Solution) -> None:
    rows = dexcore.bench([sphere_scene, SCENES / "sphere.toml"], runs=2, time_limit=60)
    assert len(rows) == 4
    assert COLUMNS <= set(rows[0])
    assert [(r["scene"], r["seed"]) for r in rows] == [("sphere", 0), ("sphere", 1)] * 2
    assert all(r["solved"] and r["status"] == "solved" and r["method"] == "gsn" for r in rows)
    # Seed 0 is the same run as the session's solve (deterministic planner).
    assert rows[0]["nodes"] == sphere_solution.stats["nodes_generated"]
    assert rows[0]["transfers"] == sphere_solution.stats["transfers"]
    assert rows[0]["nodes"] == rows[2]["nodes"] and rows[1]["nodes"] == rows[3]["nodes"]
    for r in rows:
        parts = r["explore_s"] + r["merge_s"] + r["decompose_s"] + r["smooth_s"]
        assert 0 < parts <= r["time_s"] + 1e-9


def test_threads_give_the_serial_results(sphere_scene: dexcore.Scene) -> None:
    serial = dexcore.bench([sphere_scene], runs=2, seed_base=2)
    threaded = dexcore.bench([sphere_scene], runs=2, seed_base=2, threads=2)
    key = lambda r: (r["seed"], r["solved"], r["nodes"], r["graph_nodes"], r["transfers"], r["regrasps"])  # noqa: E731
    assert [key(r) for r in serial] == [key(r) for r in threaded]


def test_summary_and_dataframe(sphere_scene: dexcore.Scene) -> None:
    rows = dexcore.bench([sphere_scene], runs=2, alpha=0.5)
    assert all(r["alpha"] == 0.5 for r in rows)
    (summary,) = dexcore.summarize(rows + [dict(rows[0], seed=9, solved=False, time_s=60.0)])
    assert summary["runs"] == 3 and summary["solved"] == 2 and summary["censored"] == 1
    times = sorted(r["time_s"] for r in rows)
    assert summary["time_min"] == times[0] and summary["time_max"] == times[1]
    assert summary["time_median"] == pytest.approx(sum(times) / 2)
    pandas = pytest.importorskip("pandas")
    df = pandas.DataFrame(rows)
    assert len(df) == 2 and COLUMNS <= set(df.columns)


def test_bench_arguments() -> None:
    with pytest.raises(ValueError, match="runs must be at least 1"):
        dexcore.bench([SCENES / "sphere.toml"], runs=0)
    with pytest.raises(ValueError, match='method "classical"'):
        dexcore.bench([SCENES / "sphere.toml"], runs=1, method="classical")
    with pytest.raises(FileNotFoundError):
        dexcore.bench([SCENES / "nosuch.toml"], runs=1)
