"""Orbit camera and light controllers for the interactive demo: pure maths, no window.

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

Lights: a spot keeps its cone and intensity, a point light its intensity; keys step the position
(or, with Shift, a spot's aim point) along the camera's horizontal right / forward directions and
the world up axis, and a modifier drag moves the position (Shift + left) or the aim (Shift +
right) in the image plane with the same grab semantics as the camera pan, at that point's own
depth. A directional light has neither: it turns (`Orbit.turn`), the sky point it comes from
following the pointer. New lights are placed where the camera looks (`placed_light`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np

from ..scene.loader import Camera, DirectionalLight, Light, PointLight, SpotLight

PITCH_LIMIT = math.radians(89.0)
# a new spot or point light: this × the scene's diagonal above where the camera looks, kept
# NEW_LIGHT_MARGIN_REL of each extent inside the bounding box (a flat scene's box is first grown
# to NEW_LIGHT_MIN_THICKNESS_REL of the diagonal, so a light over a plane is above it). A point
# light sits lower than a spot: it also lights the ceiling, which right under it would burn out.
NEW_SPOT_HEIGHT_REL = 0.3
NEW_POINT_HEIGHT_REL = 0.1
NEW_LIGHT_MARGIN_REL = 0.1
NEW_LIGHT_MIN_THICKNESS_REL = 0.2
NEW_SPOT_CUTOFF_DEG, NEW_SPOT_BEAM_DEG = 45.0, 35.0
# a new directional light: this far off vertical, travelling away from the camera and this far
# to its right, so that one side lights up and the shadows fall sideways where they show
NEW_SUN_TILT_DEG = 35.0
NEW_SUN_AZIMUTH_DEG = 30.0


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: `v` turned by `angle` radians about the unit `axis` (right-handed)."""
    c, s = math.cos(angle), math.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * np.dot(axis, v) * (1 - c)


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

    def turn(self, direction: np.ndarray, yaw: float, pitch: float) -> np.ndarray:
        """`direction` turned `yaw` radians about the camera's up and `pitch` about its right, the
        way that moves the sky point it comes from right (yaw > 0) and down (pitch > 0) in the
        image: the whole sky turns, so there are no poles to clamp at."""
        r, u, _ = self.basis()
        # about −u, f turns toward r; about −r, f turns toward −u (u = r × f)
        d = _rotate(_rotate(np.asarray(direction, np.float64), -r, pitch), -u, yaw)
        return _unit(d)


def move_light(light: SpotLight | PointLight, *, position: np.ndarray | None = None,
               target: np.ndarray | None = None) -> SpotLight | PointLight:
    """A new light with a moved position and/or (a spot's) aim point, everything else kept; a
    spot move that would make position == target is refused (the light is returned unchanged).
    A directional light turns instead (`Orbit.turn`)."""
    pos = light.position if position is None else np.asarray(position, np.float64)
    if isinstance(light, PointLight):
        return replace(light, position=pos)
    tgt = light.target if target is None else np.asarray(target, np.float64)
    if np.linalg.norm(tgt - pos) < 1e-9:
        return light
    return replace(light, position=pos, target=tgt)


def _height_above_floor(point: np.ndarray, bounds, up: np.ndarray) -> float:
    """How far `point` is above the lowest corner of the bounding box, along `up`."""
    lowest = min(np.dot(c, up) for c in itertools.product(*zip(*bounds)))
    return float(np.dot(point, up) - lowest)


def _irradiance(light: Light, bounds, up: np.ndarray) -> np.ndarray:
    """The irradiance a light gives the surface it lights, per channel: a spot's on-axis I/d² at
    its target, a point light's I/d² on the floor straight below it, a directional light's own."""
    if isinstance(light, DirectionalLight):
        return light.irradiance
    if isinstance(light, SpotLight):
        d = float(np.linalg.norm(light.target - light.position))
    else:
        d = _height_above_floor(light.position, bounds, up)
    return light.intensity / max(d, 1e-6) ** 2


def placed_light(kind: type, orbit: Orbit, bounds, like: Light) -> Light:
    """A new light of `kind` (SpotLight, PointLight or DirectionalLight) that lights what the
    camera looks at about as brightly as `like` lights its own surface (`_irradiance`), so the
    image stays exposed.

    A spot or point light sits NEW_SPOT_HEIGHT_REL or NEW_POINT_HEIGHT_REL of the diagonal above
    the point of the view axis nearest the scene's centre, kept inside the bounding box; a spot
    aims straight down at the floor. A directional light comes from above, NEW_SUN_TILT_DEG off
    vertical, travelling away from the camera (so that the surfaces the camera sees face it) and
    NEW_SUN_AZIMUTH_DEG to its right."""
    lo, hi = (np.asarray(b, np.float64) for b in bounds)
    right, fwd, up = orbit.step_axes()
    irradiance = _irradiance(like, (lo, hi), up)
    if kind is DirectionalLight:
        t, a = math.radians(NEW_SUN_TILT_DEG), math.radians(NEW_SUN_AZIMUTH_DEG)
        across = math.cos(a) * fwd + math.sin(a) * right
        return DirectionalLight(direction=-math.cos(t) * up + math.sin(t) * across,
                                irradiance=irradiance.copy())
    diag = float(np.linalg.norm(hi - lo))
    centre, half = (lo + hi) / 2, np.maximum((hi - lo) / 2, NEW_LIGHT_MIN_THICKNESS_REL * diag / 2)
    _, _, f = orbit.basis()
    anchor = orbit.pivot + f * np.dot(centre - orbit.pivot, f)
    inner = half * (1 - 2 * NEW_LIGHT_MARGIN_REL)
    lift = NEW_POINT_HEIGHT_REL if kind is PointLight else NEW_SPOT_HEIGHT_REL
    position = np.clip(anchor + lift * diag * up, centre - inner, centre + inner)
    height = max(_height_above_floor(position, (lo, hi), up), 1e-3 * diag)
    intensity = irradiance * height ** 2
    if kind is PointLight:
        return PointLight(position=position, intensity=intensity)
    return SpotLight(position=position, target=position - height * up, intensity=intensity,
                     cutoff_deg=NEW_SPOT_CUTOFF_DEG, beam_width_deg=NEW_SPOT_BEAM_DEG)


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
