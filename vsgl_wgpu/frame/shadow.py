"""Shadow map of one light view: distances to the nearest surface, at its own resolution (the
direct light's visibility; the RSM only feeds the indirect light)."""

from __future__ import annotations

from dataclasses import dataclass

from ..core.graph import FrameGraph, Texture
from ..core.passes import add_scene_raster

NO_OCCLUDER = 1e30  # the clear value: where the light sees no surface (wgsl LIGHT_FAR)


@dataclass(frozen=True)
class ShadowMap:
    distance: Texture  # r32float: light_distance of the nearest surface per texel
    depth: Texture


def shadow_pass(g: FrameGraph, frame, scene, size: int) -> ShadowMap:
    sm = ShadowMap(g.texture("shadow.distance", "r32float", (size, size)),
                   g.texture("shadow.depth", "depth32float", (size, size)))
    add_scene_raster(g, "shadow", "frame/shadow_map.wgsl", scene, {"frame": frame},
                     targets=(sm.distance,), depth=sm.depth,
                     clear=(NO_OCCLUDER, 0.0, 0.0, 0.0))
    return sm
