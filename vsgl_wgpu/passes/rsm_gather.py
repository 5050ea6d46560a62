"""RSM gather: indirect light from the RSM's VPLs, on the full or the low-resolution grid, and
its `refine` entry point for the pixels that interpolation could not fill (indirect dispatch)."""

from __future__ import annotations

import wgpu

from ..graph import Extent, TextureSpec
from ..resources import (GBUFFER_MATERIAL, GBUFFER_NORMAL, GBUFFER_POSITION, INDIRECT, RSM_FLUX,
                         RSM_NORMAL, RSM_POSITION, RSM_REFINE_LIST)
from .base import ComputePass

_INPUTS = (GBUFFER_POSITION, GBUFFER_NORMAL, GBUFFER_MATERIAL, RSM_POSITION, RSM_NORMAL, RSM_FLUX)


def rsm_gather_pass(frame, params: wgpu.GPUBuffer, pattern: wgpu.GPUBuffer, out: TextureSpec,
                    full: bool) -> ComputePass:
    return ComputePass(
        name="rsm_gather_full" if full else "rsm_gather",
        shader="rsm_gather.wgsl",
        entry_point="gather_full" if full else "gather_sampled",
        frame=frame,
        buffers=(params, pattern),
        reads=_INPUTS,
        writes=(out,),
        extent=out.extent,
    )


def rsm_refine_pass(frame, params: wgpu.GPUBuffer, pattern: wgpu.GPUBuffer) -> ComputePass:
    return ComputePass(
        name="rsm_refine",
        shader="rsm_gather.wgsl",
        entry_point="refine",
        frame=frame,
        buffers=(params, pattern),
        reads=_INPUTS,
        writes=(INDIRECT,),
        work_list=(RSM_REFINE_LIST,),
        indirect=RSM_REFINE_LIST,
        extent=Extent.SCREEN,
    )
