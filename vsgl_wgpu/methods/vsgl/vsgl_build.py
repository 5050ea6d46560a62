"""VSGL construction from the RSM mip pyramid: every cluster of one level, an importance-driven
cut through the pyramid (flagged, scanned and filled in three dispatches), or kernels filtered
around importance samples (vsgl_fis.wgsl, one dispatch)."""

from __future__ import annotations

from dataclasses import dataclass

from ...core.graph import Buffer, FrameGraph
from ...core.passes import add_compute
from .rsm_mips import cluster_count

VSGL_BYTES = 80  # struct Vsgl
CUT_HEADER = 16  # [VSGL count, 0, 0, 0]


@dataclass(frozen=True)
class Vsgls:
    lights: Buffer  # struct Vsgl, up to one per pyramid cluster
    cut: Buffer  # [VSGL count, 0, 0, 0, per pyramid cluster: its slot in the cut placement]


def vsgl_build_passes(g: FrameGraph, frame, params, clusters: Buffer, rsm_size: int,
                      placement: str, count: int) -> Vsgls:
    n = cluster_count(rsm_size)
    out = Vsgls(g.buffer("vsgl.lights", VSGL_BYTES * rsm_size * rsm_size),
                g.buffer("vsgl.cut", CUT_HEADER + 4 * n))

    def stage(entry, invocations, name, shader="vsgl/vsgl_build.wgsl", lights=True):
        bindings = {"frame": frame, "params": params, "clusters": clusters, "cut": out.cut}
        if lights:
            bindings["vsgls"] = out.lights
        if entry == "cut_scan":
            del bindings["frame"]
        add_compute(g, name, shader, bindings, entry_point=entry, invocations=invocations)

    if placement == "level":
        stage("level", count, "vsgl_build")
    elif placement.startswith("fis"):
        stage("main", count, "vsgl_fis", shader="vsgl/vsgl_fis.wgsl")
    else:
        stage("cut_mark", n, "vsgl_cut_mark", lights=False)
        stage("cut_scan", 1, "vsgl_cut_scan", lights=False)
        stage("cut_build", n, "vsgl_build")
    return out
