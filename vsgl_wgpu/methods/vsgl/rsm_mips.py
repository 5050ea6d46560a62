"""RSM mip pyramid: levels 0-2 from the RSM textures in one dispatch (4×4 leaves per invocation,
summed in registers), then one 2×2 dispatch per level of the top, all in one compute pass (each
dispatch sees the previous one's writes).

Measured on lavapipe (CPU time of the pass, Cornell box, RSM 512², 2 cores): one dispatch per
level, each reading the previous level back, cost 64-75 ms, 14 of them the leaves and 38 the
first 2×2 sums (reading an 80-byte cluster, as they were then, back costs ~3× writing it); this
layout 26 ms, the level-2 readback 2.6 of them. Tried and measured slower: workgroup reductions (16×16 leaves per
8×8 workgroup, 5 KiB of workgroup memory) 3× the level-by-level dispatches; 8×8 blocks in
nested loops (three levels per dispatch) 30 ms, in one Morton-order loop 40 ms (llvmpipe masks
every register write inside control flow)."""

from __future__ import annotations

from ...core.graph import Buffer, FrameGraph
from ...core.shaders import struct_layout
from ...frame.rsm import Rsm
from .level_steps import Step, add_level_steps

SHADER = "vsgl/rsm_mips.wgsl"
CLUSTER = struct_layout("common/cluster.wgsl", "Cluster")
CLUSTER_BYTES = CLUSTER.size


def mip_levels(rsm_size: int) -> int:
    return int(rsm_size).bit_length()  # R, R/2, ..., 1


def cluster_count(rsm_size: int) -> int:
    """Clusters in the whole pyramid: R² + (R/2)² + ... + 1."""
    return sum(4**k for k in range(mip_levels(rsm_size)))


def rsm_mips_pass(g: FrameGraph, frame, rsm: Rsm, sg_diffuse: bool) -> Buffer:
    """The pyramid's clusters (struct Cluster), level after level from the finest."""
    r = rsm.size
    if r < 4 or r & (r - 1):
        raise ValueError(f"the RSM mip pyramid needs a power-of-two RSM size of 4 or more, got {r}")
    clusters = g.buffer("rsm.clusters", CLUSTER_BYTES * cluster_count(r))
    n = -(-r // 32)  # workgroups per side: 8×8 invocations of 4×4 leaves
    steps = [Step("leaf", (0, r, int(sg_diffuse)), (n, n, 1))]
    for level in range(2, mip_levels(r) - 1):
        n = -(-(r >> level) // 16)  # 8×8 invocations of 2×2 clusters
        steps.append(Step("reduce", (level, r >> level, int(sg_diffuse)), (n, n, 1)))
    add_level_steps(g, "rsm_mips", SHADER, "lvl", {
        "leaf": {"frame": frame, "rsm_position": rsm.position, "rsm_normal": rsm.normal,
                 "rsm_flux": rsm.flux, "clusters": clusters},
        "reduce": {"frame": frame, "clusters": clusters}}, steps)
    return clusters
