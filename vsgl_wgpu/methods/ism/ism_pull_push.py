"""ISM pull-push (wgsl/ism/ism_pull_push.wgsl): one workgroup per tile walks its own pyramid, so no
texel is ever read across tiles; one dispatch builds levels 1..L, then fills levels L−1..0."""

from __future__ import annotations

from ...core.graph import Buffer, FrameGraph
from ...core.passes import add_compute


def ism_pull_push_pass(g: FrameGraph, params, vpls: Buffer, depth: Buffer, count: int) -> None:
    """Fills the holes of `depth` in place (the tiles of VPLs with area > 0)."""
    add_compute(g, "ism_pull_push", "ism/ism_pull_push.wgsl",
                {"params": params, "vpls": vpls, "depth": depth},
                entry_point="pull_push", workgroups=(count, 1, 1))
