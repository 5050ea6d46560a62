"""ISM point cloud: world positions of the scene's (triangle id, barycentrics) samples, one
invocation per point, from the scene's vertex buffer (so that the points follow moving geometry).
Also `DispatchPass`, a compute pass with explicit workgroup counts, used by the ISM passes."""

from __future__ import annotations

from dataclasses import dataclass

import wgpu

from ..graph import BufferSpec
from .base import ComputePass


@dataclass(eq=False)
class DispatchPass(ComputePass):
    """A ComputePass dispatching exactly `groups` workgroups (the shader's workgroup size)."""

    groups_xyz: tuple[int, int, int] = (1, 1, 1)

    def build(self, graph) -> None:
        super().build(graph)
        if max(self.groups_xyz) > graph.device.limits["max-compute-workgroups-per-dimension"]:
            raise ValueError(f"{self.name}: {self.groups_xyz} workgroups exceed the limit")
        self.groups = self.groups_xyz[:2]
        self._gz = self.groups_xyz[2]

    def encode(self, encoder, timestamp_writes) -> None:
        for buf in self.clear_buffers:
            encoder.clear_buffer(buf)
        kw = {"timestamp_writes": timestamp_writes} if timestamp_writes else {}
        cp = encoder.begin_compute_pass(label=self.name, **kw)
        cp.set_pipeline(self.pipeline)
        cp.set_bind_group(0, self.bind_group)
        cp.dispatch_workgroups(*self.groups, self._gz)
        cp.end()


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
