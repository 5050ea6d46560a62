"""ISM's near field (wgsl/ism/ism_near.wgsl): the RSM texels within the VPLs' spacing of each
receiver, gathered in cells shaded as surface patches and added to the VPLs' share (the split:
common/ism_near.wgsl)."""

from __future__ import annotations

from ...core.graph import Buffer, FrameGraph, Texture
from ...core.passes import add_compute
from ...frame.gbuffer import GBuffer
from ...frame.rsm import Rsm


def ism_near_pass(g: FrameGraph, frame, params, gbuffer: GBuffer, rsm: Rsm, cdf: Buffer,
                  far: Texture) -> Texture:
    """`far` (the VPLs' share, blurred) plus the near field."""
    out = g.texture("ism_near.out", "rgba32float", gbuffer.size)
    add_compute(g, "ism_near", "ism/ism_near.wgsl", {
        "frame": frame, "ism": params, "cdf": cdf, "gbuffer_position": gbuffer.position,
        "gbuffer_normal": gbuffer.normal, "gbuffer_material": gbuffer.material,
        "rsm_position": rsm.position, "rsm_normal": rsm.normal, "rsm_flux": rsm.flux,
        "far": far, "indirect_out": out,
    }, size=out.size)
    return out
