"""VSGL visibility by ratio (wgsl/vsgl/vsgl_shadow_ratio.wgsl): every VSGL's unshadowed light
times the blurred shadowed-to-unshadowed ratio of the pixel's interleaved class."""

from __future__ import annotations

from ...core.graph import FrameGraph, Texture
from ...core.passes import add_compute
from .vsgl_shade_visible import ClassLight


def vsgl_shadow_ratio_pass(g: FrameGraph, unshadowed: Texture, blurred: ClassLight) -> Texture:
    out = g.texture("vsgl_shadow_ratio.out", "rgba32float", unshadowed.size)
    add_compute(g, "vsgl_shadow_ratio", "vsgl/vsgl_shadow_ratio.wgsl", {
        "unshadowed_all": unshadowed, "shadowed_class": blurred.shadowed,
        "unshadowed_class": blurred.unshadowed, "indirect_out": out,
    }, size=out.size)
    return out
