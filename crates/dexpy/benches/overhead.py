"""What calling the planner through Python costs, against the `dex` program (issue 5: under 5%).

    python crates/dexpy/benches/overhead.py [--runs 5] [--seed 0] [--dex target/release/dex]

The planner is deterministic, so the same scene and seed do the same work in both. Runs
alternate between the two so that a noisy machine slows both alike; medians are reported:

- whole job: `dex solve SCENE --seed S --out F` (process start, scene load, world, solve,
  export, JSON write) against the same steps in this process (Scene.load, Planner, solve,
  to_json);
- the solve alone: the wall time of `Planner.solve()` against the planner's own total
  (`stats["time_s"]["total"]`), and the CLI's printed planner time against it.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import dexcore

REPO = Path(__file__).resolve().parents[3]


def find_dex(given: str | None) -> Path:
    if given:
        return Path(given)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    p = target / "release" / "dex"
    if not p.is_file():
        raise SystemExit(f"no {p}: build it with `cargo build --release` or pass --dex")
    return p


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=str(REPO / "scenes" / "sphere.toml"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--dex")
    args = ap.parse_args()
    dex = find_dex(args.dex)
    tmp = Path(tempfile.mkdtemp())
    cli_wall, cli_planner, py_wall, py_solve, py_planner = [], [], [], [], []
    for k in range(args.runs):
        t = time.perf_counter()
        out = subprocess.run([str(dex), "solve", args.scene, "--seed", str(args.seed), "--out", str(tmp / "cli.json")],
                             capture_output=True, text=True, check=True).stdout
        cli_wall.append(time.perf_counter() - t)
        found = re.search(r"time ([0-9.]+) s", out)
        if found is None:
            raise SystemExit(f"unexpected output of dex solve:\n{out}")
        cli_planner.append(float(found.group(1)))

        t = time.perf_counter()
        scene = dexcore.Scene.load(args.scene)
        planner = dexcore.Planner(scene, seed=args.seed)
        s0 = time.perf_counter()
        solution = planner.solve()
        py_solve.append(time.perf_counter() - s0)
        solution.to_json(tmp / "py.json")
        py_wall.append(time.perf_counter() - t)
        py_planner.append(solution.stats["time_s"]["total"])
        assert solution.solved
        print(f"run {k}: dex {cli_wall[-1]:.3f} s (planner {cli_planner[-1]:.3f}), "
              f"python {py_wall[-1]:.3f} s (solve() {py_solve[-1]:.3f}, planner {py_planner[-1]:.3f})", flush=True)

    med = statistics.median
    print(f"\nmedians over {args.runs} runs of {Path(args.scene).stem}, seed {args.seed}:")
    print(f"  whole job: dex {med(cli_wall):.3f} s, python {med(py_wall):.3f} s: "
          f"python / dex = {med(py_wall) / med(cli_wall):.3f}")
    over = [(w - p) / p for w, p in zip(py_solve, py_planner)]
    print(f"  solve() wall {med(py_solve):.4f} s vs planner total {med(py_planner):.4f} s: "
          f"overhead {100 * med(over):.3f}% ({1e3 * med([w - p for w, p in zip(py_solve, py_planner)]):.2f} ms)")
    print(f"  planner total: dex {med(cli_planner):.3f} s, python {med(py_planner):.3f} s: "
          f"ratio {med(py_planner) / med(cli_planner):.3f}")


if __name__ == "__main__":
    main()
