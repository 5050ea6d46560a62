"""ISM pull-push (wgsl/ism_pull_push.wgsl): one workgroup per tile walks its own pyramid, so no
texel is ever read across tiles; `pull` builds levels 1..L, `push` fills levels L−1..0."""

from __future__ import annotations

import wgpu

from ..graph import BufferSpec
from .ism_points import DispatchPass


def ism_pull_push_passes(frame, params: wgpu.GPUBuffer, depth: BufferSpec,
                         count: int) -> list[DispatchPass]:
    return [DispatchPass(name=f"ism_{entry}", shader="ism_pull_push.wgsl", entry_point=entry,
                         frame=frame, buffers=(params,), reads=(), writes=(depth,),
                         groups_xyz=(count, 1, 1))
            for entry in ("pull", "push")]
