"""Direct light of one light view with shadow-map visibility (compute, one invocation per
pixel)."""

from __future__ import annotations

from ..core.graph import FrameGraph, Texture
from ..core.passes import add_compute
from .gbuffer import GBuffer
from .shadow import ShadowMap


def direct_pass(g: FrameGraph, frame, gbuffer: GBuffer, shadow: ShadowMap) -> Texture:
    out = g.texture("radiance.direct", "rgba32float", gbuffer.size)
    add_compute(g, "direct", "frame/direct.wgsl", {
        "frame": frame, "gbuffer_position": gbuffer.position, "gbuffer_normal": gbuffer.normal,
        "gbuffer_material": gbuffer.material, "shadow_map": shadow.distance, "direct_out": out,
    }, size=out.size)
    return out
