"""Grasp analysis on its own: the force-closure test and the epsilon quality on hand-made
contacts, then the planner's grasp sampling on the sphere, ranked by quality and drawn.

    python examples/grasp_quality.py
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Sequence

import numpy as np

import dexcore
from dexcore import viz

REPO = Path(__file__).resolve().parent.parent


def equator(degrees: Sequence[float]) -> np.ndarray:
    a = np.radians(degrees)
    return np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grasps", type=int, default=12)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out-dir", default="out/grasps")
    args = ap.parse_args()
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)

    # Contacts on a unit sphere (normals = positions), mu = 0.8, 8-edge cones.
    for name, angles in (("three at 120 degrees", [0, 120, 240]), ("three on one side", [0, 30, 60]),
                         ("four at 90 degrees", [0, 90, 180, 270])):
        p = equator(angles)
        closure, epsilon = dexcore.force_closure(p, p, mu=0.8)
        print(f"{name:22s} force closure {closure!s:5s} epsilon {epsilon:.4f}")

    scene = dexcore.Scene.load(REPO / "scenes" / "sphere.toml")
    grasps = dexcore.sample_grasps(scene, scene.start.object_pose, n=args.grasps, seed=args.seed)
    grasps.sort(key=lambda g: g.epsilon, reverse=True)
    eps = np.array([g.epsilon for g in grasps])
    print(f"{len(grasps)} grasps at the start pose: epsilon min {eps.min():.3f}, median {np.median(eps):.3f}, max {eps.max():.3f}")
    best = grasps[:2] + grasps[-2:]
    captions = [f"best {k + 1}: eps {g.epsilon:.3f}" for k, g in enumerate(grasps[:2])] + \
               [f"worst {2 - k}: eps {g.epsilon:.3f}" for k, g in enumerate(grasps[-2:])]
    picture = viz.render_grasps(scene, best, out / "sphere_grasps.png", captions=captions,
                                title="sphere: sampled grasps, best and worst epsilon")
    print(f"picture {picture}")


if __name__ == "__main__":
    main()
