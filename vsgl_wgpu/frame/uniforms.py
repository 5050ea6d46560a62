"""Values of `struct Frame` (wgsl/common/frame.wgsl): the camera, and one view of one light.

A light is rendered through its raster views, each with its own RSM, shadow lookup and Frame
uniform (the camera fields are the same in all of them):
- a spot: one perspective view over its cone (fov = 2·cutoff), the spot's angular profile;
- a point light: six perspective views of 90°, the faces of a cube map; each face lights only
  the receivers in its own frustum (the direction's dominant axis), so the faces partition the
  sphere and their sums equal the point light's;
- a directional light: one orthographic view over the scene's bounding sphere, so the RSM's
  texels have a fixed world area and carry irradiance × area of flux.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

from ..core.settings import setting
from ..core.shaders import struct_layout
from ..scene.camera import any_up, look_at, near_far, orthographic, perspective
from ..scene.lights import KIND
from ..scene.loader import DirectionalLight, PointLight, Scene, SpotLight

FRAME_LAYOUT = struct_layout("common/frame.wgsl", "Frame")
_CUBE_AXES = tuple(np.array(a, np.float64) for a in (
    (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)))


@dataclass(frozen=True)
class ShadowSettings:
    """The shadow maps' size and bias (bias in shadow-map texels at the receiver; README)."""

    size: int = setting(0, "shadow: shadow map side in texels; 0 sizes each light view's map "
                        "from its receivers' footprint on screen", 0, 8192)
    texels_per_pixel: float = setting(
        2.0, "shadow: with --shadow-size 0, at least this many shadow-map texels per screen pixel "
        "across the receivers (90th percentile; the side is a power of two)", 0.25, 16)
    max_size: int = setting(4096, "shadow: the largest side --shadow-size 0 chooses", 64, 8192)
    pixel_rays: int = setting(4, "shadow: the direct light's shadow test averaged over N×N "
                              "points of each pixel (its area, as the reference)", 1, 16)
    normal_offset: float = setting(
        1.0, "shadow: receiver moved this many shadow-map texels along its normal before the "
        "lookup", 0, 16)
    depth_bias: float = setting(
        1.0, "shadow: occluder must be nearer by this many shadow-map texels to shadow", 0, 16)


@dataclass(frozen=True)
class LightView:
    """One raster view of a light (module docstring): what its RSM sees."""

    light: SpotLight | PointLight | DirectionalLight
    origin: np.ndarray  # perspective: the light's position; orthographic: the near plane's centre
    axis: np.ndarray  # the view's direction (spot axis, cube face axis, direction of travel)
    view_proj: np.ndarray  # world → the view's clip space
    half_extent: float  # perspective: tan(half the fov); orthographic: half the side, world units
    size_scale: float = 1.0  # its RSM's side relative to the configured RSM size

    def rsm_size(self, rsm_size: int) -> int:
        """Its RSM's side: a cube face gets half the configured side (six faces hold 1.5× the
        texels of one spot map), at least 16."""
        return max(16, int(rsm_size * self.size_scale))

    def texel_area(self, rsm_size: int) -> float:
        """Area of one RSM texel: perspective, on the image plane at unit distance (its solid
        angle is this × cos³θ); orthographic, in the world, perpendicular to the direction. The
        RSM flux texture stores flux / texel area so that its values stay well inside float16's
        normal range (with `flux_unit`)."""
        return (2 * self.half_extent / self.rsm_size(rsm_size)) ** 2

    @property
    def flux_unit(self) -> float:
        """The unit of the RSM flux texture's values: the light's brightest channel (W/sr, or
        W/m² for a directional light). Flux / texel area is I·profile·cos³θ·albedo, so in this
        unit every stored value lies in [0, 1] whatever the scene's length unit and the light's
        intensity; in W/sr it saturated float16 above ~6e4 and lost its precision below ~6e-5
        (a Cornell box in millimetres, intensity ×1e6, had 0.19× its indirect light)."""
        light = self.light
        radiometric = light.irradiance if isinstance(light, DirectionalLight) else light.intensity
        peak = float(np.max(radiometric))
        return peak if peak > 0 else 1.0

    def texel_flux(self, rsm_size: int) -> float:
        """Watts per unit of the RSM flux texture's values (texel area × flux unit)."""
        return self.texel_area(rsm_size) * self.flux_unit


def _near(scene: Scene, position: np.ndarray, far: float) -> float:
    """Half the distance from `position` to the nearest triangle: no surface is nearer, so the
    near plane need not sit at a vertex's depth (which may be ≤ 0 for a cube face or a spot
    under a ceiling, leaving far/near at 10⁴ and the depth test without precision)."""
    tris = scene.triangles.astype(np.float64)
    closest = trimesh.triangles.closest_point(tris, np.broadcast_to(position, (len(tris), 3)))
    return max(0.5 * float(np.linalg.norm(closest - position, axis=1).min()), far * 1e-5)


def _depth_range(scene: Scene, points: np.ndarray, position: np.ndarray, axis: np.ndarray
                 ) -> tuple[float, float]:
    far = near_far(points, position, axis)[1]
    return _near(scene, position, far), far


def light_views(scene: Scene, previous: list[LightView] = ()) -> list[LightView]:
    """Every light's raster views, in the order of `scene.lights`. A light of `previous`'s (the
    same object) keeps its views: they depend on the light and the scene's triangles only, and
    the near plane's search over every triangle cost 0.3 ms per light view on the Cornell box,
    more on larger scenes (issue #17: the demo moves one light at a time)."""
    known: dict[int, list[LightView]] = {}
    for v in previous:
        known.setdefault(id(v.light), []).append(v)
    points = None
    views = []
    for light in scene.lights:
        if id(light) in known and known[id(light)][0].light is light:
            views += known[id(light)]
            continue
        if points is None:
            points = scene.triangles.reshape(-1, 3).astype(np.float64)
        if isinstance(light, SpotLight):
            axis = light.axis
            near, far = _depth_range(scene, points, light.position, axis)
            vp = perspective(2 * math.radians(light.cutoff_deg), 1.0, near, far) @ look_at(
                light.position, light.target, any_up(axis))
            views.append(LightView(light, light.position, axis, vp,
                                   math.tan(math.radians(light.cutoff_deg))))
        elif isinstance(light, PointLight):
            for axis in _CUBE_AXES:
                near, far = _depth_range(scene, points, light.position, axis)
                vp = perspective(math.pi / 2, 1.0, near, far) @ look_at(
                    light.position, light.position + axis, any_up(axis))
                views.append(LightView(light, light.position, axis, vp, 1.0, size_scale=0.5))
        else:
            centre, radius = scene.bounding_sphere
            axis = light.direction / np.linalg.norm(light.direction)
            radius = max(radius, 1e-6) * 1.001  # the sphere's rim inside the map
            origin = centre - 2 * radius * axis
            vp = orthographic(radius, radius, 3 * radius) @ look_at(
                origin, centre, any_up(axis))
            views.append(LightView(light, origin, axis, vp, radius))
    return views


def receiver_samples(scene: Scene, n: int = 4096, seed: int = 7) -> np.ndarray:
    """`n` points spread over the scene's surfaces by area (a fixed set per scene)."""
    tris = scene.triangles.astype(np.float64)
    area = 0.5 * np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
    rng = np.random.default_rng(seed)
    t = rng.choice(len(tris), n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u, v = np.where(flip, 1 - u, u), np.where(flip, 1 - v, v)
    return tris[t, 0] + u[:, None] * (tris[t, 1] - tris[t, 0]) + v[:, None] * (tris[t, 2] - tris[t, 0])


def _in_frustum(clip: np.ndarray) -> np.ndarray:
    """Which clip-space points (N×4) are in front of the view and inside its x, y extent."""
    w = clip[:, 3]
    return (w > 0) & (np.abs(clip[:, 0]) <= w) & (np.abs(clip[:, 1]) <= w)


def shadow_sizes(scene: Scene, views: list[LightView], width: int, height: int,
                 s: ShadowSettings, receivers: np.ndarray,
                 camera_proj: np.ndarray | None = None) -> list[int]:
    """The side of each view's shadow map: given, or so that its texels are 1/texels_per_pixel
    of a screen pixel at the receivers both the camera and the view see (90th percentile over a
    fixed set of surface points), rounded up to a power of two (so a camera that moves a little
    keeps its maps), from 64 up to max_size. A pixel at camera depth d_c
    spans 2·d_c·tan(fov/2)/H; a texel 2·h·d_l/S (perspective, h = tan(half fov), d_l the depth
    along the light's axis) or 2·h/S (orthographic, h = half side). `camera_proj`: the camera's
    view_proj, if already computed."""
    if s.size:
        return [s.size] * len(views)
    if camera_proj is None:
        camera_proj = camera_view_proj(scene, width, height)
    p4 = np.c_[receivers, np.ones(len(receivers))]
    on_screen = _in_frustum(p4 @ camera_proj.T)
    _, _, forward = scene.camera.basis()
    # a pixel's side at each receiver's camera depth
    pixel = (2 * math.tan(math.radians(scene.camera.fov_y_deg) / 2) / height
             * ((receivers - scene.camera.eye) @ forward))
    sizes = []
    for view in views:
        seen = on_screen & _in_frustum(p4 @ view.view_proj.T)
        if not seen.any():
            sizes.append(64)
            continue
        if isinstance(view.light, DirectionalLight):
            texel_at_one = np.full(int(seen.sum()), 2 * view.half_extent)
        else:
            texel_at_one = 2 * view.half_extent * ((receivers[seen] - view.origin) @ view.axis)
        need = float(np.percentile(texel_at_one * s.texels_per_pixel / pixel[seen], 90))
        sizes.append(int(min(max(64, 2 ** math.ceil(math.log2(max(need, 1.0)))), s.max_size)))
    return sizes


def camera_view_proj(scene: Scene, width: int, height: int) -> np.ndarray:
    cam = scene.camera
    _, _, f = cam.basis()
    near, far = near_far(scene.triangles.reshape(-1, 3).astype(np.float64), cam.eye, f)
    proj = perspective(math.radians(cam.fov_y_deg), width / height, near, far)
    return proj @ look_at(cam.eye, cam.target, cam.up)


def _v4(v, w: float = 0.0) -> np.ndarray:
    return np.array([*np.asarray(v, np.float64), w])


def camera_values(scene: Scene, width: int, height: int) -> dict:
    """The pinhole rays of CONVENTIONS.md (eye, r·tan(fov/2)·W/H, u·tan(fov/2), f)."""
    cam = scene.camera
    r, u, f = cam.basis()
    t = math.tan(math.radians(cam.fov_y_deg) / 2)
    return {
        "eye": _v4(cam.eye, 1.0),
        "cam_right": _v4(r * t * width / height),
        "cam_up": _v4(u * t),
        "cam_forward": _v4(f),
        "view_proj": camera_view_proj(scene, width, height),
        "screen": np.array([width, height, 1 / width, 1 / height]),
    }


def view_values(view: LightView, rsm_size: int) -> dict:
    """The light fields of `struct Frame` for one view."""
    light, r = view.light, view.rsm_size(rsm_size)
    if isinstance(light, SpotLight):
        intensity = light.intensity
        cone = (math.radians(light.cutoff_deg), math.radians(light.beam_width_deg))
    elif isinstance(light, PointLight):
        intensity, cone = light.intensity, (0.0, 0.0)
    else:
        intensity, cone = light.irradiance, (0.0, 0.0)
    return {
        "light_view_proj": view.view_proj,
        "light_pos": _v4(view.origin, 1.0),
        "light_axis": _v4(view.axis),
        "light_intensity": _v4(intensity),
        "light_cone": np.array([*cone, view.half_extent, view.texel_area(rsm_size)]),
        "light_kind": np.array([KIND[type(light)], 0, 0, 0]),
        "rsm": np.array([r, 1 / r, view.flux_unit, 0]),
    }


def frame_values(camera: dict, view: LightView, rsm_size: int,
                 shadow: ShadowSettings = ShadowSettings(), exposure: float = 1.0) -> dict:
    """`struct Frame`'s values: `camera` from camera_values (the same for every view)."""
    return {
        **camera,
        **view_values(view, rsm_size),
        "shadow": np.array([shadow.normal_offset, shadow.depth_bias, shadow.pixel_rays, 0]),
        "exposure": exposure,
    }


def pack_frame(scene: Scene, width: int, height: int, rsm_size: int, view: int = 0,
               **kw) -> np.ndarray:
    """`struct Frame` for the scene's `view`-th light view."""
    return FRAME_LAYOUT.pack(frame_values(camera_values(scene, width, height),
                                          light_views(scene)[view], rsm_size, **kw))
