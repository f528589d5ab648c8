"""Pictures of what the planner did (matplotlib, Agg backend; meshcat optional).

- :func:`render_keyframes`: a strip of keyframes like thesis figures 4.5-4.13: palm,
  fingers, object and obstacles, the contact points, the lifted finger highlighted.
- :func:`render_grasps`: grasps of a scene (sampled, or the start and goal) drawn alike.
- :func:`animate`: the whole motion as a GIF (or MP4 when ffmpeg is present), optionally
  played in real time from the waypoints' time stamps.
- :func:`plot_timeline`: per finger, its holds and regrasps against time (from
  :func:`timeline_bars`).
- :func:`plot_alpha_sweep`: solve time, nodes and success against alpha (figures 4.14-4.16).
- :func:`plot_beta_sweep`: the same against beta, the general method's (Algorithm 6).
- :func:`plot_bench`: time distributions per scene and method from :func:`dexcore.bench`.
- :func:`show`: the motion in a live meshcat viewer, when meshcat is installed.

Everything is drawn from the trajectory file's data (meshes, link poses, contacts), so a
:class:`~dexcore.Solution`, a :class:`~dexcore.Trajectory` and the path of a trajectory
file all work. Meshes are simplified for drawing (vertex clustering), and long motions are
subsampled: a strip shows ``n`` keyframes, an animation at most ``frames`` frames.
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Set, Tuple, Union

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import animation  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # type: ignore[import-untyped,import-not-found,unused-ignore]  # noqa: E402

from . import Grasp, Scene, Solution, Trajectory  # noqa: E402
from ._poses import apply_pose, quaternion_matrices  # noqa: E402

__all__ = [
    "animate",
    "keyframe_indices",
    "frame_indices",
    "frame_indices_in_time",
    "plot_timeline",
    "plot_cost_over_time",
    "cost_curve",
    "plot_alpha_sweep",
    "plot_beta_sweep",
    "plot_bench",
    "render_grasps",
    "render_keyframes",
    "show",
    "simplify_mesh",
    "timeline_bars",
]

PathLike = Union[str, "os.PathLike[str]"]
Motion = Union[Solution, Trajectory, PathLike]

# Colours (RGB): bodies, the lifted finger, contacts.
OBJECT_COLOUR = np.array([0.55, 0.70, 0.90])
OBJECT_DARK = np.array([0.25, 0.40, 0.70])
PALM_COLOUR = np.array([0.45, 0.45, 0.48])
OBSTACLE_COLOUR = np.array([0.80, 0.60, 0.35])
FINGER_COLOUR = np.array([0.72, 0.72, 0.75])
LIFTED_COLOUR = np.array([0.90, 0.25, 0.15])
CONTACT_COLOUR = "#c0142b"
# Light direction for the flat shading (world frame).
LIGHT = np.array([0.4, -0.5, 0.77]) / np.linalg.norm([0.4, -0.5, 0.77])
# Most triangles drawn per body kind after simplification.
OBJECT_TRIANGLES = 700
PALM_TRIANGLES = 250
OBSTACLE_TRIANGLES = 300
LINK_TRIANGLES = 90


def _trajectory(motion: Motion) -> Trajectory:
    """A Trajectory from a Solution, a Trajectory or a file path."""
    if isinstance(motion, Trajectory):
        return motion
    if isinstance(motion, Solution):
        if not motion.solved:
            raise ValueError(f"the solution is not solved ({motion.status}): there is no motion to draw")
        return motion.trajectory()
    return Trajectory.load(motion)


def _rotations(poses: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of poses (..., 7) ``[x, y, z, qw, qx, qy, qz]``."""
    return quaternion_matrices(poses[..., 3:7])


def _transform(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Body-frame points (n, 3) to world points under ``pose`` (7,)."""
    return apply_pose(pose, points)


def simplify_mesh(vertices: np.ndarray, triangles: np.ndarray, max_triangles: int) -> Tuple[np.ndarray, np.ndarray]:
    """A coarser copy of a triangle mesh with at most ``max_triangles`` triangles (vertex
    clustering on a grid whose cells follow the mesh's extent along each axis, so that thin
    bodies keep their shape, made coarser until the count fits). For drawing only: the
    result may have small holes or flipped faces."""
    vertices = np.asarray(vertices, dtype=float)
    triangles = np.asarray(triangles, dtype=np.int64)
    if len(triangles) <= max_triangles:
        return vertices, triangles
    extent = vertices.max(axis=0) - vertices.min(axis=0)
    cell = np.maximum(extent, 1e-3 * float(extent.max())) / 24.0
    for _ in range(20):
        keys = np.floor((vertices - vertices.min(axis=0)) / cell).astype(np.int64)
        _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        inverse = inverse.reshape(-1)
        merged = np.zeros((len(counts), 3))
        np.add.at(merged, inverse, vertices)
        merged /= counts[:, None]
        t = inverse[triangles]
        keep = (t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])
        t = t[keep]
        if len(t):
            _, first = np.unique(np.sort(t, axis=1), axis=0, return_index=True)
            t = t[np.sort(first)]
        if 0 < len(t) <= max_triangles:
            return merged, t
        cell *= 1.3
    return vertices, triangles[:max_triangles]


class _Scene:
    """The drawable data of a sequence of frames: simplified meshes, and per frame the object
    pose, the link poses, the contacts and the finger lifted. Built from a trajectory
    (:meth:`from_trajectory`) or from a scene and grasps (:meth:`from_grasps`)."""

    def __init__(
        self,
        name: str,
        object_mesh: Mapping[str, Any],
        object_centre: np.ndarray,
        palm: Mapping[str, Any],
        obstacles: Sequence[Mapping[str, Any]],
        links: Sequence[Sequence[Mapping[str, Any]]],
        object_poses: np.ndarray,
        link_poses: np.ndarray,
        mask: np.ndarray,
        points: np.ndarray,
        moving: np.ndarray,
        segment: np.ndarray,
        kinds: Sequence[str],
        captions: Optional[Sequence[str]] = None,
    ):
        self.name = name
        self.object = simplify_mesh(object_mesh["vertices"], object_mesh["triangles"], OBJECT_TRIANGLES)
        v, t = simplify_mesh(palm["vertices"], palm["triangles"], PALM_TRIANGLES)
        self.palm = (_transform(v, np.asarray(palm["pose"], float)), t)
        self.obstacles = []
        for o in obstacles:
            v, t = simplify_mesh(o["vertices"], o["triangles"], OBSTACLE_TRIANGLES)
            self.obstacles.append((_transform(v, np.asarray(o["pose"], float)), t))
        # The object in two tones by octant of its own frame, so that rotations show.
        v, t = self.object
        octant = (v[t].mean(axis=1) - np.asarray(object_centre, float) > 0).sum(axis=1) % 2
        self.object_colours = np.where(octant[:, None] == 1, OBJECT_COLOUR[None, :], OBJECT_DARK[None, :])
        self.links = [[simplify_mesh(l["vertices"], l["triangles"], LINK_TRIANGLES) for l in f] for f in links]
        self.object_poses = np.asarray(object_poses, float)
        self.link_poses = np.asarray(link_poses, float)
        self.mask = np.asarray(mask, bool)
        self.points = np.asarray(points, float)
        self.moving = np.asarray(moving, np.int64)
        self.segment = np.asarray(segment, np.int64)
        self.kinds = list(kinds)
        self.captions = list(captions) if captions is not None else None
        self.n = len(self.object_poses)
        if self.n == 0:
            raise ValueError(f"{name}: no waypoints (not solved?): nothing to draw")
        self.bounds = self._bounds()

    @classmethod
    def from_trajectory(cls, traj: Trajectory) -> "_Scene":
        if len(traj) == 0:
            raise ValueError(f"trajectory of scene {traj.scene!r} has no waypoints (not solved?): nothing to draw")
        obj = traj.object
        return cls(
            traj.scene, obj, obj["centre"], traj.palm, traj.obstacles, [f["links"] for f in traj.fingers],
            traj.object_poses, traj.link_poses, traj.contact_mask, traj.contact_points, traj.moving_finger,
            traj.segment_index, traj.segment_kinds,
        )

    @classmethod
    def from_grasps(cls, scene: Scene, grasps: Sequence[Grasp], captions: Optional[Sequence[str]] = None) -> "_Scene":
        fingers = scene.hand.fingers
        links = [f.link_meshes() for f in fingers]
        n, nf = len(grasps), len(fingers)
        nl = max(len(l) for l in links)
        link_poses = np.full((n, nf, nl, 7), np.nan)
        for k, g in enumerate(grasps):
            for f, finger in enumerate(fingers):
                q = g.joints[f, : finger.dof]
                link_poses[k, f, : finger.dof] = finger.forward(q)
        palm = scene.hand.palm
        obstacles = [{"vertices": o.vertices, "triangles": o.triangles, "pose": o.pose} for o in scene.obstacles]
        obj = scene.object
        return cls(
            scene.name, {"vertices": obj.vertices, "triangles": obj.triangles}, obj.centroid,
            {"vertices": palm.vertices, "triangles": palm.triangles, "pose": palm.pose}, obstacles, links,
            np.array([g.object_pose for g in grasps]).reshape(n, 7), link_poses,
            np.array([g.holding for g in grasps]).reshape(n, nf), np.array([g.points for g in grasps]).reshape(n, nf, 3),
            np.full(n, -1), np.arange(n), ["grasp"] * n,
            captions if captions is not None else [f"grasp {k}: epsilon {g.epsilon:.3f}" for k, g in enumerate(grasps)],
        )

    def _bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        """A box holding every body over the whole motion (sampled), with a margin."""
        pts = [self.palm[0]] + [v for v, _ in self.obstacles]
        steps = np.unique(np.linspace(0, self.n - 1, min(self.n, 40)).astype(int))
        for i in steps:
            pts.append(_transform(self.object[0], self.object_poses[i]))
            for f, links in enumerate(self.links):
                for l, (v, _) in enumerate(links):
                    pts.append(_transform(v, self.link_poses[i, f, l]))
        allp = np.concatenate(pts)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        centre, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)) * 1.05
        return centre - half, centre + half

    def faces(self, i: int) -> Tuple[np.ndarray, np.ndarray]:
        """Every triangle at waypoint ``i`` in the world, (m, 3, 3), and its shaded colour (m, 3)."""
        tris: List[np.ndarray] = []
        colours: List[np.ndarray] = []

        def add(v: np.ndarray, t: np.ndarray, colour: np.ndarray) -> None:
            tri = v[t]
            n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-15)
            shade = 0.45 + 0.55 * np.abs(n @ LIGHT)
            base = colour if colour.ndim == 2 else colour[None, :]
            tris.append(tri)
            colours.append(np.clip(shade[:, None] * base, 0, 1))

        add(self.palm[0], self.palm[1], PALM_COLOUR)
        for v, t in self.obstacles:
            add(v, t, OBSTACLE_COLOUR)
        add(_transform(self.object[0], self.object_poses[i]), self.object[1], self.object_colours)
        for f, links in enumerate(self.links):
            colour = LIFTED_COLOUR if self.lifted(i) == f else FINGER_COLOUR
            for l, (v, t) in enumerate(links):
                add(_transform(v, self.link_poses[i, f, l]), t, colour)
        return np.concatenate(tris), np.concatenate(colours)

    def contacts(self, i: int) -> np.ndarray:
        """World contact points at waypoint ``i``, (k, 3)."""
        held = self.mask[i]
        if not held.any():
            return np.zeros((0, 3))
        return _transform(self.points[i][held], self.object_poses[i])

    def lifted(self, i: int) -> int:
        """The finger off the object in a regrasp at waypoint ``i``, or -1."""
        f = int(self.moving[i])
        return f if f >= 0 and not self.mask[i, f] else -1

    def caption(self, i: int) -> str:
        if self.captions is not None:
            return self.captions[i]
        if i == 0:
            return "start"
        if i == self.n - 1:
            return f"goal (waypoint {i})"
        kind = self.kinds[int(self.segment[i])]
        what = f"regrasp, finger {int(self.moving[i])}" if kind == "regrasp" else "transfer"
        return f"waypoint {i}: {what}"


def keyframe_indices(motion: Union[Motion, "_Scene"], n: int = 8) -> List[int]:
    """Waypoints for a strip of ``n`` keyframes: the first and the last, and between them
    evenly spaced waypoints, each moved to the middle of a nearby regrasp (the finger lifted
    highest) when one lies within half a spacing."""
    if isinstance(motion, _Scene):
        count, segment, kinds = motion.n, motion.segment, motion.kinds
        firsts: Dict[int, int] = {}
        lasts: Dict[int, int] = {}
        for i, s in enumerate(segment):
            firsts.setdefault(int(s), i)
            lasts[int(s)] = i
        mids = [(firsts[s] + lasts[s]) // 2 for s in firsts if kinds[s] == "regrasp"]
    else:
        traj = _trajectory(motion)
        count = len(traj)
        mids = [(s["first"] + s["last"]) // 2 for s in traj.segments if s["kind"] == "regrasp"]
    if count == 0:
        return []
    n = max(1, min(n, count))
    if n == 1:
        return [0]
    targets = np.linspace(0, count - 1, n)
    half = 0.5 * (count - 1) / (n - 1)
    chosen = [0]
    mids_arr = np.array(sorted(mids), dtype=float)
    for t in targets[1:-1]:
        pick = int(round(t))
        if len(mids_arr):
            j = int(np.argmin(np.abs(mids_arr - t)))
            if abs(mids_arr[j] - t) <= half and int(mids_arr[j]) not in chosen:
                pick = int(mids_arr[j])
        if pick not in chosen:
            chosen.append(pick)
    if count - 1 not in chosen:
        chosen.append(count - 1)
    return sorted(chosen)


def frame_indices(count: int, frames: int) -> List[int]:
    """At most ``frames`` waypoints evenly spaced over ``count``, first and last included."""
    if count == 0:
        return []
    return sorted(set(np.linspace(0, count - 1, max(1, min(frames, count))).round().astype(int).tolist()))


def frame_indices_in_time(times: Union[Sequence[float], np.ndarray], frames: int) -> List[int]:
    """At most ``frames`` waypoints at evenly spaced times (the last waypoint at or after
    each time), first and last included: the frames of a real-time playback."""
    t = np.asarray(times, dtype=float)
    if len(t) == 0:
        return []
    targets = np.linspace(t[0], t[-1], max(1, min(frames, len(t))))
    return sorted(set(np.clip(np.searchsorted(t, targets, side="left"), 0, len(t) - 1).tolist()) | {0, len(t) - 1})


def _draw(ax: Any, scene: _Scene, i: int, elev: float, azim: float, caption: bool = True) -> None:
    tris, colours = scene.faces(i)
    ax.add_collection3d(Poly3DCollection(tris, facecolors=colours, edgecolors="none", linewidths=0.0))
    c = scene.contacts(i)
    if len(c):
        ax.scatter(c[:, 0], c[:, 1], c[:, 2], s=14, c=CONTACT_COLOUR, depthshade=False, zorder=10)
    lo, hi = scene.bounds
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect((1, 1, 1), zoom=1.25)
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()
    if caption:
        ax.set_title(scene.caption(i), fontsize=8)


def _strip(scene: _Scene, frames: Sequence[int], path: PathLike, columns: int, panel_size: float, dpi: int,
           elev: float, azim: float, title: str) -> Path:
    """Draws the given frames as a grid of 3-D panels."""
    cols = max(1, min(columns, len(frames)))
    rows = math.ceil(len(frames) / cols)
    fig = plt.figure(figsize=(panel_size * cols, panel_size * rows + 0.4))
    try:
        for k, i in enumerate(frames):
            ax = fig.add_subplot(rows, cols, k + 1, projection="3d", computed_zorder=False)
            _draw(ax, scene, i, elev, azim)
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        out = Path(path)
        fig.savefig(out, dpi=dpi)
    finally:
        plt.close(fig)
    return out


def render_keyframes(
    motion: Motion,
    path: PathLike,
    n: int = 8,
    columns: int = 4,
    panel_size: float = 2.6,
    dpi: int = 100,
    elev: float = 18.0,
    azim: float = -60.0,
    title: Optional[str] = None,
) -> Path:
    """Draws a strip of ``n`` keyframes of a motion (see :func:`keyframe_indices`) to an
    image file (PNG, or any format matplotlib writes), ``columns`` panels per row, like
    thesis figures 4.5-4.13: palm, fingers, object (two-toned by octant so that its rotation
    shows) and obstacles, contact points in red, the finger being regrasped highlighted.

    ``motion`` is a solved :class:`~dexcore.Solution`, a :class:`~dexcore.Trajectory` or
    the path of a trajectory file. Returns the path written.
    """
    scene = _Scene.from_trajectory(_trajectory(motion))
    title = title or f"{scene.name}: {scene.n} waypoints, {len(scene.kinds)} segments"
    return _strip(scene, keyframe_indices(scene, n), path, columns, panel_size, dpi, elev, azim, title)


def render_grasps(
    scene: Scene,
    grasps: Sequence[Grasp],
    path: PathLike,
    captions: Optional[Sequence[str]] = None,
    columns: int = 4,
    panel_size: float = 2.6,
    dpi: int = 100,
    elev: float = 18.0,
    azim: float = -60.0,
    title: Optional[str] = None,
) -> Path:
    """Draws grasps of a scene (from :func:`dexcore.sample_grasps` or
    :func:`dexcore.endpoint_grasp`), one panel each, as :func:`render_keyframes` draws
    waypoints. Returns the path written."""
    if not grasps:
        raise ValueError("no grasps to draw")
    frames = _Scene.from_grasps(scene, grasps, captions)
    return _strip(frames, list(range(len(grasps))), path, columns, panel_size, dpi, elev, azim, title or scene.name)


def animate(
    motion: Motion,
    path: PathLike,
    frames: int = 80,
    fps: float = 12,
    size: float = 4.0,
    dpi: int = 80,
    elev: float = 18.0,
    azim: float = -60.0,
    real_time: bool = False,
    speed: float = 1.0,
) -> Path:
    """Writes the whole motion as an animation: GIF (Pillow) for a ``.gif`` path, MP4 for
    ``.mp4`` (needs ffmpeg; ``RuntimeError`` without it). At most ``frames`` frames, evenly
    spaced over the waypoints (first and last included), ``fps`` per second. With
    ``real_time=True`` the frames are evenly spaced in time instead, from the waypoints' time
    stamps (the timing of the hand's joint limits; ``ValueError`` when the motion has none),
    and played so that the animation lasts the plan's execution time divided by ``speed``
    (``fps`` is then ignored). Returns the path written."""
    traj = _trajectory(motion)
    scene = _Scene.from_trajectory(traj)
    steps = frame_indices(scene.n, frames)
    if real_time:
        times = traj.times
        if times is None:
            raise ValueError("the motion has no time stamps: it cannot be played in real time")
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed}")
        steps = frame_indices_in_time(times, frames)
        duration = float(times[-1] - times[0]) / speed
        if len(steps) > 1 and duration > 0:
            fps = (len(steps) - 1) / duration
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix == ".gif":
        # A fractional rate is fine for matplotlib (a real-time playback needs one); its stubs say int.
        writer: Any = animation.PillowWriter(fps=fps)  # type: ignore[arg-type,unused-ignore]
    elif suffix in (".mp4", ".m4v", ".mov"):
        if not animation.writers.is_available("ffmpeg"):
            raise RuntimeError(f"{out}: writing {suffix} needs ffmpeg, which is not installed; write a .gif instead")
        writer = animation.FFMpegWriter(fps=fps)  # type: ignore[arg-type,unused-ignore]
    else:
        raise ValueError(f"{out}: unknown animation format {suffix!r}, expected .gif or .mp4")
    fig = plt.figure(figsize=(size, size))
    ax = fig.add_subplot(1, 1, 1, projection="3d", computed_zorder=False)
    try:
        with writer.saving(fig, str(out), dpi):
            for i in steps:
                ax.cla()
                _draw(ax, scene, i, elev, azim)
                writer.grab_frame()
    finally:
        plt.close(fig)
    return out


# ---------------------------------------------------------------------------------------
# Statistics plots


def timeline_bars(motion: Motion) -> Dict[int, List[Tuple[str, float, float]]]:
    """Per finger, its ``("hold", start, end)`` and ``("regrasp", start, end)`` spans in
    time order, covering the motion: a regrasp spans its segment (lift-off, free motion,
    landing), a hold the time between two regrasps of that finger (or the motion's start or
    end). Times are the waypoints' time stamps (s), or waypoint indices when the motion has
    none."""
    traj = _trajectory(motion)
    times = traj.times
    at = (lambda i: float(times[i])) if times is not None else float  # noqa: E731
    end = at(len(traj) - 1) if len(traj) else 0.0
    bars: Dict[int, List[Tuple[str, float, float]]] = {f: [] for f in range(len(traj.fingers))}
    since = {f: 0.0 for f in bars}
    for seg in traj.segments:
        f = seg["finger"]
        if seg["kind"] != "regrasp" or f is None:
            continue
        a, b = at(seg["first"]), at(seg["last"])
        if a > since[f]:
            bars[f].append(("hold", since[f], a))
        bars[f].append(("regrasp", a, b))
        since[f] = b
    for f in bars:
        if end > since[f]:
            bars[f].append(("hold", since[f], end))
    return bars


def plot_timeline(motion: Motion, path: Optional[PathLike] = None, title: Optional[str] = None, dpi: int = 100,
                  ax: Any = None) -> Optional[Path]:
    """Draws, per finger, its holds (blue) and regrasps (red) against time (s, from the time
    stamps; waypoint index when there are none), one lane per finger, with the plan's
    regrasps and execution time in the title. Writes ``path`` and returns it; with ``ax``
    (a matplotlib Axes) draws into it instead and writes ``path`` only when given."""
    traj = _trajectory(motion)
    bars = timeline_bars(traj)
    own = ax is None
    fig = plt.figure(figsize=(8.0, 0.5 * len(bars) + 1.4)) if own else ax.figure
    try:
        if own:
            ax = fig.add_subplot(1, 1, 1)
        colours = {"hold": "#4c78a8", "regrasp": "#e45756"}
        for f, spans in bars.items():
            for kind in ("hold", "regrasp"):
                xs = [(a, b - a) for k, a, b in spans if k == kind]
                if xs:
                    ax.broken_barh(xs, (f - 0.35, 0.7), facecolors=colours[kind], label=kind if f == 0 else None)
        ax.set_yticks(list(bars))
        ax.set_yticklabels([f"finger {f}" for f in bars])
        ax.set_ylim(-0.6, len(bars) - 0.4)
        ax.invert_yaxis()
        times = traj.times
        ax.set_xlabel("time (s)" if times is not None else "waypoint")
        regrasps = sum(1 for k in traj.segment_kinds if k == "regrasp")
        q = traj.quality or {}
        extra = f", bound {q['regrasp_bound']}" if "regrasp_bound" in q else ""
        span = f", {float(times[-1]):.1f} s" if times is not None and len(times) else ""
        ax.set_title(title or f"{traj.scene}: {regrasps} regrasps{extra}{span}", fontsize=10)
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(True, axis="x", alpha=0.3)
        return _save(fig, path, dpi)
    finally:
        if own:
            plt.close(fig)


def _save(fig: Any, path: Optional[PathLike], dpi: int) -> Optional[Path]:
    """Writes ``fig`` to ``path``, laid out tight, and returns the path; nothing without one."""
    if path is None:
        return None
    out = Path(path)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    return out


def cost_curve(data: Any) -> List[Dict[str, Any]]:
    """The cost over time of an optimising solve (``solve(optimize=...)``): its
    ``stats["optimize"]["curve"]``, each point ``{"t_s", "round", "regrasps",
    "execution_time_s"}``, the first solution first. ``data``: a Solution, a Trajectory, a
    trajectory file path or a stats dict."""
    return list(_optimising_stats(data)["optimize"]["curve"])


def _optimising_stats(data: Any) -> Dict[str, Any]:
    """The stats of a Solution, a Trajectory, a trajectory file or a stats dict, which must
    be an optimising solve's."""
    if isinstance(data, dict):
        stats = data
    elif isinstance(data, (Solution, Trajectory)):
        stats = data.stats
    else:
        stats = Trajectory.load(data).stats
    if "optimize" not in stats:
        raise ValueError("these statistics are not an optimising solve's: solve with optimize=SECONDS")
    return stats


def plot_cost_over_time(data: Any, path: Optional[PathLike] = None, title: Optional[str] = None, dpi: int = 100,
                        ax: Any = None) -> Optional[Path]:
    """Draws the cost of the kept plan against the solve's time (s) as an optimising solve
    improved it: regrasps as a step line (left axis) and execution time (right axis), each
    improvement marked with the round that found it, up to the end of the optimisation.
    ``data`` as :func:`cost_curve`. Writes ``path`` and returns it; with ``ax`` (a
    matplotlib Axes) draws into it instead and writes ``path`` only when given."""
    stats = _optimising_stats(data)
    o, times = stats["optimize"], stats.get("time_s", {})
    curve = list(o["curve"])
    end = max(float(times.get("total", 0.0)), float(curve[-1]["t_s"]))
    t = [float(p["t_s"]) for p in curve] + [end]
    regrasps = [p["regrasps"] for p in curve] + [curve[-1]["regrasps"]]
    seconds = [float(p["execution_time_s"]) for p in curve] + [float(curve[-1]["execution_time_s"])]
    own = ax is None
    fig = plt.figure(figsize=(7.0, 3.6)) if own else ax.figure
    try:
        if own:
            ax = fig.add_subplot(1, 1, 1)
        ax.step(t, regrasps, where="post", color="#e45756", label="regrasps")
        ax.plot(t[:-1], regrasps[:-1], "o", color="#e45756")
        for p in curve:
            ax.annotate(f"r{p['round']}", (float(p["t_s"]), p["regrasps"]), textcoords="offset points",
                        xytext=(3, 4), fontsize=7)
        ax.set_xlabel("time since the solve started (s)")
        ax.set_ylabel("regrasps")
        ax.set_ylim(bottom=0)
        right = ax.twinx()
        right.step(t, seconds, where="post", color="#4c78a8", linestyle="--", label="execution time")
        right.set_ylabel("execution time (s)")
        right.set_ylim(bottom=0)
        lines = ax.get_lines()[:1] + right.get_lines()[:1]
        ax.legend(lines, [str(line.get_label()) for line in lines], loc="upper right", fontsize=8)
        ax.grid(True, alpha=0.3)
        rounds = o["rounds_solved"]
        ax.set_title(title or f"{o['first']['regrasps']} -> {o['best']['regrasps']} regrasps over {rounds} rounds "
                     f"in {float(o['seconds']):g} s", fontsize=10)
        return _save(fig, path, dpi)
    finally:
        if own:
            plt.close(fig)


def _rows(data: Any) -> List[Dict[str, Any]]:
    """Rows from a CSV path, a pandas DataFrame or an iterable of mappings."""
    if isinstance(data, (str, os.PathLike)):
        with open(data, newline="") as f:
            return [dict(r) for r in csv.DictReader(f)]
    if hasattr(data, "to_dict") and hasattr(data, "columns"):
        return list(data.to_dict("records"))
    return [dict(r) for r in data]


def _truth(v: Any) -> bool:
    if isinstance(v, str):
        return v.strip().lower() in ("true", "1", "yes")
    return bool(v)


# What each swept parameter is, for the plot's default title.
SWEEP_MEANINGS = {
    "alpha": "probability of exploring GS_n",
    "beta": "probability of growing one finger set's graph, Algorithm 6",
}


def plot_alpha_sweep(data: Any, path: PathLike, title: Optional[str] = None, dpi: int = 100) -> Path:
    """Plots an alpha sweep like thesis figures 4.14-4.16: against alpha (the probability of
    exploring GS_n rather than merging components), the solve time (mean, with the median
    and the min-max range of solved runs), the nodes generated, and the share of runs solved;
    one line per scene (per scene and beta when a scene was run with several betas).

    ``data``: the rows of :func:`dexcore.bench` runs made with constant alphas (each row has
    ``scene``, ``alpha``, ``solved``, ``time_s``, ``nodes``), a pandas DataFrame of them, or
    the path of a CSV file with these columns. Returns the path written.
    """
    return _plot_sweep(data, "alpha", "beta", path, title, dpi)


def plot_beta_sweep(data: Any, path: PathLike, title: Optional[str] = None, dpi: int = 100) -> Path:
    """Plots a beta sweep of the general method (thesis 3.4, Algorithm 6), as
    :func:`plot_alpha_sweep` plots alpha: against beta (the probability of growing one finger
    set's graph rather than joining two sets' graphs), the solve time, the nodes generated and
    the share of runs solved; one line per scene (per scene and alpha when a scene was run
    with several alphas).

    ``data``: the rows of :func:`dexcore.bench` runs made with ``beta`` given (each row has
    ``scene``, ``beta``, ``solved``, ``time_s``, ``nodes``), a pandas DataFrame of them, or
    the path of a CSV file of ``dex bench --beta``. Returns the path written.
    """
    return _plot_sweep(data, "beta", "alpha", path, title, dpi)


def _sweep_lines(rows: List[Dict[str, Any]], swept: str, other: str) -> Dict[str, Dict[float, List[Dict[str, Any]]]]:
    """The runs of each line of a sweep plot, by value of ``swept``: a line per scene, or per
    scene and value of ``other`` (the other sweepable parameter) when a scene's rows hold
    several of them, so that runs of different settings are never averaged together."""
    needed = ["scene", swept, "solved", "time_s", "nodes"]
    missing = set(needed) - set(rows[0])
    if missing:
        raise ValueError(f"{swept}-sweep rows need the columns {', '.join(needed)}; missing {sorted(missing)}")
    others: Dict[str, Set[Any]] = {}
    for r in rows:
        if r[swept] in (None, ""):
            raise ValueError(f"a row of scene {r['scene']!r} has no {swept}: run the sweep with constant {swept}s")
        others.setdefault(str(r["scene"]), set()).add(r.get(other))
    lines: Dict[str, Dict[float, List[Dict[str, Any]]]] = {}
    for r in rows:
        scene = str(r["scene"])
        value = r.get(other)
        name = scene if len(others[scene]) == 1 else f"{scene}, {other} {value if value not in (None, '') else 'scene'}"
        lines.setdefault(name, {}).setdefault(float(r[swept]), []).append(r)
    return lines


def _plot_sweep(data: Any, swept: str, other: str, path: PathLike, title: Optional[str], dpi: int) -> Path:
    """Solve time (mean, median, min-max range of solved runs), nodes (mean) and runs solved
    against ``swept``, one line per :func:`_sweep_lines` line."""
    rows = _rows(data)
    if not rows:
        raise ValueError("no runs to plot")
    lines = _sweep_lines(rows, swept, other)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    try:
        for name, groups in sorted(lines.items()):
            values = sorted(groups)
            mean_t, med_t, lo_t, hi_t, mean_n, rate = [], [], [], [], [], []
            for v in values:
                runs = groups[v]
                ok = [r for r in runs if _truth(r["solved"])]
                t = np.array([float(r["time_s"]) for r in ok]) if ok else np.array([np.nan])
                nodes = np.array([float(r["nodes"]) for r in ok]) if ok else np.array([np.nan])
                mean_t.append(np.nanmean(t))
                med_t.append(np.nanmedian(t))
                lo_t.append(np.nanmin(t))
                hi_t.append(np.nanmax(t))
                mean_n.append(np.nanmean(nodes))
                rate.append(len(ok) / len(runs))
            line = axes[0].plot(values, mean_t, "o-", label=f"{name} (mean)")[0]
            axes[0].plot(values, med_t, "s--", color=line.get_color(), alpha=0.7, label=f"{name} (median)")
            axes[0].fill_between(values, lo_t, hi_t, color=line.get_color(), alpha=0.15)
            axes[1].plot(values, mean_n, "o-", color=line.get_color(), label=name)
            axes[2].plot(values, 100.0 * np.array(rate), "o-", color=line.get_color(), label=name)
        axes[0].set_ylabel("solve time (s), solved runs")
        axes[1].set_ylabel("nodes generated (mean)")
        axes[2].set_ylabel("runs solved (%)")
        axes[2].set_ylim(-5, 105)
        for ax in axes:
            ax.set_xlabel(swept)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
        fig.suptitle(title or f"Influence of {swept} ({SWEEP_MEANINGS[swept]})", fontsize=11)
        fig.tight_layout()
        out = Path(path)
        fig.savefig(out, dpi=dpi)
    finally:
        plt.close(fig)
    return out


def plot_bench(data: Any, path: PathLike, title: Optional[str] = None, dpi: int = 100) -> Path:
    """Plots the distribution of solve times per scene and method (box plot of the solved
    runs, every run as a dot, runs that reached the time limit as crosses at their time).

    ``data``: the rows of :func:`dexcore.bench` (``scene``, ``solved``, ``time_s``, and
    ``method`` when several methods were run), a DataFrame of them, or a CSV path of
    ``dex bench --csv``. Returns the path written."""
    rows = _rows(data)
    if not rows:
        raise ValueError("no runs to plot")
    groups: Dict[Tuple[str, str], List[Dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((str(r["scene"]), str(r.get("method") or "gsn")), []).append(r)
    keys = sorted(groups)
    fig, ax = plt.subplots(figsize=(max(4.0, 1.4 * len(keys) + 1.5), 4.0))
    try:
        solved = [[float(r["time_s"]) for r in groups[k] if _truth(r["solved"])] for k in keys]
        positions = np.arange(1, len(keys) + 1)
        if any(solved):
            ax.boxplot([s if s else [np.nan] for s in solved], positions=positions, widths=0.5, showfliers=False)
        rng = np.random.default_rng(0)
        for p, k in zip(positions, keys):
            ok = [float(r["time_s"]) for r in groups[k] if _truth(r["solved"])]
            bad = [float(r["time_s"]) for r in groups[k] if not _truth(r["solved"])]
            ax.scatter(p + rng.uniform(-0.12, 0.12, len(ok)), ok, s=12, color="#1f77b4", alpha=0.7, zorder=3)
            if bad:
                ax.scatter(p + rng.uniform(-0.12, 0.12, len(bad)), bad, s=22, marker="x", color="#d62728", zorder=3)
        labels = [f"{s}\n{m}\n{len(ok)}/{len(groups[(s, m)])} solved" for (s, m), ok in zip(keys, solved)]
        ax.set_xticks(positions)
        ax.set_xticklabels(labels, fontsize=8)
        ax.set_ylabel("solve time (s)")
        ax.grid(True, axis="y", alpha=0.3)
        ax.set_title(title or "Solve time per scene and method (x: run stopped at its limit)", fontsize=10)
        fig.tight_layout()
        out = Path(path)
        fig.savefig(out, dpi=dpi)
    finally:
        plt.close(fig)
    return out


# ---------------------------------------------------------------------------------------
# Live viewer


def show(motion: Motion, frames: int = 300, fps: int = 30, open_browser: bool = False, viewer: Any = None) -> Any:
    """Shows the motion in a meshcat viewer (``pip install meshcat``): the same bodies as
    the pictures (contacts as red balls, the lifted finger in red), animated over at most
    ``frames`` frames. Returns the
    ``meshcat.Visualizer`` (its ``url()`` is where to look). ``viewer`` reuses one.

    Raises ``ImportError`` when meshcat is not installed."""
    try:
        import meshcat  # type: ignore[import-untyped,import-not-found,unused-ignore]
        import meshcat.animation  # type: ignore[import-untyped,import-not-found,unused-ignore]
        import meshcat.geometry as g  # type: ignore[import-untyped,import-not-found,unused-ignore]
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("dexcore.viz.show needs meshcat: pip install meshcat") from e
    traj = _trajectory(motion)
    if len(traj) == 0:
        raise ValueError("the trajectory has no waypoints: nothing to show")
    vis = viewer if viewer is not None else meshcat.Visualizer()
    if open_browser:
        vis.open()
    root = vis["dexcore"]
    root.delete()

    def colour(c: np.ndarray) -> int:
        r, gg, b = (int(255 * x) for x in c)
        return (r << 16) | (gg << 8) | b

    def mesh(v: np.ndarray, t: np.ndarray, c: np.ndarray, opacity: float = 1.0) -> Any:
        return g.Mesh(g.TriangularMeshGeometry(np.asarray(v, float), np.asarray(t, np.int64)),
                      g.MeshLambertMaterial(color=colour(c), opacity=opacity, transparent=opacity < 1))

    def matrix(pose: np.ndarray) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = _rotations(pose)
        m[:3, 3] = pose[:3]
        return m

    palm = traj.palm
    root["palm"].set_object(mesh(palm["vertices"], palm["triangles"], PALM_COLOUR))
    root["palm"].set_transform(matrix(palm["pose"]))
    for k, o in enumerate(traj.obstacles):
        root[f"obstacle{k}"].set_object(mesh(o["vertices"], o["triangles"], OBSTACLE_COLOUR))
        root[f"obstacle{k}"].set_transform(matrix(o["pose"]))
    obj = traj.object
    root["object"].set_object(mesh(obj["vertices"], obj["triangles"], OBJECT_COLOUR))
    for f, finger in enumerate(traj.fingers):
        for l, link in enumerate(finger["links"]):
            root[f"finger{f}/link{l}"].set_object(mesh(link["vertices"], link["triangles"], FINGER_COLOUR))
            root[f"lifted{f}/link{l}"].set_object(mesh(link["vertices"], link["triangles"], LIFTED_COLOUR))
        root[f"contact{f}"].set_object(g.Mesh(g.Sphere(0.002), g.MeshLambertMaterial(color=0xC0142B)))
    poses, links = traj.object_poses, traj.link_poses
    mask, points, moving = traj.contact_mask, traj.contact_points, traj.moving_finger
    anim = meshcat.animation.Animation(default_framerate=fps)
    for k, i in enumerate(frame_indices(len(traj), frames)):
        with anim.at_frame(vis, k) as frame:
            frame["dexcore/object"].set_transform(matrix(poses[i]))
            for f, finger in enumerate(traj.fingers):
                lifted = bool(moving[i] == f and not mask[i, f])
                for l in range(len(finger["links"])):
                    for group, visible in ((f"finger{f}", not lifted), (f"lifted{f}", lifted)):
                        frame[f"dexcore/{group}/link{l}"].set_transform(matrix(links[i, f, l]))
                        frame[f"dexcore/{group}/link{l}"].set_property("visible", "boolean", visible)
                c = np.eye(4)
                if mask[i, f]:
                    c[:3, 3] = _transform(points[i, f][None, :], poses[i])[0]
                frame[f"dexcore/contact{f}"].set_transform(c)
                frame[f"dexcore/contact{f}"].set_property("visible", "boolean", bool(mask[i, f]))
    vis.set_animation(anim)
    return vis
