"""dexcore.batch: bench records over seeds, the same on every backend and worker count."""

from __future__ import annotations

import csv
import os
import shutil
import tempfile
from typing import Iterator

import pytest

import dexcore
from dexcore import batch
from conftest import SCENES

SPHERE = SCENES / "sphere.toml"
# Far above the sphere's solve times (well under a second), so that no run of the small
# batches below reaches it however loaded the machine is: records then do not depend on time.
TIME_LIMIT = 30.0


@pytest.fixture(scope="module", autouse=True)
def ray_temp_dir() -> Iterator[None]:
    """Ray's session files in a directory of these tests, removed after them, not in the
    system's /tmp/ray (Ray reads RAY_TMPDIR when it starts; the path stays short, as its
    sockets need)."""
    directory = tempfile.mkdtemp(prefix="dxr")
    before = os.environ.get("RAY_TMPDIR")
    os.environ["RAY_TMPDIR"] = directory
    yield
    try:
        import ray

        ray.shutdown()
    except ImportError:
        pass
    if before is None:
        del os.environ["RAY_TMPDIR"]
    else:
        os.environ["RAY_TMPDIR"] = before
    shutil.rmtree(directory, ignore_errors=True)


@pytest.fixture(scope="module")
def local_records() -> list:
    return batch.run([SPHERE], range(6), time_limit=TIME_LIMIT, progress=False)


def test_records_are_those_of_bench(local_records: list) -> None:
    assert [r["seed"] for r in local_records] == list(range(6))
    assert all(list(r) == batch.COLUMNS for r in local_records)
    rows = dexcore.bench([SPHERE], runs=6, seed_base=0, time_limit=TIME_LIMIT)
    assert batch.without_times(local_records) == batch.without_times(rows)


def test_ray_with_two_workers_gives_the_local_records(local_records: list) -> None:
    pytest.importorskip("ray")
    remote = batch.run([SPHERE], range(6), time_limit=TIME_LIMIT, backend="ray", workers=2, progress=False)
    assert batch.without_times(remote) == batch.without_times(local_records)
    assert all(r["time_s"] > 0 for r in remote)


def test_local_threads_and_trajectories(local_records: list, tmp_path) -> None:
    threaded = batch.run([dexcore.Scene.load(SPHERE)], range(3), time_limit=TIME_LIMIT, workers=2, progress=False,
                         trajectories_dir=tmp_path / "traj")
    assert batch.without_times(threaded) == batch.without_times(local_records[:3])
    files = sorted(p.name for p in (tmp_path / "traj").iterdir())
    assert files == ["sphere-seed0.json", "sphere-seed1.json", "sphere-seed2.json"]
    assert dexcore.Trajectory.load(tmp_path / "traj" / "sphere-seed1.json").verify() == []


def test_written_records(local_records: list, tmp_path, capsys) -> None:
    path = batch.write_records(local_records, tmp_path / "runs.csv")
    with open(path) as f:
        rows = list(csv.DictReader(f))
    assert [int(r["seed"]) for r in rows] == list(range(6)) and list(rows[0]) == batch.COLUMNS
    pq = pytest.importorskip("pyarrow.parquet")
    batch.write_records(local_records, tmp_path / "runs.parquet")
    table = pq.read_table(tmp_path / "runs.parquet").to_pylist()
    assert batch.without_times(table) == batch.without_times(local_records)
    with pytest.raises(ValueError, match="written as .parquet or .csv"):
        batch.write_records(local_records, tmp_path / "runs.txt")


def test_progress_line_and_arguments(capsys) -> None:
    batch.run([SPHERE], [7], time_limit=TIME_LIMIT, progress=True)
    err = capsys.readouterr().err
    assert "1/1" in err
    with pytest.raises(ValueError, match="unknown backend `spark`"):
        batch.run([SPHERE], [0], backend="spark")
    with pytest.raises(FileNotFoundError):
        batch.run([SCENES / "nosuch.toml"], [0])
