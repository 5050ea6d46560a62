"""Composite (direct + indirect) and tone map (exposure, sRGB) into the displayed image."""

from __future__ import annotations

from ..core.graph import FrameGraph, Texture
from ..core.passes import add_compute


def composite_pass(g: FrameGraph, frame, direct: Texture, indirect: Texture
                   ) -> tuple[Texture, Texture]:
    """(total radiance, display sRGB)."""
    total = g.texture("radiance.total", "rgba32float", direct.size)
    display = g.texture("display.srgb", "rgba8unorm", direct.size)
    add_compute(g, "composite", "frame/composite.wgsl", {
        "frame": frame, "direct_in": direct, "indirect_in": indirect, "total_out": total,
        "display_out": display,
    }, size=direct.size)
    return total, display
