"""ISM pull-push (wgsl/ism_pull_push.wgsl): one workgroup per tile walks its own pyramid, so no
texel is ever read across tiles; `pull` builds levels 1..L, `push` fills levels L−1..0."""

from __future__ import annotations

import wgpu

from ..graph import BufferSpec
from .base import ComputePass


def ism_pull_push_passes(frame, params: wgpu.GPUBuffer, depth: BufferSpec,
                         count: int) -> list[ComputePass]:
    return [ComputePass(name=f"ism_{entry}", shader="ism_pull_push.wgsl", entry_point=entry,
                         frame=frame, buffers=(params,), reads=(), writes=(depth,),
                         workgroups=(count, 1, 1))
            for entry in ("pull", "push")]
