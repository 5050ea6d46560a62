"""View and projection matrices (WebGPU clip space: x, y in [-1, 1] with y up, depth in [0, 1])."""

from __future__ import annotations

import math

import numpy as np


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """World → view (right-handed view space looking down −z)."""
    f = target - eye
    f = f / np.linalg.norm(f)
    r = np.cross(f, up)
    r = r / np.linalg.norm(r)
    u = np.cross(r, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = r, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fov_y_rad: float, aspect: float, near: float, far: float) -> np.ndarray:
    """View → clip with depth mapped to [0, 1] (near → 0)."""
    t = 1.0 / math.tan(fov_y_rad / 2)
    m = np.zeros((4, 4))
    m[0, 0] = t / aspect
    m[1, 1] = t
    m[2, 2] = far / (near - far)
    m[2, 3] = near * far / (near - far)
    m[3, 2] = -1.0
    return m


def orthographic(half: float, near: float, far: float) -> np.ndarray:
    """View → clip of a square orthographic view `2·half` wide, depth mapped to [0, 1]."""
    m = np.eye(4)
    m[0, 0] = m[1, 1] = 1.0 / half
    m[2, 2] = 1.0 / (near - far)
    m[2, 3] = near / (near - far)
    return m


def any_up(axis: np.ndarray) -> np.ndarray:
    """An up vector not parallel to `axis` (for a light view's frame)."""
    up = np.array([0.0, 1.0, 0.0])
    if abs(np.dot(axis, up)) > 0.99:
        up = np.array([0.0, 0.0, 1.0])
    return up


def near_far(points: np.ndarray, eye: np.ndarray, forward: np.ndarray) -> tuple[float, float]:
    """Depth range enclosing `points` seen from `eye` along `forward`, with margins."""
    depth = (points - eye) @ forward
    far = max(float(depth.max()) * 1.01, 1e-3)
    near = max(far * 1e-4, float(depth.min()) * 0.5)
    return near, far
