"""Direct light from the spot with shadow-map visibility (compute, one invocation per pixel)."""

from __future__ import annotations

from ..core.graph import FrameGraph, Texture
from ..core.passes import add_compute
from .gbuffer import GBuffer
from .rsm import Rsm


def direct_pass(g: FrameGraph, frame, gbuffer: GBuffer, rsm: Rsm) -> Texture:
    out = g.texture("radiance.direct", "rgba32float", gbuffer.size)
    add_compute(g, "direct", "frame/direct.wgsl", {
        "frame": frame, "gbuffer_position": gbuffer.position, "gbuffer_normal": gbuffer.normal,
        "gbuffer_material": gbuffer.material, "rsm_position": rsm.position, "direct_out": out,
    }, size=out.size)
    return out
