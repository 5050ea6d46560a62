"""The scene's lights on the GPU: `struct Light` of wgsl/common/light.wgsl, packed by field name.

`pack_lights` gives the bytes of a storage buffer `array<Light>` (the struct's size is a
multiple of 16, so it is also the array stride); the kind constants are read from the WGSL.
"""

from __future__ import annotations

import math
import re

import numpy as np

from ..core.shaders import load_shader, struct_layout
from .loader import DirectionalLight, Light, PointLight, SpotLight

LIGHT_WGSL = "common/light.wgsl"
LIGHT_LAYOUT = struct_layout(LIGHT_WGSL, "Light")


def _kind(name: str) -> int:
    return int(re.search(rf"const {name}: u32 = (\d+)u;", load_shader(LIGHT_WGSL)).group(1))


KIND = {SpotLight: _kind("LIGHT_SPOT"), PointLight: _kind("LIGHT_POINT"),
        DirectionalLight: _kind("LIGHT_DIRECTIONAL")}


def _v4(v=(0.0, 0.0, 0.0)) -> np.ndarray:
    return np.array([*np.asarray(v, np.float64), 0.0])


def light_values(light: Light) -> dict:
    """The fields of `struct Light` for one light."""
    values = {"position": _v4(), "axis": _v4(), "intensity": _v4(), "cone": _v4(),
              "kind": KIND[type(light)], "_pad0": 0, "_pad1": 0, "_pad2": 0}
    if isinstance(light, DirectionalLight):
        values.update(axis=_v4(light.direction), intensity=_v4(light.irradiance))
        return values
    values.update(position=_v4(light.position), intensity=_v4(light.intensity))
    if isinstance(light, SpotLight):
        cutoff = math.radians(light.cutoff_deg)
        values.update(axis=_v4(light.axis),
                      cone=np.array([cutoff, math.radians(light.beam_width_deg), math.cos(cutoff), 0.0]))
    return values


def pack_lights(lights: list[Light]) -> np.ndarray:
    """uint8 bytes of `array<Light>`, in the order of `lights`."""
    out = np.zeros(len(lights) * LIGHT_LAYOUT.size, np.uint8)
    for i, light in enumerate(lights):
        LIGHT_LAYOUT.pack(light_values(light), out[i * LIGHT_LAYOUT.size : (i + 1) * LIGHT_LAYOUT.size])
    return out


def light_power(light: Light, scene_radius: float) -> np.ndarray:
    """Flux per channel [W] that the light sends toward a scene of that bounding radius: a spot's
    or point light's whole power, and for a directional light what crosses a disc of the radius
    perpendicular to it (E·πR²: every ray that can reach the scene)."""
    if isinstance(light, DirectionalLight):
        return light.irradiance * math.pi * scene_radius**2
    return light.power()
