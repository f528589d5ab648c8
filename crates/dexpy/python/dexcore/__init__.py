"""dexcore: planning of dexterous in-hand manipulation (after J.-P. Saut, 2007).

Python bindings of the dexcore Rust library. The planner moves an object held by a
multi-fingered hand from a start pose to a goal pose through *transfers* (the grasp fixed,
the object moving) and *regrasps* (the object still, one finger lifted and placed again),
always holding the object in force closure.

Quick start::

    import dexcore
    scene = dexcore.Scene.load("scenes/sphere.toml")
    solution = dexcore.Planner(scene, seed=0).solve(time_limit=30)
    if solution.solved:
        print(solution.stats["time_s"]["total"], solution.object_poses.shape)
        solution.to_json("sphere.json")
        assert not solution.verify()
        from dexcore import viz
        viz.render_keyframes(solution, "sphere.png")

Conventions: SI units; a pose is 7 floats ``[x, y, z, qw, qx, qy, qz]`` mapping body
coordinates to world coordinates; contact points and normals are in the object frame,
normals outward. Arrays are numpy ``float64`` (``bool`` masks, ``int64`` indices).

Contents:

- :class:`Scene` (``load``, ``from_toml``) and its views :class:`Hand`, :class:`Finger`
  (forward and inverse kinematics), :class:`SceneObject`, :class:`Body`, :class:`Endpoint`.
- :func:`force_closure`, :func:`sample_grasps`, :func:`endpoint_grasp`, :class:`Grasp`.
- :class:`Planner`, :class:`Solution`, :class:`Trajectory`, :class:`Violation`.
- :func:`bench` and :func:`summarize`: statistics over seeds, as ``dex bench``.
- :func:`find_scene`: a bundled scene by name.
- :mod:`dexcore.viz` (needs matplotlib): keyframe strips, animations, plots, a meshcat viewer.
- Exceptions: :class:`SceneError` and :class:`TrajectoryError` (both ``ValueError``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Union

from ._dexcore import (
    Body,
    Endpoint,
    Finger,
    Grasp,
    Hand,
    Planner,
    Scene,
    SceneError,
    SceneObject,
    Solution,
    Trajectory,
    TrajectoryError,
    Violation,
    __version__,
    bench,
    endpoint_grasp,
    force_closure,
    sample_grasps,
)

__all__ = [
    "Body",
    "Endpoint",
    "Finger",
    "Grasp",
    "Hand",
    "Planner",
    "Scene",
    "SceneError",
    "SceneObject",
    "Solution",
    "Trajectory",
    "TrajectoryError",
    "Violation",
    "__version__",
    "bench",
    "endpoint_grasp",
    "find_scene",
    "force_closure",
    "sample_grasps",
    "summarize",
]


def find_scene(name: Union[str, "os.PathLike[str]"]) -> Path:
    """Finds a scene file as ``dex`` does: the path itself if it is a file, else
    ``scenes/NAME`` or ``scenes/NAME.toml`` under the current directory, then under the
    directory named by the ``DEXCORE_SCENES`` environment variable.

    Raises ``FileNotFoundError`` naming the places looked in.
    """
    direct = Path(name)
    if direct.is_file():
        return direct
    roots = [Path("scenes")]
    extra = os.environ.get("DEXCORE_SCENES")
    if extra:
        roots.append(Path(extra))
    for root in roots:
        for candidate in (root / direct.name, root / (direct.name + ".toml")):
            if candidate.is_file():
                return candidate
    looked = ", ".join(str(r) + "/" for r in roots)
    raise FileNotFoundError(f"{name}: no such scene file (looked in ., {looked})")


def summarize(rows: Iterable[Mapping[str, Any]]) -> List[Dict[str, Any]]:
    """Summarizes :func:`bench` rows per scene and method, as ``dex bench`` prints them.

    Returns one dict per (scene, method): ``runs``, ``solved``, ``censored``, and over the
    solved runs ``time_min``, ``time_mean``, ``time_median``, ``time_max`` (s),
    ``nodes_min``, ``nodes_mean``, ``nodes_max`` and the mean phase split ``explore_s``,
    ``merge_s``, ``decompose_s``, ``smooth_s`` (``None`` when no run solved).
    """
    groups: Dict[tuple, List[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["scene"], r.get("method", "gsn")), []).append(r)
    out = []
    for (scene, method), runs in groups.items():
        solved = [r for r in runs if r["solved"]]
        entry: Dict[str, Any] = {
            "scene": scene,
            "method": method,
            "runs": len(runs),
            "solved": len(solved),
            "censored": len(runs) - len(solved),
        }
        keys = ["time_min", "time_mean", "time_median", "time_max", "nodes_min", "nodes_mean", "nodes_max",
                "explore_s", "merge_s", "decompose_s", "smooth_s"]
        if not solved:
            entry.update({k: None for k in keys})
        else:
            times = sorted(float(r["time_s"]) for r in solved)
            nodes = [float(r["nodes"]) for r in solved]
            n = len(times)
            median = times[n // 2] if n % 2 == 1 else 0.5 * (times[n // 2 - 1] + times[n // 2])

            def mean(key: str) -> float:
                return sum(float(r[key]) for r in solved) / n

            entry.update(
                time_min=times[0], time_mean=sum(times) / n, time_median=median, time_max=times[-1],
                nodes_min=min(nodes), nodes_mean=sum(nodes) / n, nodes_max=max(nodes),
                explore_s=mean("explore_s"), merge_s=mean("merge_s"),
                decompose_s=mean("decompose_s"), smooth_s=mean("smooth_s"),
            )
        out.append(entry)
    return out
