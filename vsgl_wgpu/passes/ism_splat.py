"""ISM splatting (wgsl/ism_splat.wgsl): clear the atlas, then every VPL's point subset projected
into its paraboloid tile with atomicMin on u32 depths (2D dispatch: points × VPLs)."""

from __future__ import annotations

import wgpu

from ..graph import BufferSpec
from .base import ComputePass


def ism_splat_passes(frame, params: wgpu.GPUBuffer, points: BufferSpec, vpls: BufferSpec,
                     depth: BufferSpec, count: int, tile: int, per_vpl: int) -> list[ComputePass]:
    def make(name, entry, groups):
        return ComputePass(
            name=name, shader="ism_splat.wgsl", entry_point=entry, frame=frame,
            buffers=(params,), reads=(points, vpls), writes=(depth,), workgroups=groups,
        )

    return [make("ism_clear", "clear", (-(-tile * tile // 64), count, 1)),
            make("ism_splat", "splat", (-(-per_vpl // 64), count, 1))]
