"""Plan the pencil task of thesis 4.2.4 (flip a pencil held by one end to hold it by the
other), check the trajectory and draw it: a keyframe strip (PNG) and an animation (GIF).

    python examples/solve_pencil.py                  # seed 1, up to 120 s
    python examples/solve_pencil.py --time-limit 10  # a quick try

The pencil takes tens of seconds (BENCHMARKS.md). When no solution is found within the
limit, the script says so and draws the start and goal grasps instead.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import dexcore
from dexcore import viz

REPO = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=str(REPO / "scenes" / "pencil.toml"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--out-dir", default="out/pencil")
    ap.add_argument("--frames", type=int, default=60, help="most frames of the GIF")
    ap.add_argument("--verify", action="store_true", help="re-check the trajectory (as dex verify)")
    args = ap.parse_args()

    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scene = dexcore.Scene.load(args.scene)
    print(f"{scene.name}: {scene.description}")
    started = time.perf_counter()
    solution = dexcore.Planner(scene, seed=args.seed).solve(time_limit=args.time_limit)
    wall = time.perf_counter() - started
    st = solution.stats
    print(f"seed {args.seed}: {solution.status} in {wall:.2f} s (planner {st['time_s']['total']:.2f} s), "
          f"{st['nodes_generated']} nodes, {st['components']} components")

    if not solution.solved:
        grasps = [dexcore.endpoint_grasp(scene, "start", args.seed), dexcore.endpoint_grasp(scene, "goal", args.seed)]
        picture = viz.render_grasps(scene, grasps, out / "pencil_endpoints.png", captions=["start", "goal"],
                                    title=f"{scene.name}: no solution within {args.time_limit:g} s; start and goal")
        print(f"no solution within {args.time_limit:g} s; start and goal grasps: {picture}")
        return

    print(f"{st['transfers']} transfers, {st['regrasps']} regrasps, {len(solution)} waypoints")
    solution.to_json(out / "pencil.json")
    if args.verify:
        violations = solution.verify()
        print("valid" if not violations else "\n".join(map(str, violations)))
    strip = viz.render_keyframes(solution, out / "pencil_keyframes.png", n=8)
    gif = viz.animate(solution, out / "pencil.gif", frames=args.frames)
    print(f"trajectory {out / 'pencil.json'}, keyframes {strip}, animation {gif}")


if __name__ == "__main__":
    main()
