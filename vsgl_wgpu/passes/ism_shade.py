"""ISM shading (wgsl/ism_shade.wgsl): VPL sum with ISM visibility, interleaved; the blur that
follows it is rsm_blur.wgsl (its GatherParams packed from IsmSettings)."""

from __future__ import annotations

import dataclasses

import wgpu

from ..graph import BufferSpec, TextureSpec
from ..resources import GBUFFER_MATERIAL, GBUFFER_NORMAL, GBUFFER_POSITION
from ..rsm_settings import PARAMS_LAYOUT as GATHER_PARAMS
from .base import ComputePass
from .rsm_blur import rsm_blur_pass


def ism_shade_pass(frame, params: wgpu.GPUBuffer, vpls: BufferSpec, depth: BufferSpec,
                   out: TextureSpec) -> ComputePass:
    return ComputePass(
        name="ism_shade",
        shader="ism_shade.wgsl",
        frame=frame,
        buffers=(params,),
        reads=(vpls, depth, GBUFFER_POSITION, GBUFFER_NORMAL, GBUFFER_MATERIAL),
        writes=(out,),
    )


def blur_params(normal_cos: float, distance_rel: float):
    return GATHER_PARAMS.pack({
        "samples": 0, "low_factor": 1, "rotate": 1, "_pad": 0, "vpl_offset": 0.0,
        "vpl_clamp": 0.0, "normal_cos": normal_cos, "distance_rel": distance_rel,
    })


def ism_blur_pass(frame, gather_params: wgpu.GPUBuffer, src: TextureSpec,
                  dst: TextureSpec) -> ComputePass:
    return dataclasses.replace(rsm_blur_pass(frame, gather_params, src, dst), name="ism_blur")
