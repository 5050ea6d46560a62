"""ISM pull-push (wgsl/ism/ism_pull_push.wgsl): one workgroup per tile walks its own pyramid, so no
texel is ever read across tiles; `pull` builds levels 1..L, `push` fills levels L−1..0."""

from __future__ import annotations

from ...core.graph import Buffer, FrameGraph
from ...core.passes import add_compute


def ism_pull_push_passes(g: FrameGraph, params, depth: Buffer, count: int) -> None:
    """Fills the holes of `depth` in place."""
    for entry in ("pull", "push"):
        add_compute(g, f"ism_{entry}", "ism/ism_pull_push.wgsl", {"params": params, "depth": depth},
                    entry_point=entry, workgroups=(count, 1, 1))
