"""Geometry-aware 4×4 blur that averages out the interleaved (rotated) gather pattern."""

from ..graph import TextureSpec
from ..resources import GBUFFER_NORMAL, GBUFFER_POSITION
from .base import ComputePass


def rsm_blur_pass(frame, params, src: TextureSpec, dst: TextureSpec) -> ComputePass:
    return ComputePass(
        name="rsm_blur",
        shader="rsm_blur.wgsl",
        frame=frame,
        buffers=(params,),
        reads=(GBUFFER_POSITION, GBUFFER_NORMAL, src),
        writes=(dst,),
        extent=dst.extent,
    )
