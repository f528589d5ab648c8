"""dexcore.viz writes real pictures: checked by size and by pixel content."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")
from PIL import Image  # noqa: E402  (a matplotlib dependency)

import dexcore  # noqa: E402
from dexcore import viz  # noqa: E402


def pixels(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def assert_picture(path: Path, min_bytes: int = 10_000, min_ink: float = 0.03) -> np.ndarray:
    """A non-empty, non-uniform image: enough bytes, enough non-white pixels, many colours."""
    assert path.is_file() and path.stat().st_size > min_bytes, path
    img = pixels(path)
    ink = (img.sum(axis=2) < 3 * 245).mean()
    assert ink > min_ink, f"{path}: only {ink:.1%} of the pixels are not background"
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50, f"{path}: too few distinct colours"
    return img


def test_keyframes_show_object_fingers_contacts_and_the_lifted_finger(sphere_solution: dexcore.Solution, sphere_file: Path, tmp_path: Path) -> None:
    out = viz.render_keyframes(sphere_solution, tmp_path / "keys.png", n=8)
    img = assert_picture(out)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    blue = (b > r + 40) & (b > 120)            # the object
    red = (r > 150) & (g < 110) & (b < 110)     # the lifted finger and the contacts
    grey = (abs(r - g) < 12) & (abs(g - b) < 14) & (r > 80) & (r < 220)  # palm and fingers
    assert blue.mean() > 0.01 and red.mean() > 0.002 and grey.mean() > 0.01
    # 8 panels in 2 rows of 4: every panel has drawing in it.
    h, w = img.shape[:2]
    for row in range(2):
        for col in range(4):
            panel = img[int(h * (0.1 + 0.45 * row)): int(h * (0.5 + 0.45 * row)), col * w // 4: (col + 1) * w // 4]
            assert (panel.sum(axis=2) < 3 * 245).mean() > 0.02, (row, col)
    # The same picture from the trajectory file (by path) and from a loaded Trajectory.
    # (Floats read back from JSON may differ in the last place: allow a few pixels.)
    from_file = viz.render_keyframes(str(sphere_file), tmp_path / "keys_file.png", n=8)
    assert (pixels(from_file) != img).any(axis=2).mean() < 1e-3
    loaded = viz.render_keyframes(dexcore.Trajectory.load(sphere_file), tmp_path / "keys_loaded.png", n=8)
    assert (pixels(loaded) != img).any(axis=2).mean() < 1e-3


def test_keyframe_choice(sphere_solution: dexcore.Solution) -> None:
    keys = viz.keyframe_indices(sphere_solution, 8)
    n = len(sphere_solution)
    assert keys[0] == 0 and keys[-1] == n - 1 and len(keys) == 8 and keys == sorted(set(keys))
    # Interior keyframes sit in the middle of regrasps, where a finger is lifted.
    mask, moving = sphere_solution.contact_mask, sphere_solution.moving_finger
    lifted = [i for i in keys[1:-1] if moving[i] >= 0 and not mask[i, moving[i]]]
    assert len(lifted) >= 4
    assert viz.frame_indices(n, 60)[0] == 0 and viz.frame_indices(n, 60)[-1] == n - 1
    assert len(viz.frame_indices(n, 60)) == 60 and viz.frame_indices(5, 60) == [0, 1, 2, 3, 4]


def test_animation_gif(sphere_solution: dexcore.Solution, tmp_path: Path) -> None:
    out = viz.animate(sphere_solution, tmp_path / "motion.gif", frames=6, fps=5, size=3.0)
    assert out.stat().st_size > 10_000
    gif = Image.open(out)
    assert gif.n_frames == 6
    frames = []
    for k in (0, gif.n_frames - 1):
        gif.seek(k)
        frames.append(np.asarray(gif.convert("RGB")).astype(int))
    assert (frames[0].sum(axis=2) < 3 * 245).mean() > 0.03
    assert np.abs(frames[0] - frames[1]).sum(axis=2).astype(bool).mean() > 0.005, "the motion must show"


def test_mp4_needs_ffmpeg(sphere_solution: dexcore.Solution, tmp_path: Path) -> None:
    from matplotlib import animation

    if animation.writers.is_available("ffmpeg"):
        out = viz.animate(sphere_solution, tmp_path / "motion.mp4", frames=4)
        assert out.stat().st_size > 1000
    else:
        with pytest.raises(RuntimeError, match="needs ffmpeg"):
            viz.animate(sphere_solution, tmp_path / "motion.mp4", frames=4)
    with pytest.raises(ValueError, match="unknown animation format '.avi'"):
        viz.animate(sphere_solution, tmp_path / "motion.avi", frames=4)


def test_unsolved_solutions_are_refused(pencil_scene: dexcore.Scene, tmp_path: Path) -> None:
    s = dexcore.Planner(pencil_scene, seed=0).solve(time_limit=0.2)
    with pytest.raises(ValueError, match="not solved"):
        viz.render_keyframes(s, tmp_path / "none.png")


def test_grasp_pictures(pencil_scene: dexcore.Scene, tmp_path: Path) -> None:
    grasps = [dexcore.endpoint_grasp(pencil_scene, "start", seed=1), dexcore.endpoint_grasp(pencil_scene, "goal", seed=1)]
    out = viz.render_grasps(pencil_scene, grasps, tmp_path / "grasps.png", captions=["start", "goal"])
    img = assert_picture(out, min_ink=0.02)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    assert ((b > r + 40) & (b > 120)).mean() > 0.002  # the pencil
    assert ((r > 150) & (g < 90) & (b < 90)).sum() > 20  # its contacts


def sweep_rows() -> list[dict]:
    rows = []
    for scene, base in (("sphere", 1.0), ("box", 4.0)):
        for alpha in (0.3, 0.6, 0.9):
            for seed in range(3):
                rows.append({"scene": scene, "alpha": alpha, "seed": seed, "solved": seed != 2 or alpha > 0.5,
                             "time_s": base * (1.5 - alpha) + 0.1 * seed, "nodes": int(20 * base * alpha) + seed})
    return rows


def write_csv(rows: list[dict], path: Path) -> Path:
    """Writes bench-like rows as a CSV file with a header, as `dex bench --csv` does."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def test_alpha_sweep_plot_from_rows_and_csv(tmp_path: Path) -> None:
    rows = sweep_rows()
    img = assert_picture(viz.plot_alpha_sweep(rows, tmp_path / "sweep.png"), min_ink=0.02)
    path = write_csv(rows, tmp_path / "sweep.csv")
    assert np.array_equal(pixels(viz.plot_alpha_sweep(path, tmp_path / "sweep_csv.png")), img)
    with pytest.raises(ValueError, match="missing"):
        viz.plot_alpha_sweep([{"scene": "x", "seed": 0}], tmp_path / "bad.png")


def test_beta_sweep_plot_from_rows_and_csv(tmp_path: Path) -> None:
    rows = [dict(r, beta=r.pop("alpha")) for r in sweep_rows()]
    img = assert_picture(viz.plot_beta_sweep(rows, tmp_path / "beta.png"), min_ink=0.02)
    path = write_csv(rows, tmp_path / "beta.csv")
    assert np.array_equal(pixels(viz.plot_beta_sweep(path, tmp_path / "beta_csv.png")), img)
    # Not the alpha sweep's picture: the axes are labelled beta.
    alpha = pixels(viz.plot_alpha_sweep(sweep_rows(), tmp_path / "alpha.png"))
    assert alpha.shape == img.shape and not np.array_equal(alpha, img)
    with pytest.raises(ValueError, match=r"beta-sweep rows need the columns scene, beta, solved, time_s, nodes; missing \['beta'\]"):
        viz.plot_beta_sweep(sweep_rows(), tmp_path / "bad.png")
    with pytest.raises(ValueError, match="a row of scene 'sphere' has no beta: run the sweep with constant betas"):
        viz.plot_beta_sweep([dict(rows[0], beta=None)], tmp_path / "bad.png")


def test_sweep_lines_keep_apart_runs_of_different_other_parameters() -> None:
    rows = [dict(r, beta=0.2 if r["seed"] == 0 else 0.8) for r in sweep_rows() if r["scene"] == "sphere"]
    lines = viz._sweep_lines(rows, "alpha", "beta")
    assert sorted(lines) == ["sphere, beta 0.2", "sphere, beta 0.8"]
    assert [len(lines["sphere, beta 0.8"][a]) for a in (0.3, 0.6, 0.9)] == [2, 2, 2]
    # One value of the other parameter (or none recorded): one line per scene.
    assert sorted(viz._sweep_lines(sweep_rows(), "alpha", "beta")) == ["box", "sphere"]


def test_bench_plot(tmp_path: Path) -> None:
    rows = [dict(r, method=m, time_s=r["time_s"] * (1 if m == "gsn" else 3)) for r in sweep_rows() for m in ("gsn", "classical")]
    img = assert_picture(viz.plot_bench(rows, tmp_path / "bench.png"), min_ink=0.02)
    assert ((img[..., 0] > 180) & (img[..., 1] < 80)).sum() > 5  # the censored runs' crosses


def test_meshcat_viewer(sphere_solution: dexcore.Solution) -> None:
    meshcat = pytest.importorskip("meshcat")
    vis = meshcat.Visualizer()
    empty = len(vis.static_html())
    assert viz.show(sphere_solution, frames=5, viewer=vis) is vis
    # The server now holds the meshes (object, palm, twice every link) and the animation.
    assert len(vis.static_html()) > empty + 500_000


def test_thin_bodies_keep_their_shape_when_simplified(tmp_path: Path) -> None:
    from conftest import SCENES

    scene = dexcore.Scene.load(SCENES / "sphere_obstacle.toml")
    pillar = scene.obstacles[0]
    v, t = viz.simplify_mesh(pillar.vertices, pillar.triangles, 300)
    assert 0 < len(t) <= 300 < len(pillar.triangles)
    assert np.allclose(np.ptp(v, axis=0), np.ptp(pillar.vertices, axis=0), rtol=0.1)
    # Drawn with the hand, the pillar (brown) shows beside the sphere.
    grasps = [dexcore.endpoint_grasp(scene, "start"), dexcore.endpoint_grasp(scene, "goal")]
    img = assert_picture(viz.render_grasps(scene, grasps, tmp_path / "pillar.png"), min_ink=0.02)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    brown = (r > g + 25) & (g > b + 25) & (r > 90)
    assert brown.sum() > 150, brown.sum()
