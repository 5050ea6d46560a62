"""ISM point cloud: world positions of the scene's (triangle id, barycentrics) samples, one
invocation per point, from the scene's vertex buffer (so that the points follow moving geometry)."""

from __future__ import annotations

import wgpu

from ..graph import BufferSpec
from .base import ComputePass


def ism_points_pass(frame, params: wgpu.GPUBuffer, samples: wgpu.GPUBuffer,
                    vertices: wgpu.GPUBuffer, points: BufferSpec, count: int) -> ComputePass:
    return ComputePass(
        name="ism_points",
        shader="ism_points.wgsl",
        frame=frame,
        buffers=(params, samples, vertices),
        reads=(),
        writes=(points,),
        invocations=count,
    )
