"""Direct light from the spot with shadow-map visibility (compute, one invocation per pixel)."""

from ..resources import DIRECT, GBUFFER_MATERIAL, GBUFFER_NORMAL, GBUFFER_POSITION, RSM_POSITION
from .base import ComputePass


def direct_pass(frame) -> ComputePass:
    return ComputePass(
        name="direct",
        shader="direct.wgsl",
        frame=frame,
        reads=(GBUFFER_POSITION, GBUFFER_NORMAL, GBUFFER_MATERIAL, RSM_POSITION),
        writes=(DIRECT,),
    )
