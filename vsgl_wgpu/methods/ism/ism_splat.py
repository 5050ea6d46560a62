"""ISM splatting (wgsl/ism/ism_splat.wgsl): every VPL's point subset projected into its paraboloid
tile with atomicMin on u32 depths in workgroup memory, one workgroup per band of a tile (2D
dispatch: bands × VPLs); the bands are stored whole, so level 0 needs no clear."""

from __future__ import annotations

from ...core.graph import Buffer, FrameGraph
from ...core.passes import add_compute

BAND_WORDS = 4096  # ism_splat.wgsl: the texels of a tile one workgroup holds


def ism_splat_pass(g: FrameGraph, params, points: Buffer, vpls: Buffer, count: int, tile: int,
                   tile_words: int) -> Buffer:
    """The depth atlas: one u32 pyramid of `tile_words` words per VPL, level 0 written."""
    depth = g.buffer("ism.depth", 4 * count * tile_words)
    add_compute(g, "ism_splat", "ism/ism_splat.wgsl",
                {"params": params, "points": points, "vpls": vpls, "depth": depth},
                entry_point="splat", workgroups=(-(-tile * tile // BAND_WORDS), count, 1))
    return depth
