"""RSM mip pyramid: level 0 from the RSM textures, then one 2×2 reduction dispatch per level,
all in one compute pass (each dispatch sees the previous one's writes)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import wgpu

from ...core.graph import Buffer, FrameGraph, Pass
from ...core.passes import WORKGROUP, BufferRange, ShaderBindings, cached_pipeline
from ...core.shaders import load_shader
from ...frame.rsm import Rsm

SHADER = "vsgl/rsm_mips.wgsl"
LEVEL_STRIDE = 256  # min-storage-buffer-offset-alignment
CLUSTER_BYTES = 80  # struct Cluster


def mip_levels(rsm_size: int) -> int:
    return int(rsm_size).bit_length()  # R, R/2, ..., 1


def cluster_count(rsm_size: int) -> int:
    """Clusters in the whole pyramid: R² + (R/2)² + ... + 1."""
    return sum(4**k for k in range(mip_levels(rsm_size)))


def rsm_mips_pass(g: FrameGraph, frame, rsm: Rsm, sg_diffuse: bool) -> Buffer:
    """The pyramid's clusters (struct Cluster), level after level from the finest."""
    r = rsm.size
    if r & (r - 1):
        raise ValueError(f"the RSM mip pyramid needs a power-of-two RSM size, got {r}")
    clusters = g.buffer("rsm.clusters", CLUSTER_BYTES * cluster_count(r))
    levels = mip_levels(r)
    # one 16-byte Level record per dispatch, each at its own aligned offset
    table = np.zeros((levels, LEVEL_STRIDE // 4), np.uint32)
    for lvl in range(levels):
        table[lvl, :3] = lvl, max(r >> lvl, 1), int(sg_diffuse)
    level_buffer = g.device.create_buffer_with_data(
        label="rsm_mips.levels", data=table.tobytes(), usage=wgpu.BufferUsage.STORAGE)
    level0 = BufferRange(level_buffer, 0, 16)
    leaf = ShaderBindings("rsm_mips", SHADER, ("leaf",), {
        "frame": frame, "lvl": level0, "rsm_position": rsm.position, "rsm_normal": rsm.normal,
        "rsm_flux": rsm.flux, "clusters": clusters})
    reduce = ShaderBindings("rsm_mips", SHADER, ("reduce",),
                            {"frame": frame, "lvl": level0, "clusters": clusters})
    leaf.register(g)
    g.add(RsmMipsPass(leaf, reduce, level_buffer, levels, r))
    return clusters


@dataclass(eq=False)
class RsmMipsPass(Pass):
    leaf: ShaderBindings
    reduce: ShaderBindings
    level_buffer: wgpu.GPUBuffer
    levels: int
    rsm_size: int
    name: str = "rsm_mips"
    kind: ClassVar[str] = "compute"

    def __post_init__(self) -> None:
        self.shader = SHADER
        self.reads = self.leaf.reads
        self.writes = self.leaf.writes

    def build(self, graph: FrameGraph) -> None:
        device = graph.device
        self.dispatches = []
        for entry, bindings, lvl_range in (("leaf", self.leaf, [0]),
                                           ("reduce", self.reduce, range(1, self.levels))):
            def make(entry=entry, bindings=bindings):
                module = device.create_shader_module(label=SHADER, code=load_shader(SHADER))
                layouts = bindings.layouts(device, wgpu.ShaderStage.COMPUTE)
                return layouts, device.create_compute_pipeline(
                    label=f"rsm_mips.{entry}",
                    layout=device.create_pipeline_layout(bind_group_layouts=layouts),
                    compute={"module": module, "entry_point": entry})

            layouts, pipeline = cached_pipeline(
                graph, ("compute", SHADER, entry, tuple(bindings.decls)), make)
            for lvl in lvl_range:
                groups = bindings.bind_groups(graph, layouts, {
                    "lvl": BufferRange(self.level_buffer, lvl * LEVEL_STRIDE, 16)})
                n = -(-max(self.rsm_size >> lvl, 1) // WORKGROUP)
                self.dispatches.append((pipeline, groups, n))

    def encode(self, encoder, timestamp_writes) -> None:
        kw = {"timestamp_writes": timestamp_writes} if timestamp_writes else {}
        cp = encoder.begin_compute_pass(label=self.name, **kw)
        for pipeline, groups, n in self.dispatches:
            cp.set_pipeline(pipeline)
            for i, group in enumerate(groups):
                cp.set_bind_group(i, group)
            cp.dispatch_workgroups(n, n, 1)
        cp.end()
