"""Reflective shadow map: one light view's raster of position, normal and reflected flux per
texel, for the indirect light (the direct light has its own shadow map, frame/shadow.py)."""

from __future__ import annotations

from dataclasses import dataclass

from ..core.graph import FrameGraph, Texture
from ..core.passes import add_scene_raster


@dataclass(frozen=True)
class Rsm:
    """Every texel a VPL (Dachsbacher & Stamminger 2005)."""

    position: Texture  # rgba32float: xyz, w = 1 where covered
    normal: Texture  # rgba16float: shading normal toward the light, w = diffuse weight
    flux: Texture  # rgba16float: albedo·Φ_in / (texel area · flux unit), a = GGX α
    depth: Texture

    @property
    def size(self) -> int:
        return self.position.size[0]


def rsm_pass(g: FrameGraph, frame, scene, size: int) -> Rsm:
    rsm = Rsm(g.texture("rsm.position", "rgba32float", (size, size)),
              g.texture("rsm.normal", "rgba16float", (size, size)),
              g.texture("rsm.flux", "rgba16float", (size, size)),
              g.texture("rsm.depth", "depth32float", (size, size)))
    add_scene_raster(g, "rsm", "frame/rsm.wgsl", scene, {"frame": frame, "materials": scene.materials,
                                                      "surface": scene.surface},
                     targets=(rsm.position, rsm.normal, rsm.flux), depth=rsm.depth,
                     constants=scene.constants)
    return rsm
