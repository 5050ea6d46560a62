"""Screen-space interpolation of the low-resolution RSM gather; lists the pixels to refine."""

from __future__ import annotations

from dataclasses import dataclass

from ...core.graph import Buffer, FrameGraph, Texture
from ...core.passes import add_compute
from ...frame.gbuffer import GBuffer


@dataclass(frozen=True)
class Interpolated:
    indirect: Texture  # full resolution; refined pixels are filled by rsm_refine_pass
    refined: Texture  # debug: 1 where the pixel is left to refinement
    refine_list: Buffer  # [count, dispatch x, y, z, one packed pixel per refined pixel]


def rsm_interpolate_pass(g: FrameGraph, frame, params, gbuffer: GBuffer, low: Texture
                         ) -> Interpolated:
    w, h = gbuffer.size
    out = Interpolated(g.texture("rsm_gather.indirect", "rgba32float", (w, h)),
                       g.texture("rsm_gather.refined", "rgba8unorm", (w, h)),
                       g.buffer("rsm_gather.refine_list", 16 + 4 * w * h, indirect=True))
    add_compute(g, "rsm_interpolate", "rsm/rsm_interpolate.wgsl", {
        "frame": frame, "params": params, "gbuffer_position": gbuffer.position,
        "gbuffer_normal": gbuffer.normal, "indirect_low": low, "indirect_out": out.indirect,
        "refined_out": out.refined, "refine_list": out.refine_list,
    }, size=(w, h), clear=(out.refine_list,))
    return out
