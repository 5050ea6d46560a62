"""Geometry-aware blurs that average out an interleaved gather's 4×4 pattern (rsm_blur.wgsl):
`box` for RSM's rotated pattern, `tent` for ISM's and VSGL's interleaved lights."""

from __future__ import annotations

from ...core.graph import FrameGraph, Texture
from ...core.passes import add_compute
from ...frame.gbuffer import GBuffer


def rsm_blur_pass(g: FrameGraph, frame, params, gbuffer: GBuffer, src: Texture,
                  name: str = "rsm_blur", reconstruction: str = "box") -> Texture:
    dst = g.texture(f"{name}.out", src.format, src.size)
    add_compute(g, name, "rsm/rsm_blur.wgsl", {
        "frame": frame, "params": params, "gbuffer_position": gbuffer.position,
        "gbuffer_normal": gbuffer.normal, "indirect_in": src, "indirect_out": dst,
    }, entry_point=reconstruction, size=dst.size)
    return dst
