"""RSM mip pyramid: level 0 from the RSM textures, then one 2×2 reduction dispatch per level,
all in one compute pass (each dispatch sees the previous one's writes)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import wgpu

from ..graph import FrameGraph, Pass, PassKind
from ..resources import RSM_CLUSTERS, RSM_FLUX, RSM_NORMAL, RSM_POSITION
from ..shaders import load_shader
from .base import WORKGROUP

LEVEL_STRIDE = 256  # min-storage-buffer-offset-alignment


def mip_levels(rsm_size: int) -> int:
    return int(rsm_size).bit_length()  # R, R/2, ..., 1


@dataclass(eq=False)
class RsmMipsPass(Pass):
    frame: wgpu.GPUBuffer
    sg_diffuse: bool = False  # diffuse VPLs as SG lobes (Tokuyoshi 2015) instead of cosines
    name: str = "rsm_mips"
    kind: PassKind = PassKind.COMPUTE
    reads: tuple = (RSM_POSITION, RSM_NORMAL, RSM_FLUX)
    writes: tuple = (RSM_CLUSTERS,)

    def build(self, graph: FrameGraph) -> None:
        device = graph.device
        module = device.create_shader_module(label="rsm_mips", code=load_shader("rsm_mips.wgsl"))
        r = graph.sizes[RSM_POSITION.extent][0]
        if r & (r - 1):
            raise ValueError(f"the RSM mip pyramid needs a power-of-two RSM size, got {r}")
        levels = mip_levels(r)
        # one 16-byte Level record per dispatch, each at its own aligned offset
        table = np.zeros((levels, LEVEL_STRIDE // 4), np.uint32)
        for lvl in range(levels):
            table[lvl, :3] = lvl, max(r >> lvl, 1), int(self.sg_diffuse)
        self.level_buffer = device.create_buffer_with_data(
            label="rsm_mips.levels", data=table.tobytes(), usage=wgpu.BufferUsage.STORAGE)
        clusters = graph.buffer(RSM_CLUSTERS)
        self.dispatches = []
        for entry, lvl_range in (("leaf", [0]), ("reduce", range(1, levels))):
            pipeline = device.create_compute_pipeline(
                label=f"rsm_mips.{entry}", layout="auto",
                compute={"module": module, "entry_point": entry})
            layout = pipeline.get_bind_group_layout(0)
            for lvl in lvl_range:
                entries = [(0, {"buffer": self.frame}),
                           (1, {"buffer": self.level_buffer, "offset": lvl * LEVEL_STRIDE,
                                "size": 16}),
                           (5, {"buffer": clusters})]
                if entry == "leaf":
                    entries += [(2, graph.view(RSM_POSITION)), (3, graph.view(RSM_NORMAL)),
                                (4, graph.view(RSM_FLUX))]
                group = device.create_bind_group(
                    layout=layout, entries=[{"binding": b, "resource": res} for b, res in entries])
                n = max(r >> lvl, 1)
                groups = (n + WORKGROUP - 1) // WORKGROUP
                self.dispatches.append((pipeline, group, groups))

    def encode(self, encoder, timestamp_writes) -> None:
        kw = {"timestamp_writes": timestamp_writes} if timestamp_writes else {}
        cp = encoder.begin_compute_pass(label=self.name, **kw)
        for pipeline, group, groups in self.dispatches:
            cp.set_pipeline(pipeline)
            cp.set_bind_group(0, group)
            cp.dispatch_workgroups(groups, groups, 1)
        cp.end()
