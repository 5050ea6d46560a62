"""The sum of two radiance images (the light views' contributions add)."""

from __future__ import annotations

from ..core.graph import FrameGraph, Texture
from ..core.passes import add_compute


def add_pass(g: FrameGraph, a: Texture, b: Texture, name: str) -> Texture:
    out = g.texture(f"{name}.sum", "rgba32float", a.size)
    add_compute(g, f"{name}_sum", "frame/add.wgsl", {"a_in": a, "b_in": b, "sum_out": out},
                size=a.size)
    return out
