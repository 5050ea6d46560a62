"""Values of `struct Frame` (wgsl/common/frame.wgsl) for a scene, a view size and settings."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.settings import setting
from ..core.shaders import struct_layout
from ..scene.camera import any_up, look_at, near_far, perspective
from ..scene.loader import Scene

FRAME_LAYOUT = struct_layout("common/frame.wgsl", "Frame")


@dataclass(frozen=True)
class ShadowSettings:
    """Shadow-map bias, in RSM texels at the receiver's distance (documented in README)."""

    normal_offset: float = setting(
        1.0, "shadow: receiver moved this many RSM texels along its normal before the lookup", 0, 16)
    depth_bias: float = setting(
        1.0, "shadow: occluder must be nearer by this many RSM texels to shadow", 0, 16)


def light_view_proj(scene: Scene) -> np.ndarray:
    """The spot's perspective over its cone (fov = 2·cutoff), near/far fitted to the scene."""
    light = scene.light
    axis = light.axis
    view = look_at(light.position, light.target, any_up(axis))
    near, far = near_far(scene.triangles.reshape(-1, 3).astype(np.float64), light.position, axis)
    return perspective(2 * math.radians(light.cutoff_deg), 1.0, near, far) @ view


def camera_view_proj(scene: Scene, width: int, height: int) -> np.ndarray:
    cam = scene.camera
    _, _, f = cam.basis()
    near, far = near_far(scene.triangles.reshape(-1, 3).astype(np.float64), cam.eye, f)
    proj = perspective(math.radians(cam.fov_y_deg), width / height, near, far)
    return proj @ look_at(cam.eye, cam.target, cam.up)


def rsm_texel_area(scene: Scene, rsm_size: int) -> float:
    """Area of one RSM texel on the image plane at unit distance: (2 tan γ / R)².

    A texel's solid angle is this × cos³θ (θ to the spot axis); the RSM flux texture stores
    flux / texel area so that its values stay well inside float16's normal range.
    """
    return (2 * math.tan(math.radians(scene.light.cutoff_deg)) / rsm_size) ** 2


def _v4(v, w: float = 0.0) -> np.ndarray:
    return np.array([*np.asarray(v, np.float64), w])


def view_and_light(scene: Scene, width: int, height: int) -> dict:
    """The pinhole rays of CONVENTIONS.md (eye, r·tan(fov/2)·W/H, u·tan(fov/2), f) and the spot
    (position, axis, intensity) as vec4s: shared by `struct Frame` and the reference's params."""
    cam, light = scene.camera, scene.light
    r, u, f = cam.basis()
    t = math.tan(math.radians(cam.fov_y_deg) / 2)
    return {
        "eye": _v4(cam.eye, 1.0),
        "cam_right": _v4(r * t * width / height),
        "cam_up": _v4(u * t),
        "cam_forward": _v4(f),
        "light_pos": _v4(light.position, 1.0),
        "light_axis": _v4(light.axis),
        "light_intensity": _v4(light.intensity),
    }


def frame_values(
    scene: Scene,
    width: int,
    height: int,
    rsm_size: int,
    shadow: ShadowSettings = ShadowSettings(),
    exposure: float = 1.0,
) -> dict:
    light = scene.light
    return {
        **view_and_light(scene, width, height),
        "view_proj": camera_view_proj(scene, width, height),
        "light_view_proj": light_view_proj(scene),
        "light_cone": np.array(
            [
                math.radians(light.cutoff_deg),
                math.radians(light.beam_width_deg),
                math.tan(math.radians(light.cutoff_deg)),
                rsm_texel_area(scene, rsm_size),
            ]
        ),
        "screen": np.array([width, height, 1 / width, 1 / height]),
        "rsm": np.array([rsm_size, 1 / rsm_size, 0, 0]),
        "shadow": np.array([shadow.normal_offset, shadow.depth_bias, 0, 0]),
        "exposure": exposure,
    }


def pack_frame(scene: Scene, width: int, height: int, rsm_size: int, **kw) -> np.ndarray:
    return FRAME_LAYOUT.pack(frame_values(scene, width, height, rsm_size, **kw))
