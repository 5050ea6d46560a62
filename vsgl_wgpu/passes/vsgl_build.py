"""VSGL construction: one spherical Gaussian light per cluster of the chosen RSM mip level."""

from ..resources import RSM_CLUSTERS, VSGLS
from .base import ComputePass


def vsgl_build_pass(frame, params, count: int) -> ComputePass:
    return ComputePass(
        name="vsgl_build",
        shader="vsgl_build.wgsl",
        frame=frame,
        buffers=(params,),
        reads=(RSM_CLUSTERS,),
        writes=(VSGLS,),
        invocations=count,
    )
