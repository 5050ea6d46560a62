"""Orbit camera and spot-light controllers for the interactive demo: pure maths, no window.

Camera: the eye orbits a pivot (the camera target) at a distance, by yaw about the scene's up
axis and pitch above its horizontal plane.

- left drag rotates: yaw -= dx · k, pitch += dy · k (k radians per pixel); dragging right swings
  the eye to the left around the pivot, so the scene turns with the pointer; pitch is clamped
  short of the poles so the view never becomes parallel to `up`;
- right drag pans with "grab" semantics: the pivot moves in the image plane by exactly the
  pointer's displacement at the pivot's depth (the point under the pointer follows it);
- wheel zooms: distance *= exp(wheel_dy · z) (glfw/rendercanvas: wheel up gives dy < 0 → closer),
  clamped to [min_distance, max_distance].

Every update returns a new `scene.Camera` (the renderer's input); deltas add up (a drag in two
halves gives the same camera as one drag) as long as no clamp is hit.

Light: the spot keeps its cone and intensity; keys step its position (or, with Shift, its aim
point) along the camera's horizontal right / forward directions and the world up axis, and a
modifier drag moves the position (Shift + left) or the aim (Shift + right) in the image plane
with the same grab semantics as the camera pan, at that point's own depth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..scene.loader import Camera, SpotLight

PITCH_LIMIT = math.radians(89.0)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _horizontal_frame(up: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(e1, e2, up) orthonormal and right-handed, e1 and e2 spanning the horizontal plane."""
    up = _unit(np.asarray(up, np.float64))
    seed = np.array([0.0, 0.0, 1.0]) if abs(up[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = _unit(seed - np.dot(seed, up) * up)
    e2 = np.cross(up, e1)
    return e1, e2, up


@dataclass(frozen=True)
class Orbit:
    """The orbit state. `eye = pivot + distance · (cos p · (cos y · e1 + sin y · e2) + sin p · up)`."""

    pivot: np.ndarray
    distance: float
    yaw: float
    pitch: float
    up: np.ndarray
    fov_y_deg: float
    rotate_rad_per_px: float = math.radians(0.4)
    zoom_per_wheel: float = 0.001  # a wheel notch is dy = ±100 in rendercanvas: ×e^±0.1
    min_distance: float = 1e-3
    max_distance: float = 1e6

    @classmethod
    def from_camera(cls, camera: Camera, **kw) -> "Orbit":
        e1, e2, up = _horizontal_frame(camera.up)
        offset = np.asarray(camera.eye, np.float64) - np.asarray(camera.target, np.float64)
        distance = float(np.linalg.norm(offset))
        d = offset / distance
        pitch = math.asin(float(np.clip(np.dot(d, up), -1.0, 1.0)))
        yaw = math.atan2(float(np.dot(d, e2)), float(np.dot(d, e1)))
        pitch = float(np.clip(pitch, -PITCH_LIMIT, PITCH_LIMIT))
        if "min_distance" not in kw:
            kw["min_distance"] = distance * 1e-3
        if "max_distance" not in kw:
            kw["max_distance"] = distance * 1e3
        return cls(np.asarray(camera.target, np.float64).copy(), distance, yaw, pitch,
                   up, float(camera.fov_y_deg), **kw)

    # --- the camera ---------------------------------------------------------------------------

    def direction(self) -> np.ndarray:
        """Unit vector from the pivot to the eye."""
        e1, e2, up = _horizontal_frame(self.up)
        cp = math.cos(self.pitch)
        return cp * (math.cos(self.yaw) * e1 + math.sin(self.yaw) * e2) + math.sin(self.pitch) * up

    @property
    def eye(self) -> np.ndarray:
        return self.pivot + self.distance * self.direction()

    def camera(self) -> Camera:
        return Camera(eye=self.eye, target=self.pivot.copy(), up=self.up.copy(),
                      fov_y_deg=self.fov_y_deg)

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(r, u, f) of the camera, as CONVENTIONS.md defines them."""
        return self.camera().basis()

    def world_per_pixel(self, depth: float, height_px: int) -> float:
        """World length of one pixel at `depth` along the view axis, for an image `height_px` tall."""
        return 2.0 * depth * math.tan(math.radians(self.fov_y_deg) / 2) / height_px

    # --- input --------------------------------------------------------------------------------

    def rotate(self, dx: float, dy: float) -> "Orbit":
        pitch = float(np.clip(self.pitch + dy * self.rotate_rad_per_px, -PITCH_LIMIT, PITCH_LIMIT))
        return replace(self, yaw=self.yaw - dx * self.rotate_rad_per_px, pitch=pitch)

    def pan(self, dx: float, dy: float, height_px: int) -> "Orbit":
        r, u, _ = self.basis()
        s = self.world_per_pixel(self.distance, height_px)
        return replace(self, pivot=self.pivot - r * (dx * s) + u * (dy * s))

    def zoom(self, wheel_dy: float) -> "Orbit":
        d = self.distance * math.exp(float(np.clip(wheel_dy * self.zoom_per_wheel, -50, 50)))
        return replace(self, distance=float(np.clip(d, self.min_distance, self.max_distance)))

    # --- the light ----------------------------------------------------------------------------

    def drag_point(self, point: np.ndarray, dx: float, dy: float, height_px: int) -> np.ndarray:
        """`point` moved so that its projection moves by (dx, dy) pixels (y down), at its depth."""
        r, u, f = self.basis()
        depth = float(np.dot(np.asarray(point) - self.eye, f))
        s = self.world_per_pixel(max(depth, 1e-6 * self.distance), height_px)
        return np.asarray(point, np.float64) + r * (dx * s) - u * (dy * s)

    def step_axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, forward, up) for key steps: the camera's right and forward projected on the
        horizontal plane, and the world up axis."""
        _, _, up = _horizontal_frame(self.up)
        r, _, f = self.basis()
        fh = f - np.dot(f, up) * up
        fh = _unit(fh) if np.linalg.norm(fh) > 1e-9 else np.cross(up, r)
        return _unit(r - np.dot(r, up) * up), fh, up


def move_light(light: SpotLight, *, position: np.ndarray | None = None,
               target: np.ndarray | None = None) -> SpotLight:
    """A new SpotLight with a moved position and/or aim point (cone and intensity kept); a move
    that would make position == target is refused (the light is returned unchanged)."""
    pos = light.position if position is None else np.asarray(position, np.float64)
    tgt = light.target if target is None else np.asarray(target, np.float64)
    if np.linalg.norm(tgt - pos) < 1e-9:
        return light
    return replace(light, position=pos, target=tgt)


def project(camera: Camera, point: np.ndarray, width: int, height: int) -> np.ndarray:
    """Pixel coordinates (x from the left, y from the top) of a world point, CONVENTIONS.md's
    pinhole camera; used by the tests and by nothing per frame."""
    r, u, f = camera.basis()
    v = np.asarray(point, np.float64) - camera.eye
    z = np.dot(v, f)
    t = math.tan(math.radians(camera.fov_y_deg) / 2)
    sx = np.dot(v, r) / (z * t * width / height)
    sy = np.dot(v, u) / (z * t)
    return np.array([(sx + 1) * width / 2, (1 - sy) * height / 2])
