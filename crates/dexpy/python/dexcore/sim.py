"""Physics replay of planned motions in MuJoCo (the optional extra ``dexcore[sim]``).

The planner is quasi-static: it checks that every grasp *could* hold the object (force
closure), not that a real hand driving its joints along the plan actually carries it. This
module answers the second question with a dynamics simulator:

- :func:`to_mjcf` writes an MJCF model of a scene or of a planned motion: the palm, the
  fingers as chains of hinge joints (with their limits) driven by position actuators, the
  object as a free body with a stated mass and inertia, the obstacles, and the scene's
  friction.
- :func:`replay` drives the joints along the plan, starting from the first waypoint with the
  object at its planned pose, and measures how far the simulated object strays from the
  planned one, the fingertip forces and whether the object is dropped.
- :func:`render_comparison` draws simulated and planned states side by side.
- ``python -m dexcore.sim replay FILE.json`` (and ``mjcf``) does the same from a shell.

The hand is read from the trajectory file's self-contained data (meshes and link poses,
format rule 9): each link's fixed transform and joint axis are recovered from the link poses
and joint values, so a file from any hand works; a :class:`~dexcore.Scene` is turned into
the same data through its finger kinematics.

The controller (stated in :class:`SimSettings`): every joint follows the planned value
through a position servo (gain ``kp``, joint damping), the links' own weight is compensated
(MuJoCo ``gravcomp``), and each finger holding the object is commanded a little past the
plan so that it presses with a grip force: the joint offset is ``J^T f / kp``, where ``f``
are fingertip forces inside the friction cones that balance the object's weight, each
normal force as close to ``grip_force`` as that allows. When a finger lifts off or lands, the
motion pauses for ``ramp_time`` while its force is ramped out or in. The object is never
attached to the hand: only contacts and friction carry it.

What replays of the bundled plans show: without gravity the object follows the plan's
position within millimetres, and with rolling contacts (``sphere_rolling``) its orientation
within a few degrees, while a plan with fixed contacts turns away from the plan's
orientation. Such a plan keeps each contact at one point of the object while the fingertip
turns under it, so a rigid hemispherical tip must slide ``tip_radius`` times the turn, which
friction resists. Under gravity the objects slip out of three-finger grasps during regrasps,
a finger lifted: some of these grasps balance the weight only with forces at 70-80% of the
scene's mu (sphere, box, bulb), others with 40% (pencil, box_rolling), where the soft
contacts and the compliant servos let the object creep until it falls.
"""

from __future__ import annotations

import argparse
import dataclasses
import gzip
import json
import math
import os
import sys
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import Scene, Solution, Trajectory, endpoint_grasp
from ._poses import apply_pose, quaternion_matrices

__all__ = [
    "ReplayResult",
    "SimSettings",
    "render_comparison",
    "replay",
    "to_mjcf",
]

PathLike = Union[str, "os.PathLike[str]"]
Motion = Union[Solution, Trajectory, PathLike]

GRAVITY = np.array([0.0, 0.0, -9.81])
# A link mesh is taken as a capsule when every vertex lies this close to the fitted
# capsule's surface (the exporter meshes capsules inscribed within 1e-4 m).
CAPSULE_FIT_TOLERANCE = 3e-4
# A mesh is convex when no vertex lies farther than this outside any face's plane (m).
CONVEX_TOLERANCE = 1e-6
# The share of the grip force every holding finger presses with at least.
MIN_GRIP_SHARE = 0.3
# Thickness of the prisms a non-convex static body is built from (m).
SHELL_THICKNESS = 0.002


def _mujoco() -> Any:
    """The mujoco module, or an ImportError naming the extra that provides it."""
    try:
        import mujoco  # type: ignore[import-untyped,import-not-found,unused-ignore]
    except ImportError as e:
        raise ImportError(
            "dexcore.sim needs MuJoCo: pip install 'dexcore[sim]' (or pip install 'mujoco>=3')"
        ) from e
    return mujoco


@dataclasses.dataclass(frozen=True)
class SimSettings:
    """Every number of the simulation and of the hand's controller (SI units).

    Physics: ``timestep``, ``integrator``, ``solver``, ``iterations``, friction ``cone``
    (``"elliptic"`` or ``"pyramidal"``), ``impratio`` (ratio of frictional to normal
    constraint impedance; above 1 makes contacts slip less), ``noslip_iterations``, and the
    contacts' ``solref`` / ``solimp``. Friction is the scene's ``mu`` on every geom;
    contacts are ``condim`` 3 (point contact with friction) or 4 with torsional friction
    ``mu_t`` for a soft-finger scene.

    Bodies: the object's ``density`` (kg/m^3, with the mesh volume) unless ``mass`` (kg) is
    given; its inertia follows from the mesh as a uniform solid. Links have ``link_density``.

    Controller: position servo ``kp`` (N m/rad) with joint ``damping`` (N m s/rad) and
    ``armature`` (kg m^2); ``grip_force`` (N per holding finger, default twice the object's
    weight, at least ``min_grip_force``), the commanded forces kept inside friction cones of
    ``friction_margin`` times the scene's mu where they can be, else inside the full cones;
    ``joint_speed`` (rad/s of the fastest joint between
    waypoints, when the file has no time stamps); ``settle_time`` (s, gravity ramped on at
    the first waypoint); ``ramp_time`` (s, a finger's force ramped out before it lifts and in
    after it lands).

    Drop: the object is dropped when its centre strays more than ``drop_distance`` (m) from
    the plan, or no fingertip touches it for ``drop_time`` (s).
    """

    timestep: float = 0.001
    integrator: str = "implicitfast"
    solver: str = "Newton"
    iterations: int = 100
    cone: str = "elliptic"
    impratio: float = 10.0
    noslip_iterations: int = 0
    solref: Tuple[float, float] = (0.004, 1.0)
    solimp: Tuple[float, float, float] = (0.95, 0.99, 0.001)
    density: float = 500.0
    mass: Optional[float] = None
    link_density: float = 1000.0
    kp: float = 5.0
    damping: float = 0.05
    armature: float = 1e-4
    grip_force: Optional[float] = None
    min_grip_force: float = 0.5
    joint_speed: float = 0.5
    settle_time: float = 0.3
    ramp_time: float = 0.1
    drop_distance: float = 0.02
    drop_time: float = 0.25
    friction_margin: float = 0.5

    def replace(self, **changes: Any) -> "SimSettings":
        """A copy with some settings changed."""
        return dataclasses.replace(self, **changes)


# ---------------------------------------------------------------------------------------
# Quaternions [w, x, y, z] and poses [x, y, z, qw, qx, qy, qz], vectorized over leading axes.


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ], axis=-1)


def _qconj(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])




def _qangle(q: np.ndarray) -> np.ndarray:
    """Rotation angle (rad) of unit quaternions (..., 4), in [0, pi]."""
    return 2.0 * np.arctan2(np.linalg.norm(q[..., 1:], axis=-1), np.abs(q[..., 0]))


def _scaled_axis(q: np.ndarray) -> np.ndarray:
    """Axis times angle of a unit quaternion (4,), the angle in [0, pi]."""
    q = q if q[0] >= 0 else -q
    s = float(np.linalg.norm(q[1:]))
    if s < 1e-15:
        return np.zeros(3)
    return q[1:] / s * 2.0 * math.atan2(s, q[0])


def _axis_angle_quat(axis: np.ndarray, angle: float) -> np.ndarray:
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * np.asarray(axis, float)])


def _pose_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    p = a[..., :3] + np.einsum("...ij,...j->...i", quaternion_matrices(a[..., 3:]), b[..., :3])
    return np.concatenate([p, _qmul(a[..., 3:], b[..., 3:])], axis=-1)


def _pose_inv(a: np.ndarray) -> np.ndarray:
    qi = _qconj(a[..., 3:])
    return np.concatenate([-np.einsum("...ij,...j->...i", quaternion_matrices(qi), a[..., :3]), qi], axis=-1)


# ---------------------------------------------------------------------------------------
# The hand, object and world as plain data, from a trajectory or a scene.


@dataclasses.dataclass
class _Mesh:
    vertices: np.ndarray
    triangles: np.ndarray


@dataclasses.dataclass
class _Link:
    fixed: np.ndarray  # pose (7,) of the link frame at joint value 0, in the parent link's frame
    axis: np.ndarray  # unit joint axis in the link frame
    limits: Tuple[float, float]
    mesh: _Mesh
    moves: bool  # whether the joint's axis could be recovered (the joint moved in the data)


@dataclasses.dataclass
class _Finger:
    links: List[_Link]
    tip_link: int
    tip_centre: Optional[np.ndarray]  # in the tip link's frame
    tip_radius: float


@dataclasses.dataclass
class _World:
    name: str
    palm: _Mesh
    palm_pose: np.ndarray
    obstacles: List[Tuple[_Mesh, np.ndarray]]
    object_mesh: _Mesh
    object_pose: np.ndarray  # the pose the model starts in
    fingers: List[_Finger]
    joints: np.ndarray  # (fingers, dof) the joint values the model starts in
    contact: Dict[str, Any]


def _mesh(d: Dict[str, Any]) -> _Mesh:
    return _Mesh(np.asarray(d["vertices"], float), np.asarray(d["triangles"], np.int64))


def _chain(palm_pose: np.ndarray, joints: np.ndarray, link_poses: np.ndarray,
           limits: np.ndarray, meshes: Sequence[_Mesh]) -> List[_Link]:
    """A finger's links from samples of its joint values (M, dof) and link poses (M, dof, 7).

    Format rule 9: link k relative to its parent is ``fixed * rotation(axis, q_k)``; the axis
    comes from the sample where joint k moved most from the first (as ``dex verify`` does).
    """
    links = []
    for k in range(len(meshes)):
        parent = np.broadcast_to(palm_pose, link_poses[:, 0].shape) if k == 0 else link_poses[:, k - 1]
        relative = _pose_mul(_pose_inv(parent), link_poses[:, k])
        q = joints[:, k]
        far = int(np.argmax(np.abs(q - q[0])))
        dq = float(q[far] - q[0])
        moves = abs(dq) > 1e-6
        if moves:
            turn = _qmul(_qconj(relative[0, 3:]), relative[far, 3:])
            axis = _scaled_axis(turn) / dq
            axis /= np.linalg.norm(axis)
        else:
            axis = np.array([0.0, 0.0, 1.0])
        fixed = relative[0].copy()
        fixed[3:] = _qmul(relative[0, 3:], _axis_angle_quat(axis, -float(q[0])))
        links.append(_Link(fixed, axis, (float(limits[k][0]), float(limits[k][1])), meshes[k], moves))
    return links


def _world_from_trajectory(traj: Trajectory, waypoint: int = 0) -> _World:
    palm_pose = np.asarray(traj.palm["pose"], float)
    joints, link_poses = traj.joints, traj.link_poses
    fingers = []
    for f, finger in enumerate(traj.fingers):
        meshes = [_mesh(l) for l in finger["links"]]
        dof = len(meshes)
        links = _chain(palm_pose, joints[:, f, :dof], link_poses[:, f, :dof],
                       np.asarray(finger["joint_limits"], float), meshes)
        centre = finger.get("tip_centre")
        fingers.append(_Finger(links, int(finger["tip_link"]), None if centre is None else np.asarray(centre, float),
                               float(finger["tip_radius"])))
    return _World(
        name=traj.scene,
        palm=_mesh(traj.palm),
        palm_pose=palm_pose,
        obstacles=[(_mesh(o), np.asarray(o["pose"], float)) for o in traj.obstacles],
        object_mesh=_mesh(traj.object),
        object_pose=traj.object_poses[waypoint].copy(),
        fingers=fingers,
        joints=joints[waypoint].copy(),
        contact=dict(traj.contact_model),
    )


def _world_from_scene(scene: Scene) -> _World:
    """The scene's hand, sampled through its forward kinematics, at the start grasp."""
    palm = scene.hand.palm
    palm_pose = np.asarray(palm.pose, float)
    try:
        start = endpoint_grasp(scene, "start", seed=0)
        object_pose, start_joints = np.asarray(start.object_pose, float), np.asarray(start.joints, float)
    except ValueError:
        object_pose = np.asarray(scene.start.object_pose, float)
        start_joints = np.zeros((len(scene.hand.fingers), max(f.dof for f in scene.hand.fingers)))
        for f, finger in enumerate(scene.hand.fingers):
            start_joints[f, : finger.dof] = finger.mid_range()
    fingers = []
    for f, finger in enumerate(scene.hand.fingers):
        q0 = start_joints[f, : finger.dof]
        samples = [q0] + [q0 + 0.3 * np.eye(finger.dof)[k] for k in range(finger.dof)]
        joints = np.array(samples)
        poses = np.array([finger.forward(q) for q in samples])
        meshes = [_mesh(m) for m in finger.link_meshes()]
        fingers.append(_Finger(_chain(palm_pose, joints, poses, finger.joint_limits, meshes), finger.dof - 1,
                               np.asarray(finger.tip, float), float(finger.tip_radius)))
    obj = scene.object
    return _World(
        name=scene.name,
        palm=_Mesh(np.asarray(palm.vertices, float), np.asarray(palm.triangles, np.int64)),
        palm_pose=palm_pose,
        obstacles=[(_Mesh(np.asarray(o.vertices, float), np.asarray(o.triangles, np.int64)), np.asarray(o.pose, float))
                   for o in scene.obstacles],
        object_mesh=_Mesh(np.asarray(obj.vertices, float), np.asarray(obj.triangles, np.int64)),
        object_pose=object_pose,
        fingers=fingers,
        joints=start_joints,
        contact=dict(scene.contact_model),
    )


def _trajectory(motion: Motion) -> Trajectory:
    if isinstance(motion, Trajectory):
        return motion
    if isinstance(motion, Solution):
        if not motion.solved:
            raise ValueError(f"the solution is not solved ({motion.status}): there is no motion to replay")
        return motion.trajectory()
    return Trajectory.load(motion)


def _time_stamps(motion: Motion) -> Optional[np.ndarray]:
    """The waypoints' ``t`` when the motion is a file whose every waypoint has one.

    (The in-memory Trajectory keeps only the fields dexcore knows, and ``t`` is not one.)
    """
    if isinstance(motion, (Solution, Trajectory)):
        return None
    path = Path(motion)
    opener = gzip.open if path.name.endswith(".gz") else open
    with opener(path, "rt") as f:  # type: ignore[operator]
        waypoints = json.load(f).get("waypoints", [])
    if not waypoints or any("t" not in w for w in waypoints):
        return None
    return np.array([float(w["t"]) for w in waypoints])


# ---------------------------------------------------------------------------------------
# Geometry: mass properties, capsule fits, convexity.


def mass_properties(vertices: np.ndarray, triangles: np.ndarray) -> Tuple[float, np.ndarray, np.ndarray]:
    """Volume, centre of mass and inertia tensor per unit density (about the centre of mass)
    of a closed, outward-oriented triangle mesh (divergence theorem over tetrahedra from the
    origin)."""
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    six_v = np.einsum("ij,ij->i", a, np.cross(b, c))
    volume = float(six_v.sum() / 6.0)
    if volume <= 0:
        raise ValueError("the mesh has no positive volume (open, or oriented inward)")
    s = a + b + c
    com = (six_v[:, None] * s).sum(axis=0) / (24.0 * volume)
    outer = lambda u: np.einsum("ni,nj->nij", u, u)  # noqa: E731
    second = ((six_v / 120.0)[:, None, None] * (outer(a) + outer(b) + outer(c) + outer(s))).sum(axis=0)
    inertia = np.trace(second) * np.eye(3) - second
    inertia -= volume * (float(com @ com) * np.eye(3) - np.outer(com, com))
    return volume, com, inertia


def _fit_capsule(mesh: _Mesh) -> Optional[Tuple[np.ndarray, np.ndarray, float]]:
    """``(a, b, radius)`` of the capsule (or sphere, a == b) the mesh approximates, or None."""
    v = mesh.vertices
    centre = v.mean(axis=0)
    spread = v - centre
    direction = np.linalg.svd(spread, full_matrices=False)[2][0]
    along = spread @ direction
    radius = float(np.linalg.norm(spread - np.outer(along, direction), axis=1).max())
    half = 0.5 * float(along.max() - along.min()) - radius
    if half < 1e-5:  # a sphere
        radius = float(np.linalg.norm(spread, axis=1).max())
        a = b = centre
    else:
        mid = centre + 0.5 * float(along.max() + along.min()) * direction
        a, b = mid - half * direction, mid + half * direction
    seg = b - a
    t = np.clip(((v - a) @ seg) / max(float(seg @ seg), 1e-30), 0.0, 1.0)
    distance = np.linalg.norm(v - (a + np.outer(t, seg)), axis=1)
    if np.abs(distance - radius).max() > CAPSULE_FIT_TOLERANCE:
        return None
    return a, b, radius


def _is_convex(mesh: _Mesh) -> bool:
    v, t = mesh.vertices, mesh.triangles
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    normals = np.cross(b - a, c - a)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
    for start in range(0, len(t), 512):  # (faces x vertices) in blocks
        n, p = normals[start:start + 512], a[start:start + 512]
        outside = v @ n.T - np.einsum("ij,ij->i", n, p)[None, :]
        if outside.max() > CONVEX_TOLERANCE:
            return False
    return True


def _shell_prisms(mesh: _Mesh, thickness: float = SHELL_THICKNESS) -> List[np.ndarray]:
    """A non-convex closed mesh as one thin convex prism per triangle (its face extruded
    inward), so that MuJoCo, which collides the convex hull of a mesh, keeps the cavities."""
    v, t = mesh.vertices, mesh.triangles
    prisms = []
    for tri in v[t]:
        n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
        norm = np.linalg.norm(n)
        if norm < 1e-14:
            continue
        prisms.append(np.concatenate([tri, tri - thickness * n / norm]))
    return prisms


# ---------------------------------------------------------------------------------------
# MJCF.


def _numbers(values: Any) -> str:
    return " ".join(f"{float(x):.9g}" for x in np.asarray(values, float).ravel())


def _pose_attributes(pose: np.ndarray) -> str:
    return f'pos="{_numbers(pose[:3])}" quat="{_numbers(pose[3:])}"'


def _object_mass(world: _World, settings: SimSettings) -> Tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass (object frame) and inertia about it of the object."""
    volume, com, unit_inertia = mass_properties(world.object_mesh.vertices, world.object_mesh.triangles)
    mass = settings.mass if settings.mass is not None else settings.density * volume
    return mass, com, unit_inertia * (mass / volume)


def _friction(world: _World) -> Tuple[int, str]:
    """condim and friction attribute: point contact with friction, or a soft finger's
    torsional friction mu_t (in m, as MuJoCo's torsional coefficient)."""
    mu = float(world.contact["mu"])
    if world.contact.get("kind") == "soft_finger":
        return 4, f"{mu:.9g} {float(world.contact.get('mu_t', 0.0)):.9g} 0"
    return 3, f"{mu:.9g} 0 0"


def _static_geoms(name: str, mesh: _Mesh, pose: np.ndarray, assets: List[str], rgba: str) -> List[str]:
    """Geoms of a body fixed in the world; a non-convex one as thin prisms (see _shell_prisms)."""
    pieces = [mesh.vertices] if _is_convex(mesh) else _shell_prisms(mesh)
    geoms = []
    for i, piece in enumerate(pieces):
        mesh_name = f"{name}_{i}"
        if len(pieces) == 1:
            faces = f' face="{_numbers(mesh.triangles)}"'
        else:
            faces = ""  # a prism's six points: MuJoCo takes their convex hull
        assets.append(f'    <mesh name="{mesh_name}" vertex="{_numbers(piece)}"{faces}/>')
        geoms.append(f'<geom name="{mesh_name}" type="mesh" mesh="{mesh_name}" {_pose_attributes(pose)} rgba="{rgba}"/>')
    return geoms


def _link_geom(name: str, link: _Link, assets: List[str], density: float) -> str:
    """The link's geom: a capsule or sphere when its mesh is one, else the mesh."""
    fit = _fit_capsule(link.mesh)
    if fit is None:
        assets.append(f'    <mesh name="{name}" vertex="{_numbers(link.mesh.vertices)}" face="{_numbers(link.mesh.triangles)}"/>')
        return f'<geom name="{name}" type="mesh" mesh="{name}" density="{density:.9g}" rgba="0.75 0.75 0.78 1"/>'
    a, b, radius = fit
    if np.allclose(a, b):
        return (f'<geom name="{name}" type="sphere" size="{radius:.9g}" pos="{_numbers(a)}" '
                f'density="{density:.9g}" rgba="0.75 0.75 0.78 1"/>')
    return (f'<geom name="{name}" type="capsule" size="{radius:.9g}" fromto="{_numbers(np.concatenate([a, b]))}" '
            f'density="{density:.9g}" rgba="0.75 0.75 0.78 1"/>')


def _finger_bodies(f: int, finger: _Finger, assets: List[str], settings: SimSettings, indent: int) -> List[str]:
    """Nested bodies of one finger, link k a child of link k-1 (the first, of the palm)."""
    lines: List[str] = []
    for k, link in enumerate(finger.links):
        pad = " " * (indent + 2 * k)
        lines.append(f'{pad}<body name="f{f}_l{k}" {_pose_attributes(link.fixed)} gravcomp="1">')
        lo, hi = link.limits
        lines.append(f'{pad}  <joint name="f{f}_j{k}" type="hinge" axis="{_numbers(link.axis)}" range="{lo:.9g} {hi:.9g}"/>')
        lines.append(f"{pad}  " + _link_geom(f"f{f}_l{k}", link, assets, settings.link_density))
    for k in reversed(range(len(finger.links))):
        lines.append(" " * (indent + 2 * k) + "</body>")
    return lines


def _mjcf(world: _World, settings: SimSettings) -> str:
    assets: List[str] = []
    condim, friction = _friction(world)
    mass, com, inertia = _object_mass(world, settings)
    full_inertia = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
    body: List[str] = []
    body.append('    <light pos="0 -0.3 0.6" dir="0 0.4 -0.8" directional="true"/>')
    body.append(f'    <body name="palm" {_pose_attributes(world.palm_pose)}>')
    body += ["      " + g for g in _static_geoms("palm", world.palm, np.array([0, 0, 0, 1.0, 0, 0, 0]), assets, "0.45 0.45 0.48 1")]
    for f, finger in enumerate(world.fingers):
        body += _finger_bodies(f, finger, assets, settings, indent=6)
    body.append("    </body>")
    for i, (mesh, pose) in enumerate(world.obstacles):
        body += ["    " + g for g in _static_geoms(f"obstacle{i}", mesh, pose, assets, "0.8 0.6 0.35 1")]
    assets.append(f'    <mesh name="object" vertex="{_numbers(world.object_mesh.vertices)}" '
                  f'face="{_numbers(world.object_mesh.triangles)}"/>')
    body.append(f'    <body name="object" {_pose_attributes(world.object_pose)}>')
    body.append('      <freejoint name="object"/>')
    body.append(f'      <inertial pos="{_numbers(com)}" mass="{mass:.9g}" fullinertia="{_numbers(full_inertia)}"/>')
    body.append('      <geom name="object" type="mesh" mesh="object" rgba="0.55 0.7 0.9 1"/>')
    body.append("    </body>")
    excludes = []
    actuators = []
    for f, finger in enumerate(world.fingers):
        excludes.append(f'    <exclude body1="palm" body2="f{f}_l0"/>')
        for k in range(1, len(finger.links)):
            excludes.append(f'    <exclude body1="f{f}_l{k - 1}" body2="f{f}_l{k}"/>')
        for k in range(len(finger.links)):
            actuators.append(f'    <position name="f{f}_a{k}" joint="f{f}_j{k}" kp="{settings.kp:.9g}"/>')
    qpos = np.concatenate([_joint_vector(world, world.joints), world.object_pose])
    ctrl = _joint_vector(world, world.joints)
    s = settings
    return "\n".join([
        f'<mujoco model="dexcore-{world.name}">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{s.timestep:.9g}" integrator="{s.integrator}" solver="{s.solver}" '
        f'iterations="{s.iterations}" cone="{s.cone}" impratio="{s.impratio:.9g}" '
        f'noslip_iterations="{s.noslip_iterations}" gravity="{_numbers(GRAVITY)}"/>',
        '  <default>',
        f'    <geom condim="{condim}" friction="{friction}" solref="{_numbers(s.solref)}" solimp="{_numbers(s.solimp)}"/>',
        f'    <joint damping="{s.damping:.9g}" armature="{s.armature:.9g}"/>',
        '    <position ctrllimited="false"/>',
        '  </default>',
        '  <asset>', *assets, '  </asset>',
        '  <worldbody>', *body, '  </worldbody>',
        '  <contact>', *excludes, '  </contact>',
        '  <actuator>', *actuators, '  </actuator>',
        '  <keyframe>',
        f'    <key name="start" qpos="{_numbers(qpos)}" ctrl="{_numbers(ctrl)}"/>',
        '  </keyframe>',
        '</mujoco>',
        "",
    ])


def _joint_vector(world: _World, joints: np.ndarray) -> np.ndarray:
    """Joint values (fingers, dof) flattened in the model's joint order."""
    return np.concatenate([joints[f, : len(finger.links)] for f, finger in enumerate(world.fingers)])


def to_mjcf(source: Union[Scene, Motion], settings: Optional[SimSettings] = None, waypoint: int = 0,
            **changes: Any) -> str:
    """An MJCF model (XML text) of a scene or of a planned motion.

    ``source`` is a :class:`~dexcore.Scene` (the hand at the start grasp of seed 0) or a
    solved :class:`~dexcore.Solution`, a :class:`~dexcore.Trajectory` or a trajectory
    file (the state at ``waypoint``). Bodies: ``palm`` (static, the fingers its children),
    ``f{F}_l{K}`` (finger F's link K, hinge ``f{F}_j{K}`` with the joint limits, position
    actuator ``f{F}_a{K}``), ``object`` (free joint ``object``, mass and inertia as
    :class:`SimSettings` states), obstacles as static geoms ``obstacle{I}_{J}``. The keyframe
    ``start`` holds the state. Settings are ``settings`` with ``changes`` applied.
    """
    settings = (settings or SimSettings()).replace(**changes)
    if isinstance(source, Scene):
        return _mjcf(_world_from_scene(source), settings)
    return _mjcf(_world_from_trajectory(_trajectory(source), waypoint), settings)


# ---------------------------------------------------------------------------------------
# The controller's targets.


def _nnls(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """argmin ||a x - b|| over x >= 0 (Lawson and Hanson's active-set method)."""
    n = a.shape[1]
    tol = 1e-10 * float(np.abs(a).max()) * max(float(np.abs(b).max()), 1.0)
    x = np.zeros(n)
    free = np.zeros(n, bool)
    gradient = a.T @ (b - a @ x)
    for _ in range(10 * n):
        if free.all() or gradient[~free].max() <= tol:
            break
        free[int(np.argmax(np.where(free, -np.inf, gradient)))] = True
        while True:
            z = np.zeros(n)
            z[free] = np.linalg.lstsq(a[:, free], b, rcond=None)[0]
            if (z[free] > tol).all():
                x = z
                break
            blocked = free & (z <= tol)
            step = float(np.min(x[blocked] / (x[blocked] - z[blocked])))
            x = x + step * (z - x)
            free &= x > tol
            x[~free] = 0.0
        gradient = a.T @ (b - a @ x)
    return x


def _grip_forces(points: np.ndarray, normals: np.ndarray, com: np.ndarray, weight: np.ndarray,
                 grip: float, mu: float, edges: int = 8) -> np.ndarray:
    """Fingertip forces (k, 3) on the object, world frame, that balance its ``weight`` (a
    force at ``com``) inside friction cones of coefficient ``mu`` (linearized with
    ``edges`` edges), each normal part at least ``MIN_GRIP_SHARE * grip`` and as close to
    ``grip`` as that allows: non-negative least squares over the cone edges on top of that
    minimum, equilibrium weighted 100 times the grip."""
    k = len(points)
    angles = 2 * np.pi * np.arange(edges) / edges
    columns = []
    for n in normals:
        t1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        columns.append(-n[None, :] + mu * (np.cos(angles)[:, None] * t1 + np.sin(angles)[:, None] * t2))
    cone = np.stack(columns)  # (k, edges, 3): unit normal part each
    wrench = np.zeros((6, k * edges))
    for j, r in enumerate(points - com):
        wrench[:3, j * edges:(j + 1) * edges] = cone[j].T
        wrench[3:, j * edges:(j + 1) * edges] = np.cross(r, cone[j]).T
    normal_part = np.kron(np.eye(k), np.ones((1, edges)))
    floor = -MIN_GRIP_SHARE * grip * normals  # a pure normal push each finger keeps
    floor_wrench = np.concatenate([floor.sum(axis=0), np.cross(points - com, floor).sum(axis=0)])
    scale = 1.0 / max(grip, 1e-9)
    a = np.vstack([100.0 * scale * wrench, scale * normal_part])
    b = np.concatenate([-100.0 * scale * (np.concatenate([weight, np.zeros(3)]) + floor_wrench),
                        np.full(k, 1.0 - MIN_GRIP_SHARE)])
    coefficients = _nnls(a, b).reshape(k, edges)
    return floor + np.einsum("ke,kei->ki", coefficients, cone)


def _balanced_forces(points: np.ndarray, normals: np.ndarray, com: np.ndarray, weight: np.ndarray,
                     grip: float, mu: float, margin: float) -> np.ndarray:
    """:func:`_grip_forces` in cones of ``margin * mu``, or of ``mu`` itself where the
    narrower cones cannot balance the weight."""
    forces = _grip_forces(points, normals, com, weight, grip, margin * mu)
    if np.abs(forces.sum(axis=0) + weight).max() > 1e-3 * max(grip, 1e-9):
        forces = _grip_forces(points, normals, com, weight, grip, 0.999 * mu)
    return forces


class _Targets:
    """Joint targets of the servo per waypoint: the planned joints plus the offset that makes
    each holding finger press with its grip force."""

    def __init__(self, world: _World, traj: Trajectory, mass: float, com: np.ndarray, settings: SimSettings,
                 gravity: bool):
        self.world = world
        self.joints = traj.joints
        self.link_poses = traj.link_poses
        self.object_poses = traj.object_poses
        self.points = traj.contact_points
        self.normals = traj.contact_normals
        self.mask = traj.contact_mask
        self.com = com
        self.weight = mass * GRAVITY if gravity else np.zeros(3)
        self.kp = settings.kp
        self.mu, self.margin = float(world.contact["mu"]), settings.friction_margin
        self.cache: Dict[Tuple[bytes, bytes, bytes], np.ndarray] = {}
        grip = settings.grip_force if settings.grip_force is not None else 2.0 * mass * float(np.linalg.norm(GRAVITY))
        self.grip = max(grip, settings.min_grip_force)

    def forces(self, i: int, held: np.ndarray) -> np.ndarray:
        """Forces (fingers, 3) of the fingers ``held`` on the object at waypoint ``i``."""
        out = np.zeros((len(self.world.fingers), 3))
        fingers = np.flatnonzero(held)
        if len(fingers) == 0:
            return out
        # Regrasps keep the object and the other contacts still: one solve serves them all.
        key = (held.tobytes(), self.object_poses[i].tobytes(), self.points[i, fingers].tobytes())
        if key in self.cache:
            return self.cache[key].copy()
        pose = self.object_poses[i]
        rot = quaternion_matrices(pose[3:])
        points = self.points[i, fingers] @ rot.T + pose[:3]
        normals = self.normals[i, fingers] @ rot.T
        out[fingers] = _balanced_forces(points, normals, rot @ self.com + pose[:3], self.weight, self.grip,
                                        self.mu, self.margin)
        self.cache[key] = out.copy()
        return out

    def ctrl(self, i: int, held: Optional[np.ndarray] = None) -> np.ndarray:
        """The actuators' targets at waypoint ``i`` with the fingers ``held`` pressing
        (default: those the plan has holding)."""
        held = self.mask[i] if held is None else held
        forces = self.forces(i, held)
        pose = self.object_poses[i]
        rot = quaternion_matrices(pose[3:])
        target = self.joints[i].copy()
        for f in np.flatnonzero(held):
            links = self.world.fingers[f].links
            point = rot @ self.points[i, f] + pose[:3]
            for k, link in enumerate(links):
                lp = self.link_poses[i, f, k]
                axis = quaternion_matrices(lp[3:]) @ link.axis
                column = np.cross(axis, point - lp[:3])
                target[f, k] += float(column @ forces[f]) / self.kp
        return _joint_vector(self.world, target)


def _waypoint_durations(traj: Trajectory, stamps: Optional[np.ndarray], settings: SimSettings,
                        speed: Optional[float]) -> np.ndarray:
    """Seconds from each waypoint to the next (N - 1): the file's time stamps when it has
    them and no ``speed`` is given, else the fastest joint's change at ``speed`` rad/s."""
    if stamps is not None and speed is None:
        return np.maximum(np.diff(stamps), settings.timestep)
    joint_speed = speed if speed is not None else settings.joint_speed
    steps = np.nan_to_num(np.abs(np.diff(traj.joints, axis=0))).reshape(len(traj) - 1, -1).max(axis=1)
    return np.maximum(steps / joint_speed, settings.timestep)


def _schedule(targets: _Targets, durations: np.ndarray, settings: SimSettings) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Knot times, actuator targets at the knots (linear in between) and, per waypoint, the
    time at which it is reached. The motion pauses ``ramp_time`` before a finger lifts off
    (its force ramped out) and after one lands (ramped in)."""
    mask = targets.mask
    times = [0.0, settings.settle_time]
    ctrls = [targets.ctrl(0), targets.ctrl(0)]
    reached = [settings.settle_time]
    t = settings.settle_time
    for i in range(1, len(mask)):
        common = mask[i - 1] & mask[i]
        if (mask[i - 1] & ~mask[i]).any():  # a finger lifts: ramp its force out first
            t += settings.ramp_time
            times.append(t)
            ctrls.append(targets.ctrl(i - 1, common))
        t += float(durations[i - 1])
        times.append(t)
        ctrls.append(targets.ctrl(i, common))
        if (~mask[i - 1] & mask[i]).any():  # a finger lands: ramp its force in
            t += settings.ramp_time
            times.append(t)
            ctrls.append(targets.ctrl(i))
        reached.append(t)
    return np.array(times), np.array(ctrls), np.array(reached)


# ---------------------------------------------------------------------------------------
# Replay.


@dataclasses.dataclass
class ReplayResult:
    """A simulated replay, one row per waypoint of the plan.

    - ``times`` (N,): simulated seconds at which each waypoint was reached (after the
      settling at the start).
    - ``object_poses`` (N, 7) ``[x, y, z, qw, qx, qy, qz]``: simulated; ``planned_poses``
      the plan's.
    - ``position_error_mm`` (N,): distance between the simulated and the planned object
      centre (the mesh's centroid); ``angle_error_deg`` (N,): angle of the rotation between
      the simulated and the planned orientation.
    - ``contact_forces`` (N, fingers): normal force (N) of each fingertip on the object.
    - ``link_poses`` (N, fingers, links, 7): simulated link poses; ``qpos`` (N, nq): the
      MuJoCo state's positions (hinges, then the object's free joint), for rendering
      with the model of :func:`to_mjcf`.
    - ``dropped``: whether the object left the hand (see :class:`SimSettings`), and
      ``dropped_at``, the first waypoint at which it did (None if never).
    - ``settings``, ``scene``, ``steps`` (physics steps), ``wall_s`` (seconds it took).
    """

    scene: str
    times: np.ndarray
    object_poses: np.ndarray
    planned_poses: np.ndarray
    position_error_mm: np.ndarray
    angle_error_deg: np.ndarray
    contact_forces: np.ndarray
    link_poses: np.ndarray
    qpos: np.ndarray
    dropped: bool
    dropped_at: Optional[int]
    settings: SimSettings
    steps: int
    wall_s: float

    @property
    def max_position_error_mm(self) -> float:
        return float(self.position_error_mm.max())

    @property
    def max_angle_error_deg(self) -> float:
        return float(self.angle_error_deg.max())

    def summary(self) -> Dict[str, Any]:
        """The headline numbers as a dict (JSON-ready)."""
        return {
            "scene": self.scene,
            "waypoints": int(len(self.times)),
            "simulated_s": float(self.times[-1]),
            "steps": self.steps,
            "wall_s": round(self.wall_s, 3),
            "max_position_error_mm": round(self.max_position_error_mm, 3),
            "final_position_error_mm": round(float(self.position_error_mm[-1]), 3),
            "max_angle_error_deg": round(self.max_angle_error_deg, 3),
            "final_angle_error_deg": round(float(self.angle_error_deg[-1]), 3),
            "max_contact_force_n": round(float(self.contact_forces.max()), 3),
            "dropped": self.dropped,
            "dropped_at": self.dropped_at,
        }


class _Probe:
    """Reads the simulated state: object pose, link poses, fingertip forces on the object."""

    def __init__(self, mujoco: Any, model: Any, world: _World):
        self.mujoco, self.model = mujoco, model
        name = lambda kind, n: mujoco.mj_name2id(model, kind, n)  # noqa: E731
        self.object_body = name(mujoco.mjtObj.mjOBJ_BODY, "object")
        self.object_geom = name(mujoco.mjtObj.mjOBJ_GEOM, "object")
        self.qadr = int(model.jnt_qposadr[name(mujoco.mjtObj.mjOBJ_JOINT, "object")])
        self.links = [[name(mujoco.mjtObj.mjOBJ_BODY, f"f{f}_l{k}") for k in range(len(finger.links))]
                      for f, finger in enumerate(world.fingers)]
        self.tip_finger = {body[finger.tip_link]: f for f, (body, finger) in enumerate(zip(self.links, world.fingers))}
        self.wrench = np.zeros(6)

    def object_pose(self, data: Any) -> np.ndarray:
        return np.array(data.qpos[self.qadr:self.qadr + 7])

    def link_poses(self, data: Any, out: np.ndarray) -> None:
        for f, bodies in enumerate(self.links):
            for k, b in enumerate(bodies):
                out[f, k, :3] = data.xpos[b]
                out[f, k, 3:] = data.xquat[b]

    def tip_forces(self, data: Any, out: np.ndarray) -> None:
        out[:] = 0.0
        for i in range(data.ncon):
            c = data.contact[i]
            if c.geom1 == self.object_geom:
                other = c.geom2
            elif c.geom2 == self.object_geom:
                other = c.geom1
            else:
                continue
            f = self.tip_finger.get(int(self.model.geom_bodyid[other]))
            if f is None:
                continue
            self.mujoco.mj_contactForce(self.model, data, i, self.wrench)
            out[f] += abs(self.wrench[0])


def _errors(world: _World, simulated: np.ndarray, planned: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Centre distance (mm) and rotation angle (deg) between simulated and planned poses."""
    centre = _centroid(world)
    sim_centre = np.einsum("nij,j->ni", quaternion_matrices(simulated[:, 3:]), centre) + simulated[:, :3]
    plan_centre = np.einsum("nij,j->ni", quaternion_matrices(planned[:, 3:]), centre) + planned[:, :3]
    position = 1000.0 * np.linalg.norm(sim_centre - plan_centre, axis=1)
    angle = np.degrees(_qangle(_qmul(_qconj(planned[:, 3:]), simulated[:, 3:])))
    return position, angle


def _centroid(world: _World) -> np.ndarray:
    return mass_properties(world.object_mesh.vertices, world.object_mesh.triangles)[1]


def replay(motion: Motion, speed: Optional[float] = None, gravity: bool = True,
           settings: Optional[SimSettings] = None, **changes: Any) -> ReplayResult:
    """Simulates the plan in MuJoCo and compares the object's motion with the planned one.

    ``motion`` is a solved :class:`~dexcore.Solution`, a :class:`~dexcore.Trajectory` or a
    trajectory file. The joints follow the waypoints at the file's time stamps ``t`` when
    it has them (and ``speed`` is None), else with the fastest joint moving at ``speed``
    rad/s (default ``settings.joint_speed``) between consecutive waypoints. The simulation
    starts at the first waypoint with the object at its planned pose; gravity (if
    ``gravity``) is ramped on over ``settle_time`` with the hand holding still. Settings are
    ``settings`` with ``changes`` applied (``replay(sol, kp=8.0)``).
    """
    import time as _time

    mujoco = _mujoco()
    settings = (settings or SimSettings()).replace(**changes)
    started = _time.perf_counter()
    traj = _trajectory(motion)
    if len(traj) < 2:
        raise ValueError(f"{traj.scene}: the motion has {len(traj)} waypoints; a replay needs two or more")
    world = _world_from_trajectory(traj)
    model = mujoco.MjModel.from_xml_string(_mjcf(world, settings))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mass, com, _ = _object_mass(world, settings)
    targets = _Targets(world, traj, mass, com, settings, gravity)
    durations = _waypoint_durations(traj, _time_stamps(motion), settings, speed)
    knots, ctrls, reached = _schedule(targets, durations, settings)
    data.ctrl[:] = ctrls[0]

    n, fingers = len(traj), len(world.fingers)
    links = max(len(f.links) for f in world.fingers)
    probe = _Probe(mujoco, model, world)
    object_poses = np.zeros((n, 7))
    forces = np.zeros((n, fingers))
    link_poses = np.full((n, fingers, links, 7), np.nan)
    qpos = np.zeros((n, model.nq))
    step_of = np.rint(reached / settings.timestep).astype(np.int64)
    total = int(step_of[-1])
    step_times = np.arange(total + 1) * settings.timestep
    ctrl_steps = np.stack([np.interp(step_times, knots, ctrls[:, j]) for j in range(ctrls.shape[1])], axis=1)
    held_since = 0.0
    dropped_at: Optional[int] = None
    planned = traj.object_poses
    centre = _centroid(world)
    waypoint = 0
    settle_steps = int(round(settings.settle_time / settings.timestep))
    for step in range(total + 1):
        t = step * settings.timestep
        if step <= settle_steps:
            model.opt.gravity[:] = GRAVITY * (step / max(settle_steps, 1) if gravity else 0.0)
        data.ctrl[:] = ctrl_steps[step]
        while waypoint < n and step_of[waypoint] == step:
            object_poses[waypoint] = probe.object_pose(data)
            probe.tip_forces(data, forces[waypoint])
            probe.link_poses(data, link_poses[waypoint])
            qpos[waypoint] = data.qpos
            if dropped_at is None:
                if forces[waypoint].any():
                    held_since = t
                sim_c = apply_pose(object_poses[waypoint], centre[None, :])[0]
                plan_c = apply_pose(planned[waypoint], centre[None, :])[0]
                if np.linalg.norm(sim_c - plan_c) > settings.drop_distance or t - held_since > settings.drop_time:
                    dropped_at = waypoint
            waypoint += 1
        if step < total:
            mujoco.mj_step(model, data)
    position, angle = _errors(world, object_poses, planned)
    return ReplayResult(
        scene=traj.scene, times=reached, object_poses=object_poses, planned_poses=planned.copy(),
        position_error_mm=position, angle_error_deg=angle, contact_forces=forces, link_poses=link_poses, qpos=qpos,
        dropped=dropped_at is not None, dropped_at=dropped_at, settings=settings, steps=total,
        wall_s=_time.perf_counter() - started,
    )


# ---------------------------------------------------------------------------------------
# Pictures and the command line.


def render_comparison(result: ReplayResult, motion: Motion, path: PathLike, waypoints: Optional[Sequence[int]] = None,
                      panel_size: float = 3.0, dpi: int = 100, elev: float = 18.0, azim: float = -60.0) -> Path:
    """Draws simulated states (top row) above the planned keyframes (bottom row) at
    ``waypoints`` (default: the waypoint of largest position error and the last one), with
    matplotlib as :mod:`dexcore.viz` draws (MuJoCo's renderer needs an OpenGL context,
    which a headless machine often lacks). Returns the path written."""
    from . import viz

    import matplotlib.pyplot as plt

    traj = _trajectory(motion)
    if waypoints is None:
        worst = int(np.argmax(result.position_error_mm))
        waypoints = sorted({worst, len(traj) - 1})
    obj = traj.object
    links = [f["links"] for f in traj.fingers]
    captions = [f"simulated, waypoint {i}: {result.position_error_mm[i]:.1f} mm, {result.angle_error_deg[i]:.1f} deg"
                for i in range(len(traj))]
    simulated = viz._Scene(traj.scene, obj, obj["centre"], traj.palm, traj.obstacles, links, result.object_poses,
                           result.link_poses, np.zeros_like(traj.contact_mask), traj.contact_points,
                           traj.moving_finger, traj.segment_index, traj.segment_kinds, captions)
    planned = viz._Scene.from_trajectory(traj)
    planned.bounds = simulated.bounds = (np.minimum(planned.bounds[0], simulated.bounds[0]),
                                         np.maximum(planned.bounds[1], simulated.bounds[1]))
    cols = len(waypoints)
    fig = plt.figure(figsize=(panel_size * cols, 2 * panel_size + 0.4))
    try:
        for c, i in enumerate(waypoints):
            for row, scene in enumerate((simulated, planned)):
                ax = fig.add_subplot(2, cols, row * cols + c + 1, projection="3d", computed_zorder=False)
                viz._draw(ax, scene, i, elev, azim)
                if row == 1:
                    ax.set_title("planned, " + scene.caption(i), fontsize=8)
        fig.suptitle(f"{traj.scene}: MuJoCo replay (top) against the plan (bottom)", fontsize=10)
        fig.tight_layout()
        out = Path(path)
        fig.savefig(out, dpi=dpi)
    finally:
        plt.close(fig)
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dexcore.sim", description="MuJoCo model and replay of a plan.")
    commands = parser.add_subparsers(dest="command", required=True)
    rep = commands.add_parser("replay", help="replay a trajectory file under gravity and print the deviations")
    rep.add_argument("file", help="a dexcore-trajectory/1 file")
    rep.add_argument("--speed", type=float, default=None, help="joint speed, rad/s (default: the file's t, else 0.5)")
    rep.add_argument("--no-gravity", action="store_true")
    rep.add_argument("--json", default=None, help="also write the per-waypoint results as JSON")
    rep.add_argument("--picture", default=None, help="also draw simulated against planned states (PNG)")
    mj = commands.add_parser("mjcf", help="write the MJCF model of a trajectory file or a scene")
    mj.add_argument("file", help="a trajectory file (.json) or a scene file (.toml)")
    mj.add_argument("-o", "--out", default=None, help="output file (default: standard output)")
    args = parser.parse_args(argv)
    if args.command == "mjcf":
        source: Union[Scene, Motion] = Scene.load(args.file) if str(args.file).endswith(".toml") else args.file
        text = to_mjcf(source)
        if args.out:
            Path(args.out).write_text(text)
        else:
            sys.stdout.write(text)
        return 0
    result = replay(args.file, speed=args.speed, gravity=not args.no_gravity)
    print(json.dumps(result.summary(), indent=2))
    if args.json:
        per_waypoint = {
            "summary": result.summary(), "settings": dataclasses.asdict(result.settings),
            "times": result.times.tolist(), "object_poses": result.object_poses.tolist(),
            "position_error_mm": result.position_error_mm.tolist(), "angle_error_deg": result.angle_error_deg.tolist(),
            "contact_forces": result.contact_forces.tolist(),
        }
        Path(args.json).write_text(json.dumps(per_waypoint))
    if args.picture:
        render_comparison(result, args.file, args.picture)
    return 0


if __name__ == "__main__":
    sys.exit(main())
