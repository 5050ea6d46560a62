"""VSGL shading: every pixel's indirect light from every VSGL, analytically (diffuse, glossy)."""

from ..resources import (GBUFFER_MATERIAL, GBUFFER_NORMAL, GBUFFER_POSITION, INDIRECT, VSGL_CUT,
                         VSGLS)
from .base import ComputePass


def vsgl_shade_pass(frame, params) -> ComputePass:
    return ComputePass(
        name="vsgl_shade",
        shader="vsgl_shade.wgsl",
        frame=frame,
        buffers=(params,),
        reads=(GBUFFER_POSITION, GBUFFER_NORMAL, GBUFFER_MATERIAL, VSGLS, VSGL_CUT),
        writes=(INDIRECT,),
    )
