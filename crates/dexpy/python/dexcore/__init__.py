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
- :func:`bench`, :func:`summarize` and :func:`grasp_generation`: statistics over seeds,
  as ``dex bench`` (the same core code).
- :func:`find_scene`: a bundled scene by name.
- :mod:`dexcore.viz` (needs matplotlib): keyframe strips, animations, plots, a meshcat viewer.
- :mod:`dexcore.sim` (needs ``dexcore[sim]``, MuJoCo): an MJCF model of a scene or a plan, and
  a physics replay of a plan measuring how far the object strays and whether it is dropped.
- :mod:`dexcore.batch` (Ray backend and Parquet need ``dexcore[batch]``): bench records over
  many seeds, here or on a Ray cluster.
- Exceptions: :class:`SceneError` and :class:`TrajectoryError` (both ``ValueError``).
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path
from types import ModuleType
from typing import Union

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
    grasp_generation,
    sample_grasps,
    summarize,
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
    "batch",
    "bench",
    "endpoint_grasp",
    "find_scene",
    "force_closure",
    "grasp_generation",
    "sample_grasps",
    "sim",
    "summarize",
]

# Submodules imported on first use: they import without their optional dependencies, and
# name the extra to install when a function needs one.
_LAZY_SUBMODULES = ("batch", "sim")


def __getattr__(name: str) -> ModuleType:
    if name in _LAZY_SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def find_scene(name: Union[str, "os.PathLike[str]"]) -> Path:
    """Finds a scene file as ``dex`` does (one resolution, in the core): the path as given
    if anything is there (a file that is not a scene is then refused by the reader, never
    reported as missing), else for a bare name ``scenes/NAME`` or ``scenes/NAME.toml`` under
    the current directory, then under the directory named by the ``DEXCORE_SCENES``
    environment variable, then the scenes bundled with the library.

    Raises ``FileNotFoundError`` naming the places looked in.
    """
    return Path(Scene.resolve(os.fspath(name)))
