"""The influence of alpha, the probability of exploring GS_n rather than merging components
(Algorithm 3), as in thesis figures 4.14-4.16: a few seeds per alpha, then the plots.

    python examples/alpha_sweep.py                              # sphere, 4 alphas x 5 seeds
    python examples/alpha_sweep.py --scene box --runs 10 --alphas 0.2,0.4,0.6,0.8
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import dexcore
from dexcore import viz

REPO = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="sphere", help="scene file or bundled name")
    ap.add_argument("--alphas", default="0.3,0.5,0.7,0.9")
    ap.add_argument("--runs", type=int, default=5, help="seeds per alpha")
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out-dir", default="out/alpha_sweep")
    args = ap.parse_args()

    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = Path(args.scene) if Path(args.scene).is_file() else REPO / "scenes" / f"{Path(args.scene).stem}.toml"
    scene = dexcore.Scene.load(path)
    alphas = [float(a) for a in args.alphas.split(",")]
    rows = dexcore.bench([scene], runs=args.runs, time_limit=args.time_limit, alpha=alphas, threads=args.threads)
    for s in dexcore.summarize(rows):
        median = f"{s['time_solved']['median']:.2f} s" if s["solved"] else "-"
        print(f"alpha {s['alpha']:.2f}: {s['solved']}/{s['runs']} solved, median time {median}, "
              f"mean nodes {s['nodes']['mean']:.1f}")

    with open(out / "alpha_sweep.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    sweep = viz.plot_alpha_sweep(out / "alpha_sweep.csv", out / "alpha_sweep.png", title=f"{scene.name}: influence of alpha")
    times = viz.plot_bench([dict(r, method=f"alpha {r['alpha']}") for r in rows], out / "alpha_times.png")
    print(f"runs {out / 'alpha_sweep.csv'}, plots {sweep} and {times}")


if __name__ == "__main__":
    main()
