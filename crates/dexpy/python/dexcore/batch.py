"""Batches of solves over many seeds, on this machine or on a Ray cluster.

:func:`run` solves every (scene, seed) pair and returns the records of
:func:`dexcore.bench` (one dict per run: scene, method, alpha, beta, seed, solved, censored,
time_s, explore_s, merge_s, decompose_s, smooth_s, nodes, components, transfers, regrasps),
ordered by scene then seed whichever way the runs were spread:

- ``backend="local"``: in this process, ``workers`` solves at a time on threads (the solver
  releases the GIL);
- ``backend="ray"``: one Ray task per run (the optional extra ``dexcore[batch]``); Ray is
  started on this machine with ``workers`` CPUs unless it is already running or an
  ``address`` of a cluster is given.

Each run is ``dexcore.bench([scene], runs=1, seed_base=seed, ...)``, the code of ``dex
bench``, so a record depends only on its scene, seed, method, alpha and time limit, never on
the backend or the number of workers (apart from the wall-clock fields :data:`TIME_FIELDS`,
and apart from runs that end at the time limit, which a loaded machine reaches sooner). With
``trajectories_dir`` the run is a :class:`~dexcore.Planner` solve of the same seed instead,
whose solution is written as ``SCENE-seedN.json`` and whose record is built from its stats
as ``bench`` builds it.

``out`` writes the records as Parquet (``.parquet``, needs pyarrow) or CSV (``.csv``).
``python -m dexcore.batch SCENE... --seeds 0:10000 --backend ray --address auto --out runs.parquet``
does the same from a shell.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Tuple, Union

from . import Planner, Scene, bench

__all__ = ["COLUMNS", "TIME_FIELDS", "run", "without_times", "write_records"]

PathLike = Union[str, "os.PathLike[str]"]
Record = Dict[str, Any]

# The columns of a record, in the order of `dex bench --csv`.
COLUMNS = ["scene", "method", "alpha", "beta", "seed", "solved", "censored", "time_s", "explore_s", "merge_s",
           "decompose_s", "smooth_s", "nodes", "components", "transfers", "regrasps", "regrasp_bound",
           "regrasp_ratio", "waypoints", "object_path_length", "object_translation_m", "object_rotation_rad",
           "fingertip_travel_m", "execution_time_s", "regrasps_decomposed", "reduce_s", "regrasps_first",
           "optimize_s", "optimize_rounds"]
# The solution's quality columns (`Solution.quality`), as `bench` writes them: zeros and no
# ratio for a run without a solution.
QUALITY_COLUMNS = COLUMNS[COLUMNS.index("regrasp_bound"):COLUMNS.index("execution_time_s") + 1]
# The wall-clock fields, which differ between two runs of the same seed.
TIME_FIELDS = ("time_s", "explore_s", "merge_s", "decompose_s", "smooth_s", "reduce_s", "optimize_s")


def without_times(records: Iterable[Record]) -> List[Record]:
    """The records without their wall-clock fields: what is the same on every backend."""
    return [{k: v for k, v in r.items() if k not in TIME_FIELDS} for r in records]


def _scene_path(scene: Union[Scene, PathLike]) -> str:
    """A scene file path that worker processes can load (a Scene is sent by its file)."""
    path = Path(scene.file) if isinstance(scene, Scene) else Path(scene)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such scene file (batch workers load scenes from files)")
    return str(path.resolve())


def _record_of(scene: Scene, seed: int, method: str, alpha: Optional[float], solution: Any) -> Record:
    """The record `bench` writes for a run, from a Planner's solution."""
    stats, times, quality = solution.stats, solution.stats["time_s"], solution.quality
    return {
        "scene": scene.name, "method": method, "alpha": alpha, "beta": None, "seed": seed,
        "solved": solution.status == "solved", "censored": solution.status == "no_solution_within_limits",
        "time_s": times["total"], "explore_s": times["explore"], "merge_s": times["merge"],
        "decompose_s": times["decompose"], "smooth_s": times["smooth"],
        "nodes": stats["nodes_generated"], "components": stats["components"],
        "transfers": stats["transfers"], "regrasps": stats["regrasps"],
        **{c: (quality or {}).get(c, None if c == "regrasp_ratio" else 0) for c in QUALITY_COLUMNS},
        "regrasps_decomposed": stats["reduction"]["regrasps_before"] if "reduction" in stats else None,
        "reduce_s": times.get("reduce", 0.0),
        "regrasps_first": stats["optimize"]["first"]["regrasps"] if "optimize" in stats else None,
        "optimize_s": times.get("optimize", 0.0),
        "optimize_rounds": stats["optimize"]["rounds_solved"] if "optimize" in stats else 0,
    }


def solve_one(scene_file: str, seed: int, method: str, alpha: Optional[float], time_limit: float,
              trajectories_dir: Optional[str] = None) -> Record:
    """One run's record; with ``trajectories_dir``, its solution written there when solved."""
    if trajectories_dir is None:
        (record,) = bench([scene_file], runs=1, seed_base=seed, time_limit=time_limit, alpha=alpha, method=method)
        return {c: record[c] for c in COLUMNS}
    scene = Scene.load(scene_file)
    solution = Planner(scene, seed=seed, alpha=alpha, method=method).solve(time_limit=time_limit)
    if solution.solved:
        solution.to_json(Path(trajectories_dir) / f"{scene.name}-seed{seed}.json")
    return _record_of(scene, seed, method, alpha, solution)


class _Progress:
    """Counts finished runs: a tqdm bar when tqdm is installed, else a line on stderr."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.done, self.solved = total, 0, 0
        self.bar: Any = None
        self.enabled = enabled
        if enabled:
            try:
                from tqdm import tqdm  # type: ignore[import-untyped,import-not-found,unused-ignore]

                self.bar = tqdm(total=total, unit="run", desc="batch")
            except ImportError:
                self.bar = None

    def update(self, record: Record) -> None:
        self.done += 1
        self.solved += bool(record["solved"])
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.set_postfix(solved=self.solved, refresh=False)
            self.bar.update(1)
        else:
            end = "\n" if self.done == self.total else ""
            print(f"\rbatch: {self.done}/{self.total} runs, {self.solved} solved", end=end, file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


Job = Tuple[str, int, str, Optional[float], float, Optional[str]]


def _run_local(jobs: Sequence[Job], workers: int, progress: _Progress) -> List[Record]:
    if workers <= 1:
        records = []
        for job in jobs:
            records.append(solve_one(*job))
            progress.update(records[-1])
        return records
    results: List[Optional[Record]] = [None] * len(jobs)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(solve_one, *job): i for i, job in enumerate(jobs)}
        for future in as_completed(futures):
            results[futures[future]] = future.result()
            progress.update(future.result())
    return [r for r in results if r is not None]


def _ray() -> Any:
    try:
        import ray
    except ImportError as e:
        raise ImportError("backend='ray' needs Ray: pip install 'dexcore[batch]' (or pip install ray)") from e
    return ray


def _run_ray(jobs: Sequence[Job], workers: Optional[int], address: Optional[str], progress: _Progress) -> List[Record]:
    ray = _ray()
    started_here = not ray.is_initialized()
    if started_here:
        if address is not None:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=1)(solve_one)
        pending = {remote.remote(*job): i for i, job in enumerate(jobs)}
        results: List[Optional[Record]] = [None] * len(jobs)
        waiting = list(pending)
        while waiting:
            done, waiting = ray.wait(waiting, num_returns=min(len(waiting), 16), timeout=1.0)
            for ref in done:
                record = ray.get(ref)
                results[pending[ref]] = record
                progress.update(record)
        return [r for r in results if r is not None]
    finally:
        if started_here:
            ray.shutdown()


def write_records(records: Sequence[Record], out: PathLike) -> Path:
    """Writes records as Parquet (``.parquet``, pyarrow) or CSV (``.csv``) by extension."""
    path = Path(out)
    columns = COLUMNS + [k for k in (records[0] if records else {}) if k not in COLUMNS]
    if path.suffix == ".parquet":
        try:
            import pyarrow as pa  # type: ignore[import-untyped,import-not-found,unused-ignore]
            import pyarrow.parquet as pq  # type: ignore[import-untyped,import-not-found,unused-ignore]
        except ImportError as e:
            raise ImportError("writing Parquet needs pyarrow: pip install 'dexcore[batch]' (or pip install pyarrow)") from e
        table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in records],
                                     schema=_arrow_schema(pa, columns))
        pq.write_table(table, path)
    elif path.suffix == ".csv":
        with open(path, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=columns)
            writer.writeheader()
            for r in records:
                writer.writerow({c: ("" if r.get(c) is None else r.get(c)) for c in columns})
    else:
        raise ValueError(f"{path}: records are written as .parquet or .csv, not {path.suffix or 'no extension'}")
    return path


def _arrow_schema(pa: Any, columns: Sequence[str]) -> Any:
    """Column types fixed up front, so that an all-None alpha or beta column is still float64."""
    types = {"scene": pa.string(), "method": pa.string(), "alpha": pa.float64(), "beta": pa.float64(),
             "seed": pa.int64(), "solved": pa.bool_(), "censored": pa.bool_(), "nodes": pa.int64(),
             "components": pa.int64(), "transfers": pa.int64(), "regrasps": pa.int64()}
    return pa.schema([(c, types.get(c, pa.float64())) for c in columns])


def run(
    scenes: Sequence[Union[Scene, PathLike]],
    seeds: Iterable[int],
    method: str = "gsn",
    alpha: Optional[float] = None,
    time_limit: float = 60.0,
    backend: str = "local",
    workers: Optional[int] = None,
    address: Optional[str] = None,
    progress: bool = True,
    out: Optional[PathLike] = None,
    trajectories_dir: Optional[PathLike] = None,
) -> List[Record]:
    """Solves every scene with every seed and returns one record per run (scene order, then
    seed order), the records of :func:`dexcore.bench`.

    ``scenes``: :class:`~dexcore.Scene` objects (sent to workers by their file) or scene
    file paths. ``backend``: ``"local"`` (``workers`` threads here, default 1) or ``"ray"``
    (``workers`` CPUs of a Ray started on this machine, default all; or the cluster at
    ``address``, e.g. ``"auto"`` on a cluster node). ``progress``: a bar (tqdm) or a
    stderr line. ``out``: also write the records (``.parquet`` or ``.csv``).
    ``trajectories_dir``: write each solved run's trajectory there.
    """
    if backend not in ("local", "ray"):
        raise ValueError(f"unknown backend `{backend}` (expected `local` or `ray`)")
    if workers is not None and workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    files = [_scene_path(s) for s in scenes]
    seeds = [int(s) for s in seeds]
    traj_dir: Optional[str] = None
    if trajectories_dir is not None:
        Path(trajectories_dir).mkdir(parents=True, exist_ok=True)
        traj_dir = str(Path(trajectories_dir).resolve())
    jobs: List[Job] = [(f, seed, method, alpha, float(time_limit), traj_dir) for f in files for seed in seeds]
    meter = _Progress(len(jobs), progress)
    try:
        if backend == "local":
            records = _run_local(jobs, workers or 1, meter)
        else:
            records = _run_ray(jobs, workers, address, meter)
    finally:
        meter.close()
    if out is not None:
        write_records(records, out)
    return records


def _seed_range(text: str) -> range:
    """``A:B`` (seeds A..B-1) or ``N`` (seeds 0..N-1)."""
    if ":" in text:
        lo, hi = text.split(":", 1)
        return range(int(lo), int(hi))
    return range(int(text))


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dexcore.batch", description="Solve scenes over many seeds.")
    parser.add_argument("scenes", nargs="+", help="scene files (or names under scenes/)")
    parser.add_argument("--seeds", default="20", help="N (seeds 0..N-1) or A:B (seeds A..B-1); default 20")
    parser.add_argument("--method", default="gsn", choices=["gsn", "classical"])
    parser.add_argument("--alpha", type=float, default=None)
    parser.add_argument("--time-limit", type=float, default=60.0)
    parser.add_argument("--backend", default="local", choices=["local", "ray"])
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--address", default=None, help="a Ray cluster's address (e.g. auto)")
    parser.add_argument("--out", default=None, help="records as .parquet or .csv")
    parser.add_argument("--trajectories-dir", default=None)
    parser.add_argument("--quiet", action="store_true", help="no progress")
    args = parser.parse_args(argv)
    from . import find_scene

    started = time.perf_counter()
    records = run([find_scene(s) for s in args.scenes], _seed_range(args.seeds), method=args.method, alpha=args.alpha,
                  time_limit=args.time_limit, backend=args.backend, workers=args.workers, address=args.address,
                  progress=not args.quiet, out=args.out, trajectories_dir=args.trajectories_dir)
    solved = sum(bool(r["solved"]) for r in records)
    print(f"{len(records)} runs, {solved} solved, {time.perf_counter() - started:.1f} s"
          + (f"; records in {args.out}" if args.out else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
