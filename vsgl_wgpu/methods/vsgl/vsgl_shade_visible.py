"""VSGL shading with visibility (wgsl/vsgl/vsgl_shade_visible.wgsl): every pixel's indirect light
from the VSGLs of its interleaved class, analytically, with and without the VSGLs' imperfect
shadow map lookups."""

from __future__ import annotations

from dataclasses import dataclass

from ...core.graph import Buffer, FrameGraph, Texture
from ...core.passes import add_compute
from ...frame.gbuffer import GBuffer
from ..ism.ism_shade import class_major_size
from .vsgl_build import Vsgls
from .vsgl_visibility import VsglShadowMaps


@dataclass(frozen=True)
class ClassLight:
    shadowed: Texture    # the class's VSGLs times their visibility (× N / class size)
    unshadowed: Texture  # the same VSGLs without it


def vsgl_shade_visible_pass(g: FrameGraph, frame, params, gbuffer: GBuffer, vsgls: Vsgls,
                            maps: VsglShadowMaps, classes: Buffer,
                            interleave: int) -> ClassLight:
    """`interleave`: the maps' I (IsmSettings.interleave), which shapes the dispatch."""
    out = ClassLight(g.texture("vsgl_shade_visible.out", "rgba32float", gbuffer.size),
                     g.texture("vsgl_shade_visible.unshadowed", "rgba32float", gbuffer.size))
    add_compute(g, "vsgl_shade_visible", "vsgl/vsgl_shade_visible.wgsl", {
        "frame": frame, "params": params, "gbuffer_position": gbuffer.position,
        "gbuffer_normal": gbuffer.normal, "gbuffer_material": gbuffer.material,
        "vsgls": vsgls.lights, "cut": vsgls.cut, "ism": maps.params, "tiles": maps.tiles,
        "depth": maps.depth, "indirect_out": out.shadowed, "unshadowed_out": out.unshadowed,
        "classes": classes,
    }, size=class_major_size(gbuffer.size, interleave))
    return out
