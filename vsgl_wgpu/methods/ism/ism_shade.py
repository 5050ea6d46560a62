"""ISM shading (wgsl/ism/ism_shade.wgsl): VPL sum with ISM visibility, interleaved; the blur that
follows it is rsm_blur.wgsl (its GatherParams packed from IsmSettings)."""

from __future__ import annotations

from ...core.graph import Buffer, FrameGraph, Texture
from ...core.passes import WORKGROUP, add_compute
from ...frame.gbuffer import GBuffer
from ..rsm.settings import PARAMS_LAYOUT as GATHER_PARAMS


def class_major_size(size: tuple[int, int], interleave: int) -> tuple[int, int]:
    """The invocations' extent of an interleaved pass run class by class (interleave.wgsl
    class_pixel): I × I sub-images of ⌈W/I⌉ × ⌈H/I⌉ pixels, each padded to whole workgroups."""
    def span(n):
        sub = -(-n // interleave)
        return -(-sub // WORKGROUP) * WORKGROUP
    return interleave * span(size[0]), interleave * span(size[1])


def ism_shade_pass(g: FrameGraph, frame, params, gbuffer: GBuffer, vpls: Buffer, depth: Buffer,
                   interleave: int) -> Texture:
    """`interleave`: IsmSettings.interleave, which shapes the dispatch."""
    out = g.texture("ism.raw", "rgba32float", gbuffer.size)
    add_compute(g, "ism_shade", "ism/ism_shade.wgsl", {
        "frame": frame, "ism": params, "vpls": vpls, "depth": depth,
        "gbuffer_position": gbuffer.position, "gbuffer_normal": gbuffer.normal,
        "gbuffer_material": gbuffer.material, "indirect_out": out,
    }, size=class_major_size(out.size, interleave))
    return out


def blur_params(normal_cos: float, distance_rel: float):
    return GATHER_PARAMS.pack({
        "samples": 0, "low_factor": 1, "rotate": 1, "_pad": 0, "vpl_offset": 0.0,
        "vpl_clamp": 0.0, "normal_cos": normal_cos, "distance_rel": distance_rel,
    })
