"""Grasp analysis on its own: force closure on known cases, and the planner's grasp sampling."""

from __future__ import annotations

import numpy as np
import pytest

import dexcore


def equator(degrees: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """Contacts on the unit sphere's equator; normals = positions (outward)."""
    a = np.radians(degrees)
    p = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)
    return p, p.copy()


TETRAHEDRON = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float) / np.sqrt(3)


def test_three_contacts_120_degrees_apart_are_force_closure() -> None:
    closure, eps = dexcore.force_closure(*equator([0, 120, 240]), mu=0.8)
    assert closure is True and eps > 0.05


def test_contacts_on_one_side_are_not_force_closure() -> None:
    for angles in ([0, 20, 40], [0, 30, 60, 90]):
        closure, eps = dexcore.force_closure(*equator(angles), mu=0.8)
        assert closure is False and eps == 0.0


def test_friction_and_contact_count_matter() -> None:
    # Without friction three contacts cannot resist a torque about their plane's normal;
    # with a little, they can, barely.
    assert dexcore.force_closure(*equator([0, 120, 240]), mu=0.0) == (False, 0.0)
    low = dexcore.force_closure(*equator([0, 120, 240]), mu=0.01)
    assert low[0] and 0 < low[1] < 0.1 * dexcore.force_closure(*equator([0, 120, 240]), mu=0.8)[1]
    # Two point contacts are never force closure; two soft fingers are (thesis 2.2.1.1).
    two = equator([0, 180])
    assert dexcore.force_closure(*two, mu=0.8) == (False, 0.0)
    closure, eps = dexcore.force_closure(*two, mu=0.8, model="soft_finger", mu_t=0.1)
    assert closure and eps > 0
    # Epsilon grows with friction (a bigger cone, a bigger wrench hull).
    e1 = dexcore.force_closure(TETRAHEDRON, TETRAHEDRON, mu=0.3)[1]
    e2 = dexcore.force_closure(TETRAHEDRON, TETRAHEDRON, mu=0.8)[1]
    assert 0 < e1 < e2
    # More cone edges: a finer (inscribed) linearization, never a worse one.
    e8 = dexcore.force_closure(TETRAHEDRON, TETRAHEDRON, mu=0.5, cone_edges=8)[1]
    e16 = dexcore.force_closure(TETRAHEDRON, TETRAHEDRON, mu=0.5, cone_edges=16)[1]
    assert e16 >= e8 - 1e-12


def test_force_closure_accepts_lists_and_checks_its_arguments() -> None:
    p = [[1, 0, 0], [-0.5, 0.866, 0], [-0.5, -0.866, 0]]
    assert dexcore.force_closure(p, p, 0.8)[0]
    # Scaling the object (and the torque scale with it) does not change the verdict.
    big = (np.array(p) * 10).tolist()
    assert dexcore.force_closure(big, big, 0.8)[1] == pytest.approx(dexcore.force_closure(p, p, 0.8)[1], rel=1e-9)
    with pytest.raises(ValueError, match=r"points must have shape \(n, 3\), got \[3\]"):
        dexcore.force_closure(np.zeros(3), np.zeros(3), 0.8)
    with pytest.raises(ValueError, match="same length, got 3 and 2"):
        dexcore.force_closure(p, p[:2], 0.8)
    with pytest.raises(ValueError, match=r"normals\[1\] is zero"):
        dexcore.force_closure(p, [p[0], [0, 0, 0], p[2]], 0.8)
    with pytest.raises(ValueError, match="unknown contact model `hard`"):
        dexcore.force_closure(p, p, 0.8, model="hard")
    with pytest.raises(ValueError, match="cone_edges must be >= 3"):
        dexcore.force_closure(p, p, 0.8, cone_edges=2)
    with pytest.raises(ValueError, match="not a finite number"):
        dexcore.force_closure([[np.nan, 0, 0], p[1], p[2]], p, 0.8)


def test_sampled_grasps_are_valid_and_deterministic(sphere_scene: dexcore.Scene) -> None:
    pose = sphere_scene.start.object_pose
    grasps = dexcore.sample_grasps(sphere_scene, pose, n=3, seed=5)
    assert len(grasps) == 3
    again = dexcore.sample_grasps(sphere_scene, pose, n=3, seed=5)
    other = dexcore.sample_grasps(sphere_scene, pose, n=3, seed=6)
    assert all(np.array_equal(a.joints, b.joints) for a, b in zip(grasps, again))
    assert not np.array_equal(grasps[0].points, other[0].points)
    fingers = sphere_scene.hand.fingers
    for g in grasps:
        assert g.joints.shape == (4, 3) and g.joints.dtype == np.float64
        assert g.holding.dtype == np.bool_ and g.holding.all()
        assert np.array_equal(g.object_pose, pose)
        assert g.force_closure and g.epsilon > 0
        # Contacts lie on the object; the IK put each fingertip on its contact.
        assert np.allclose(np.linalg.norm(g.points, axis=1), 0.035, atol=1e-4)
        assert np.allclose(np.einsum("ij,ij->i", g.points, g.normals) / 0.035, 1.0, atol=1e-2)
        for f, finger in enumerate(fingers):
            world_point = g.points[f] + pose[:3]  # identity rotation at the start
            expected = world_point + finger.tip_radius * g.normals[f]
            assert np.allclose(finger.tip_centre(g.joints[f]), expected, atol=1e-6)
        # The grasp agrees with the standalone force-closure test (the scene's model).
        closure, eps = dexcore.force_closure(g.points, g.normals, 0.8, centre=[0, 0, 0], torque_scale=0.035)
        assert closure and eps == pytest.approx(g.epsilon, rel=1e-3)


def test_sampling_at_random_poses_and_endpoint_grasps(sphere_scene: dexcore.Scene, sphere_solution: dexcore.Solution) -> None:
    free = dexcore.sample_grasps(sphere_scene, n=2, seed=1)
    assert len(free) == 2 and not np.array_equal(free[0].object_pose, free[1].object_pose)
    assert len(dexcore.sample_grasps(sphere_scene, n=5, seed=1, attempts=1)) <= 1
    # The planner starts from the endpoint grasp of its seed.
    start = dexcore.endpoint_grasp(sphere_scene, "start", seed=0)
    first = sphere_solution.contact_points[0]
    assert np.allclose(first, start.points, atol=1e-12)
    assert np.allclose(sphere_solution.joints[0], start.joints, atol=1e-9)
    goal = dexcore.endpoint_grasp(sphere_scene, "goal", seed=0)
    kept = dexcore.Planner(sphere_scene, seed=0).solve(keep_regrasps=True)
    assert np.allclose(kept.contact_points[-1], goal.points, atol=1e-12)
    # The sphere's goal is `auto` (a pose): the regrasp reduction may end on another grasp,
    # at the same pose.
    assert np.allclose(sphere_solution.object_poses[-1], kept.object_poses[-1], atol=1e-12)
    with pytest.raises(ValueError, match='which must be "start" or "goal"'):
        dexcore.endpoint_grasp(sphere_scene, "middle")
    with pytest.raises(ValueError, match="quaternion"):
        dexcore.sample_grasps(sphere_scene, [0, 0, 0.09, 2, 0, 0, 0])
