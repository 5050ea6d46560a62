"""VSGL shading with visibility (wgsl/vsgl/vsgl_shade_visible.wgsl): every pixel's indirect light
from every VSGL, analytically, times the VSGL's imperfect shadow map lookup."""

from __future__ import annotations

from ...core.graph import FrameGraph, Texture
from ...core.passes import add_compute
from ...frame.gbuffer import GBuffer
from .vsgl_build import Vsgls
from .vsgl_visibility import VsglShadowMaps


def vsgl_shade_visible_pass(g: FrameGraph, frame, params, gbuffer: GBuffer, vsgls: Vsgls,
                            maps: VsglShadowMaps) -> Texture:
    out = g.texture("vsgl_shade_visible.out", "rgba32float", gbuffer.size)
    add_compute(g, "vsgl_shade_visible", "vsgl/vsgl_shade_visible.wgsl", {
        "frame": frame, "params": params, "gbuffer_position": gbuffer.position,
        "gbuffer_normal": gbuffer.normal, "gbuffer_material": gbuffer.material,
        "vsgls": vsgls.lights, "cut": vsgls.cut, "ism": maps.params, "tiles": maps.tiles,
        "depth": maps.depth, "indirect_out": out,
    }, size=out.size)
    return out
