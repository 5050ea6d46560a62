"""ISM splatting (wgsl/ism/ism_splat.wgsl): clear the atlas, then every VPL's point subset projected
into its paraboloid tile with atomicMin on u32 depths (2D dispatch: points × VPLs)."""

from __future__ import annotations

from ...core.graph import Buffer, FrameGraph
from ...core.passes import add_compute


def ism_splat_passes(g: FrameGraph, params, points: Buffer, vpls: Buffer, count: int, tile: int,
                     tile_words: int, per_vpl: int) -> Buffer:
    """The depth atlas: one u32 pyramid of `tile_words` words per VPL."""
    depth = g.buffer("ism.depth", 4 * count * tile_words)
    add_compute(g, "ism_clear", "ism/ism_splat.wgsl", {"params": params, "depth": depth},
                entry_point="clear", workgroups=(-(-tile * tile // 64), count, 1))
    add_compute(g, "ism_splat", "ism/ism_splat.wgsl",
                {"params": params, "points": points, "vpls": vpls, "depth": depth},
                entry_point="splat", workgroups=(-(-per_vpl // 64), count, 1))
    return depth
