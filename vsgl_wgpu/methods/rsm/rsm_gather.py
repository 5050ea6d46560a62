"""RSM gather: indirect light from the RSM's VPLs, on the full or the low-resolution grid, and
its `refine` entry point for the pixels that interpolation could not fill (indirect dispatch)."""

from __future__ import annotations

from ...core.graph import Buffer, FrameGraph, Texture
from ...core.passes import add_compute
from ...frame.gbuffer import GBuffer
from ...frame.rsm import Rsm


def _inputs(frame, params, pattern, gbuffer: GBuffer, rsm: Rsm) -> dict:
    return {"frame": frame, "params": params, "pattern": pattern,
            "gbuffer_position": gbuffer.position, "gbuffer_normal": gbuffer.normal,
            "gbuffer_material": gbuffer.material, "rsm_position": rsm.position,
            "rsm_normal": rsm.normal, "rsm_flux": rsm.flux}


def rsm_gather_pass(g: FrameGraph, frame, params, pattern, gbuffer: GBuffer, rsm: Rsm,
                    size: tuple[int, int], full: bool) -> Texture:
    """The gather over a `size` grid (the screen, or the low-resolution grid)."""
    name = "rsm_gather_full" if full else "rsm_gather"
    out = g.texture(f"{name}.out", "rgba32float", size)
    add_compute(g, name, "rsm/rsm_gather.wgsl",
                {**_inputs(frame, params, pattern, gbuffer, rsm), "indirect_out": out},
                entry_point="gather_full" if full else "gather_sampled", size=size)
    return out


def rsm_refine_pass(g: FrameGraph, frame, params, pattern, gbuffer: GBuffer, rsm: Rsm,
                    indirect: Texture, refine_list: Buffer) -> None:
    """Gathers the listed pixels into `indirect`, after the interpolation wrote the rest."""
    add_compute(g, "rsm_refine", "rsm/rsm_gather.wgsl",
                {**_inputs(frame, params, pattern, gbuffer, rsm), "indirect_out": indirect,
                 "refine_list": refine_list},
                entry_point="refine", indirect=refine_list)
