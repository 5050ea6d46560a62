"""VSGL construction from the RSM mip pyramid: every cluster of one level, an importance-driven
cut through the pyramid (marked top-down level by level, its blocks' members scanned, then every
member given its slot and built: three passes), or kernels filtered around importance samples
(vsgl_fis.wgsl, one dispatch). A pyramid VSGL also gets its sub-lights, the clusters two levels
down, which shade in its stead near it (vsgl_shade.wgsl near_weight4)."""

from __future__ import annotations

from dataclasses import dataclass

from ...core.graph import Buffer, FrameGraph
from ...core.passes import add_compute
from ...core.shaders import struct_layout
from .level_steps import Step, add_level_steps
from .rsm_mips import cluster_count, mip_levels

VSGL = struct_layout("common/vsgl.wgsl", "Vsgl")
VSGL_BYTES = VSGL.size
CUT_HEADER = 16  # [VSGL count, 0, 0, 0]
NOT_IN_CUT, ABOVE_CUT = 0xFFFFFFFF, 0xFFFFFFFE  # a cluster outside the cut: below it, above it
BLOCK = 64  # clusters per block of the cut (vsgl_build.wgsl)
NEAR_SUBLIGHTS = 16  # near-list slots per VSGL (common/vsgl.wgsl)
SHADER = "vsgl/vsgl_build.wgsl"


@dataclass(frozen=True)
class Vsgls:
    lights: Buffer  # struct Vsgl, up to one per pyramid cluster
    # [VSGL count, 0, 0, 0, per pyramid cluster: its slot in the cut placement, NOT_IN_CUT or
    # ABOVE_CUT (vsgl_build.wgsl)]
    cut: Buffer
    near: Buffer  # struct Vsgl, NEAR_SUBLIGHTS per VSGL: its sub-lights


def vsgl_build_passes(g: FrameGraph, frame, params, clusters: Buffer, rsm_size: int,
                      placement: str, count: int, near_lights: int) -> Vsgls:
    """`near_lights`: the VSGLs that get sub-lights (VsglSettings.near_lights); with 0 the near
    list holds one Vsgl, too few for any VSGL's slots, and the build writes none."""
    n = cluster_count(rsm_size)
    out = Vsgls(g.buffer("vsgl.lights", VSGL_BYTES * rsm_size * rsm_size),
                g.buffer("vsgl.cut", CUT_HEADER + 4 * n),
                g.buffer("vsgl.near", VSGL_BYTES * max(NEAR_SUBLIGHTS * near_lights, 1)))

    def stage(entry, name, shader=SHADER, **dispatch):
        bindings = {"frame": frame, "params": params, "clusters": clusters, "cut": out.cut,
                    "vsgls": out.lights}
        if shader == SHADER:
            bindings["near"] = out.near
        add_compute(g, name, shader, bindings, entry_point=entry, **dispatch)

    if placement == "level":
        stage("level", "vsgl_build", invocations=count)
    elif placement.startswith("fis"):
        stage("main", "vsgl_fis", shader="vsgl/vsgl_fis.wgsl", invocations=count)
    else:
        cut_passes(g, frame, params, clusters, rsm_size, out)
    return out


def cut_passes(g: FrameGraph, frame, params, clusters: Buffer, rsm_size: int, out: Vsgls) -> None:
    """The cut: marked top-down (one dispatch per level of BLOCK clusters or more, one for the
    small levels of the top), its blocks' members scanned, every member given its slot."""
    blocks = -(-cluster_count(rsm_size) // BLOCK)
    members = g.buffer("vsgl.cut_blocks", 4 * blocks)
    levels = mip_levels(rsm_size)
    small = [lvl for lvl in range(levels) if (rsm_size >> lvl) ** 2 < BLOCK]
    steps = [Step("cut_mark", (levels - 1, small[0]), (1, 1, 1))]
    steps += [Step("cut_mark", (lvl, lvl), (-(-(rsm_size >> lvl) ** 2 // BLOCK // 64), 1, 1))
              for lvl in reversed(range(small[0]))]
    common = {"params": params, "frame": frame, "clusters": clusters, "cut": out.cut,
              "blocks": members}
    add_level_steps(g, "vsgl_cut_mark", SHADER, "mark_levels", {"cut_mark": common}, steps)
    add_compute(g, "vsgl_cut_scan", SHADER, {"cut": out.cut, "blocks": members},
                entry_point="cut_scan", workgroups=(1, 1, 1))
    add_compute(g, "vsgl_build", SHADER, {**common, "vsgls": out.lights, "near": out.near},
                entry_point="cut_build", invocations=blocks)
