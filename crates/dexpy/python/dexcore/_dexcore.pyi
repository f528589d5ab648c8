"""Type stubs of the native module ``dexcore._dexcore`` (see the docstrings at run time).

Poses are ``(7,)`` float64 arrays ``[x, y, z, qw, qx, qy, qz]``; contact points and normals
are in the object frame, normals outward. Array arguments accept anything numpy converts
to float64.
"""

import os
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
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
    "force_closure",
    "grasp_generation",
    "sample_grasps",
    "summarize",
]

_Path = Union[str, "os.PathLike[str]"]
_F64 = npt.NDArray[np.float64]
_Bool = npt.NDArray[np.bool_]
_I64 = npt.NDArray[np.int64]
_U32 = npt.NDArray[np.uint32]
_ArrayLike = npt.ArrayLike

class SceneError(ValueError):
    """A scene (or hand, or mesh) file is unusable as a task, or its start or goal is
    infeasible. Attributes are ``None`` when the error does not carry them."""

    file: Optional[str]
    line: Optional[int]
    column: Optional[int]
    field: Optional[str]
    reason: Optional[str]

class TrajectoryError(ValueError):
    """A file is not a readable ``dexcore-trajectory/1`` file."""

    file: Optional[str]
    line: Optional[int]
    column: Optional[int]
    field: Optional[str]
    reason: Optional[str]

@final
class Body:
    """A rigid body (palm or obstacle): mesh in its own frame, pose in the world."""

    @property
    def vertices(self) -> _F64: ...
    @property
    def triangles(self) -> _U32: ...
    @property
    def pose(self) -> _F64: ...
    @property
    def description(self) -> str: ...

@final
class SceneObject:
    """The object: surface mesh (object frame), centroid, size."""

    @property
    def description(self) -> str: ...
    @property
    def vertices(self) -> _F64: ...
    @property
    def triangles(self) -> _U32: ...
    @property
    def centroid(self) -> _F64: ...
    @property
    def characteristic_length(self) -> float: ...
    @property
    def area(self) -> float: ...
    @property
    def volume(self) -> float: ...
    def signed_distance(self, points: _ArrayLike) -> _F64:
        """Signed distance of object-frame points ``(n, 3)`` to the surface (negative inside)."""

@final
class Finger:
    """One finger: revolute joints, capsule links, hemispherical tip; world-frame FK and IK."""

    @property
    def index(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_limits(self) -> _F64:
        """``(dof, 2)``: lower, upper (radians)."""
    @property
    def base(self) -> _F64: ...
    @property
    def tip_radius(self) -> float: ...
    @property
    def tip(self) -> _F64:
        """Tip-ball centre in the last link's frame, ``(3,)``."""
    @property
    def link_capsules(self) -> _F64:
        """``(links, 7)``: ``[ax, ay, az, bx, by, bz, radius]`` in each link's frame."""
    def link_meshes(self) -> List[Dict[str, Any]]:
        """Link meshes in their link frames: ``[{"vertices", "triangles"}]``."""
    def mid_range(self) -> _F64: ...
    def within_limits(self, q: _ArrayLike, tol: float = 0.0) -> bool: ...
    def forward(self, q: _ArrayLike) -> _F64:
        """World pose of every link, ``(dof, 7)``."""
    def tip_frame(self, q: _ArrayLike) -> _F64: ...
    def tip_centre(self, q: _ArrayLike) -> _F64: ...
    def inverse(self, target: _ArrayLike, q0: Optional[_ArrayLike] = None) -> Optional[_F64]:
        """Joints putting the tip centre at ``target`` (world), or ``None``."""
    def inverse_contact(self, point: _ArrayLike, normal: _ArrayLike, q0: Optional[_ArrayLike] = None) -> Optional[_F64]:
        """Joints putting the tip on a world contact (tip centre at ``point + tip_radius * normal``)."""

@final
class Hand:
    """The palm (its frame is the world frame) and the fingers."""

    @property
    def name(self) -> str: ...
    @property
    def palm(self) -> Body: ...
    @property
    def fingers(self) -> List[Finger]: ...
    @property
    def dof(self) -> int: ...
    def __len__(self) -> int: ...

@final
class Endpoint:
    """Start or goal: object pose and grasp (``auto`` or explicit contacts)."""

    @property
    def object_pose(self) -> _F64: ...
    @property
    def auto(self) -> bool: ...
    @property
    def contact_fingers(self) -> _I64: ...
    @property
    def contact_points(self) -> _F64: ...
    @property
    def contact_normals(self) -> _F64: ...

@final
class Scene:
    """A validated task from a scene file (TOML). Read-only."""

    @staticmethod
    def load(path: _Path) -> Scene:
        """Loads a scene file; ``SceneError`` (with file, line, column or field) when invalid,
        ``FileNotFoundError`` when missing."""
    @staticmethod
    def from_toml(text: str, path: Optional[_Path] = None) -> Scene:
        """Builds a scene from TOML text; ``path`` names it and anchors relative paths."""
    @staticmethod
    def resolve(name: str) -> Path:
        """The scene file a name or path designates, as `dex` resolves it: the path as given,
        else `scenes/NAME[.toml]` under the current directory, then under `$DEXCORE_SCENES`,
        then the bundled scenes. Raises `FileNotFoundError` naming the places looked in."""
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> Optional[str]: ...
    @property
    def file(self) -> Path: ...
    @property
    def hand(self) -> Hand: ...
    @property
    def object(self) -> SceneObject: ...
    @property
    def obstacles(self) -> List[Body]: ...
    @property
    def contact_model(self) -> Dict[str, Any]: ...
    @property
    def start(self) -> Endpoint: ...
    @property
    def goal(self) -> Endpoint: ...
    @property
    def planner(self) -> Dict[str, Any]: ...

@final
class Grasp:
    """A whole-hand grasp: object pose, contacts per finger, joints."""

    @property
    def object_pose(self) -> _F64: ...
    @property
    def joints(self) -> _F64:
        """``(fingers, dof)``."""
    @property
    def holding(self) -> _Bool: ...
    @property
    def points(self) -> _F64:
        """``(fingers, 3)`` object-frame points, NaN for free fingers."""
    @property
    def normals(self) -> _F64: ...
    @property
    def force_closure(self) -> bool: ...
    @property
    def epsilon(self) -> float: ...

def force_closure(
    points: _ArrayLike,
    normals: _ArrayLike,
    mu: float,
    cone_edges: int = 8,
    model: str = "point_friction",
    mu_t: float = 0.0,
    centre: Optional[_ArrayLike] = None,
    torque_scale: Optional[float] = None,
) -> Tuple[bool, float]:
    """``(force_closure, epsilon)`` of contacts ``(n, 3)`` with outward normals ``(n, 3)``;
    torques about ``centre`` (default origin) divided by ``torque_scale`` (default the
    farthest contact's distance from ``centre``)."""

def sample_grasps(
    scene: Scene,
    pose: Optional[_ArrayLike] = None,
    n: int = 1,
    seed: int = 0,
    attempts: Optional[int] = None,
) -> List[Grasp]:
    """Up to ``n`` valid all-finger grasps sampled as the planner does (at ``pose``, or at
    random poses in reach); at most ``attempts`` attempts (default 5000 per grasp)."""

def endpoint_grasp(scene: Scene, which: str = "start", seed: Optional[int] = None) -> Grasp:
    """The grasp a solve with ``seed`` starts (``"start"``) or ends (``"goal"``) with; an
    ``auto`` goal asks only for the pose, and the regrasp reduction may end the plan on another
    valid grasp there (``solve(keep_regrasps=True)`` ends on this one)."""

@final
class Violation:
    """One broken rule of the trajectory format."""

    @property
    def waypoint(self) -> Optional[int]: ...
    @property
    def rule(self) -> int: ...
    @property
    def rule_name(self) -> str: ...
    @property
    def message(self) -> str: ...
    @property
    def amount(self) -> Optional[float]: ...

@final
class Trajectory:
    """A ``dexcore-trajectory/1`` file in memory."""

    @staticmethod
    def load(path: _Path) -> Trajectory: ...
    @staticmethod
    def from_json(text: str, path: Optional[_Path] = None) -> Trajectory: ...
    def to_json(self, path: _Path) -> None: ...
    def dumps(self) -> str: ...
    def verify(self) -> List[Violation]:
        """Every violation of the format's rules (empty when valid)."""
    @property
    def format(self) -> str: ...
    @property
    def scene(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def solved(self) -> bool: ...
    @property
    def stats(self) -> Dict[str, Any]: ...
    @property
    def contact_model(self) -> Dict[str, Any]: ...
    @property
    def start_pose(self) -> _F64: ...
    @property
    def goal_pose(self) -> _F64: ...
    @property
    def object(self) -> Dict[str, Any]:
        """``{"vertices", "triangles", "centre"}`` (object frame)."""
    @property
    def obstacles(self) -> List[Dict[str, Any]]:
        """``[{"vertices", "triangles", "pose"}]``."""
    @property
    def palm(self) -> Dict[str, Any]: ...
    @property
    def fingers(self) -> List[Dict[str, Any]]:
        """``[{"links": [{"vertices", "triangles"}], "tip_link", "tip_radius", "joint_limits", "tip_centre",
        "velocity_limits"}]``."""
    @property
    def object_poses(self) -> _F64:
        """``(N, 7)``."""
    @property
    def joints(self) -> _F64:
        """``(N, fingers, dof)``."""
    @property
    def contact_mask(self) -> _Bool:
        """``(N, fingers)``."""
    @property
    def contact_points(self) -> _F64:
        """``(N, fingers, 3)``, NaN for free fingers."""
    @property
    def contact_normals(self) -> _F64: ...
    @property
    def link_poses(self) -> _F64:
        """``(N, fingers, links, 7)``."""
    @property
    def segment_index(self) -> _I64: ...
    @property
    def moving_finger(self) -> _I64: ...
    @property
    def segment_kinds(self) -> List[str]: ...
    @property
    def segments(self) -> List[Dict[str, Any]]: ...
    @property
    def times(self) -> Optional[_F64]:
        """``(N,)`` time stamps (s), None when the file has none."""
    @property
    def quality(self) -> Optional[Dict[str, Any]]:
        """``stats["quality"]``, None when absent."""
    def __len__(self) -> int: ...

@final
class Solution:
    """The result of a solve; arrays have one row per waypoint (as the trajectory file)."""

    @property
    def solved(self) -> bool: ...
    @property
    def status(self) -> str:
        """``"solved"``, ``"no_solution_within_limits"`` or ``"interrupted"``."""
    @property
    def seed(self) -> int: ...
    @property
    def stats(self) -> Dict[str, Any]: ...
    @property
    def object_poses(self) -> _F64: ...
    @property
    def joints(self) -> _F64: ...
    @property
    def contact_mask(self) -> _Bool: ...
    @property
    def contact_points(self) -> _F64: ...
    @property
    def contact_normals(self) -> _F64: ...
    @property
    def link_poses(self) -> _F64: ...
    @property
    def segment_index(self) -> _I64: ...
    @property
    def moving_finger(self) -> _I64: ...
    @property
    def segment_kinds(self) -> List[str]: ...
    @property
    def segments(self) -> List[Dict[str, Any]]: ...
    @property
    def quality(self) -> Optional[Dict[str, Any]]:
        """regrasps, regrasp_bound, regrasp_ratio, execution_time_s, fingertip_travel_m, ...; None when unsolved."""
    @property
    def times(self) -> Optional[_F64]:
        """``(N,)`` time stamps (s) under the hand's joint limits; None when unsolved."""
    def trajectory(self, reproducible: bool = False) -> Trajectory: ...
    def to_json(self, path: _Path, reproducible: bool = False) -> None: ...
    def verify(self) -> List[Violation]: ...
    def __len__(self) -> int: ...

@final
class Planner:
    """Plans a scene with the GS_n manipulation graph (thesis chapter 3)."""

    def __new__(
        cls,
        scene: Scene,
        seed: Optional[int] = None,
        alpha: Optional[float] = None,
        beta: Optional[float] = None,
        method: Optional[str] = None,
        time_limit: Optional[float] = None,
        node_limit: Optional[int] = None,
        threads: int = 1,
    ) -> Planner:
        """``method``: ``"gsn"`` (the thesis's), ``"classical"`` (the baseline of 4.2.1) or
        ``"general"`` (3.4, Algorithm 6); by default the scene's. ``beta``: the general
        method's, overriding the scene's (``ValueError`` for a scene planned by another method)."""
    @property
    def seed(self) -> int: ...
    @property
    def method(self) -> str: ...
    @property
    def threads(self) -> int: ...
    def solve(
        self,
        time_limit: Optional[float] = None,
        node_limit: Optional[int] = None,
        keep_regrasps: bool = False,
        optimize: Optional[float] = None,
        optimize_rounds: Optional[int] = None,
    ) -> Solution:
        """Plans with the GIL released; ``KeyboardInterrupt`` on Ctrl-C, ``SceneError`` for an
        infeasible start or goal. ``keep_regrasps=True`` keeps the decomposition's regrasps (no
        regrasp reduction; ``stats["reduction"]`` says what the reduction did).
        ``optimize=SECONDS`` keeps improving the plan that long after the first solution (at most
        ``optimize_rounds`` rounds), keeping the plan with the fewest regrasps, then the shortest
        execution time; ``stats["optimize"]`` holds the cost over time
        (:func:`dexcore.viz.plot_cost_over_time`)."""

def bench(
    scenes: Sequence[Union[Scene, _Path]],
    runs: int = 20,
    seed_base: int = 0,
    time_limit: float = 60.0,
    alpha: Union[None, float, Sequence[float]] = None,
    beta: Union[None, float, Sequence[float]] = None,
    method: Union[None, str, Sequence[str]] = None,
    threads: int = 1,
    solve_threads: int = 1,
    keep_regrasps: bool = False,
    optimize: Optional[float] = None,
    optimize_rounds: Optional[int] = None,
) -> List[Dict[str, Any]]:
    """One dict per run, the columns of ``dex bench --csv``: scene, method, alpha, beta, seed,
    solved, censored, time_s, explore_s, merge_s, decompose_s, smooth_s, nodes, components,
    transfers, regrasps, regrasp_bound, regrasp_ratio, waypoints, object_path_length,
    object_translation_m, object_rotation_rad, fingertip_travel_m, execution_time_s,
    regrasps_decomposed (before the regrasp reduction; None where it did not run), reduce_s,
    regrasps_first (the first solution's, with ``optimize``; else None), optimize_s,
    optimize_rounds (rounds that ended in time with a plan)."""

def summarize(rows: Sequence[Dict[str, Any]]) -> List[Dict[str, Any]]:
    """The tables of ``dex bench`` per scene, method, alpha and beta: runs, solved, censored,
    time_solved, time_all, nodes, regrasps, regrasps_decomposed, regrasps_first, regrasp_bound, regrasp_ratio, execution_time,
    fingertip_travel, waypoints (each ``{"min", "mean", "median", "max"}``), zero_bounds, split."""

def grasp_generation(scene: Scene, runs: int = 100, seed: int = 0, sampler: Optional[str] = None) -> Dict[str, Any]:
    """Thesis table 4.6: the cost of one random valid GS_n configuration."""
