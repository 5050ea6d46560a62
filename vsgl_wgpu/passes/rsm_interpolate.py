"""Screen-space interpolation of the low-resolution RSM gather; lists the pixels to refine."""

from ..resources import (GBUFFER_NORMAL, GBUFFER_POSITION, INDIRECT, RSM_GATHER_LOW,
                         RSM_REFINE_LIST, RSM_REFINED)
from .base import ComputePass


def rsm_interpolate_pass(frame, params) -> ComputePass:
    return ComputePass(
        name="rsm_interpolate",
        shader="rsm_interpolate.wgsl",
        frame=frame,
        buffers=(params,),
        reads=(GBUFFER_POSITION, GBUFFER_NORMAL, RSM_GATHER_LOW),
        writes=(INDIRECT, RSM_REFINED, RSM_REFINE_LIST),
        clear=(RSM_REFINE_LIST,),
    )
