"""Scenes: loading, the read-only views, and errors mapped to exceptions with the CLI's messages."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

import dexcore
from conftest import SCENES, dex_binary


def test_sphere_scene_views(sphere_scene: dexcore.Scene) -> None:
    s = sphere_scene
    assert s.name == "sphere"
    assert "4.2.1" in s.description
    assert Path(s.file).name == "sphere.toml"
    assert s.hand.name == "thesis4" and len(s.hand) == 4 and s.hand.dof == 12
    assert [f.dof for f in s.hand.fingers] == [3, 3, 3, 3]
    model = s.contact_model
    assert model.pop("kind") == "point_friction"
    assert model.pop("rolling") is False
    assert model == pytest.approx({"mu": 0.8, "mu_t": 0.0, "cone_edges": 8, "torque_scale": 0.035}, rel=1e-3)
    assert s.planner == {"alpha": 0.9, "time_limit": 60.0, "node_limit": 100000, "seed": 0, "guide": "object_path", "sampler": "pose_first"}
    assert s.obstacles == []
    # The object: a closed sphere mesh of radius 35 mm about the origin.
    v, t = s.object.vertices, s.object.triangles
    assert v.dtype == np.float64 and v.ndim == 2 and v.shape[1] == 3
    assert t.dtype == np.uint32 and t.shape[1] == 3 and t.max() < len(v)
    assert np.allclose(np.linalg.norm(v, axis=1), 0.035, atol=1e-9)
    assert s.object.characteristic_length == pytest.approx(0.035, rel=1e-3)
    assert s.object.volume == pytest.approx(4 / 3 * np.pi * 0.035**3, rel=1e-2)
    assert np.allclose(s.object.centroid, 0.0, atol=1e-9)
    d = s.object.signed_distance([[0, 0, 0], [0.05, 0, 0]])
    assert d[0] == pytest.approx(-0.035, abs=1e-4) and d[1] == pytest.approx(0.015, abs=1e-4)
    # Start and goal: the pose of the file, contacts auto.
    assert s.start.auto and s.goal.auto
    assert s.start.object_pose.shape == (7,) and s.start.object_pose.dtype == np.float64
    assert np.allclose(s.start.object_pose, [0, 0, 0.09, 1, 0, 0, 0])
    # Goal: rpy (pi, 0, 0), i.e. the quaternion (0, 1, 0, 0) up to sign.
    q = s.goal.object_pose[3:]
    assert abs(abs(q[1]) - 1.0) < 1e-9 and s.start.contact_points.shape == (0, 3)
    palm = s.hand.palm
    assert palm.vertices.shape[1] == 3 and len(palm.triangles) > 10 and palm.pose.shape == (7,)


def test_finger_forward_and_inverse_kinematics_agree(sphere_scene: dexcore.Scene) -> None:
    f = sphere_scene.hand.fingers[0]
    limits = f.joint_limits
    assert limits.shape == (3, 2) and limits.dtype == np.float64 and np.all(limits[:, 0] < limits[:, 1])
    rng = np.random.default_rng(3)
    solved = 0
    for _ in range(20):
        q = rng.uniform(limits[:, 0], limits[:, 1])
        poses = f.forward(q)
        assert poses.shape == (3, 7) and poses.dtype == np.float64
        assert np.allclose(np.linalg.norm(poses[:, 3:], axis=1), 1.0)
        # The last link's pose is tip_frame; the tip centre is the tip point in that frame.
        assert np.allclose(poses[-1], f.tip_frame(q))
        target = f.tip_centre(q)
        back = f.inverse(target)
        if back is not None:
            solved += 1
            assert f.within_limits(back, 1e-9)
            assert np.allclose(f.tip_centre(back), target, atol=1e-6)
    assert solved >= 15, "closed-form IK should recover most reachable tip positions"
    assert f.inverse([1.0, 1.0, 1.0]) is None, "a point a metre away is out of reach"
    # inverse_contact puts the tip centre one tip radius out along the normal.
    q = f.mid_range()
    centre = f.tip_centre(q)
    n = np.array([0.0, 0.0, 1.0])
    q2 = f.inverse_contact(centre - f.tip_radius * n, n)
    assert q2 is not None and np.allclose(f.tip_centre(q2), centre, atol=1e-6)
    with pytest.raises(ValueError, match=r"q must have shape \(3,\), got \[2\]"):
        f.forward([0.0, 0.0])
    meshes = f.link_meshes()
    assert len(meshes) == 3 and all(m["triangles"].dtype == np.uint32 for m in meshes)


def test_from_toml_matches_load(sphere_scene: dexcore.Scene) -> None:
    text = (SCENES / "sphere.toml").read_text()
    s = dexcore.Scene.from_toml(text, SCENES / "sphere.toml")
    assert s.name == sphere_scene.name
    assert np.array_equal(s.object.vertices, sphere_scene.object.vertices)
    assert np.array_equal(s.goal.object_pose, sphere_scene.goal.object_pose)


def test_explicit_contacts_are_read(sphere_scene: dexcore.Scene) -> None:
    text = (SCENES / "sphere.toml").read_text().replace(
        'contacts = "auto"',
        'contacts = [ { finger = 0, point = [0.035, 0.0, 0.0] }, { finger = 1, point = [0.0, 0.035, 0.0] }, '
        "{ finger = 2, point = [-0.035, 0.0, 0.0] } ]",
        1,
    )
    s = dexcore.Scene.from_toml(text, SCENES / "explicit.toml")
    assert not s.start.auto and s.goal.auto
    assert s.start.contact_fingers.tolist() == [0, 1, 2] and s.start.contact_fingers.dtype == np.int64
    assert np.allclose(np.linalg.norm(s.start.contact_points, axis=1), 0.035, atol=1e-4)


def _cli_message(path: Path) -> str | None:
    dex = dex_binary()
    if dex is None:
        return None
    out = subprocess.run([str(dex), "check-scene", str(path)], capture_output=True, text=True)
    assert out.returncode == 2
    return out.stderr.strip().removeprefix("error: ")


def test_syntax_error_names_file_line_and_column(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nhand = "thesis4"\n[object\nshape = 3\n')
    with pytest.raises(dexcore.SceneError) as info:
        dexcore.Scene.load(bad)
    e = info.value
    assert isinstance(e, ValueError)
    assert e.file == str(bad) and e.line == 3 and e.column == 8
    assert str(e).startswith(f"{bad}:3:8: ") and "invalid table header" in str(e)
    assert e.reason in str(e) and e.field is None
    cli = _cli_message(bad)
    if cli is not None:
        assert str(e) == cli


def test_unknown_key_is_an_error_with_its_position(tmp_path: Path) -> None:
    bad = tmp_path / "typo.toml"
    bad.write_text((SCENES / "sphere.toml").read_text().replace("cone_edges = 8", "cone_edgez = 8"))
    with pytest.raises(dexcore.SceneError) as info:
        dexcore.Scene.load(bad)
    e = info.value
    assert "unknown field `cone_edgez`" in str(e)
    line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if "cone_edgez" in l)
    assert (e.line, e.column) == (line, 1)
    cli = _cli_message(bad)
    if cli is not None:
        assert str(e) == cli


def test_invalid_value_names_the_field(tmp_path: Path) -> None:
    bad = tmp_path / "mu.toml"
    bad.write_text((SCENES / "sphere.toml").read_text().replace("mu = 0.8", "mu = -1.0"))
    with pytest.raises(dexcore.SceneError) as info:
        dexcore.Scene.load(bad)
    e = info.value
    assert str(e) == f"{bad}: field `contact.mu`: must be a finite number > 0, got -1"
    assert e.field == "contact.mu" and e.reason == "must be a finite number > 0, got -1" and e.line is None
    cli = _cli_message(bad)
    if cli is not None:
        assert str(e) == cli


def test_unknown_hand_and_missing_file() -> None:
    text = (SCENES / "sphere.toml").read_text().replace('hand = "thesis4"', 'hand = "nohand"')
    with pytest.raises(dexcore.SceneError, match="field `hand`: no built-in hand `nohand`"):
        dexcore.Scene.from_toml(text, SCENES / "x.toml")
    with pytest.raises(FileNotFoundError) as info:
        dexcore.Scene.load("no/such/scene.toml")
    assert str(info.value).startswith("no/such/scene.toml: cannot read: ")
    assert info.value.file == "no/such/scene.toml"


def test_find_scene_resolves_bundled_names(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(SCENES.parent)
    assert dexcore.find_scene("sphere") == Path("scenes/sphere.toml")
    assert dexcore.find_scene("pencil.toml") == Path("scenes/pencil.toml")
    with pytest.raises(FileNotFoundError, match="nosuch: no such scene file"):
        dexcore.find_scene("nosuch")
