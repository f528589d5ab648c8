"""Pose arithmetic shared by the pure-Python modules (`viz`, `sim`): poses are
``[x, y, z, qw, qx, qy, qz]``, quaternions ``[w, x, y, z]`` of unit norm."""

from __future__ import annotations

import numpy as np


def quaternion_matrices(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4) ``[w, x, y, z]``."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    r = np.empty(np.shape(q)[:-1] + (3, 3))
    r[..., 0, 0] = 1 - 2 * (y * y + z * z)
    r[..., 0, 1] = 2 * (x * y - w * z)
    r[..., 0, 2] = 2 * (x * z + w * y)
    r[..., 1, 0] = 2 * (x * y + w * z)
    r[..., 1, 1] = 1 - 2 * (x * x + z * z)
    r[..., 1, 2] = 2 * (y * z - w * x)
    r[..., 2, 0] = 2 * (x * z - w * y)
    r[..., 2, 1] = 2 * (y * z + w * x)
    r[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def apply_pose(pose: np.ndarray, points: np.ndarray) -> np.ndarray:
    """`points` (N, 3) in a body's frame, mapped to the world by `pose` (7,)."""
    return points @ quaternion_matrices(pose[3:]).T + pose[:3]
