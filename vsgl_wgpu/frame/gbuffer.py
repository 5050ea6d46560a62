"""G-buffer: the camera's raster of position, shading normal (toward the eye), albedo (textured
where the material is) and α."""

from __future__ import annotations

from dataclasses import dataclass

from ..core.graph import FrameGraph, Texture
from ..core.passes import add_scene_raster


@dataclass(frozen=True)
class GBuffer:
    """Formats within WebGPU's 32 colour-attachment bytes per sample (rgba32float + rgba16float
    ×2 = 32 bytes); only ever read with textureLoad (no float32 filtering)."""

    position: Texture  # rgba32float: xyz, w = 1 where covered
    normal: Texture  # rgba16float: shading normal toward the eye, w = diffuse weight
    material: Texture  # rgba16float: albedo, GGX α (0: Lambert)
    depth: Texture

    @property
    def size(self) -> tuple[int, int]:
        return self.position.size


def gbuffer_pass(g: FrameGraph, frame, scene, size: tuple[int, int]) -> GBuffer:
    gb = GBuffer(g.texture("gbuffer.position", "rgba32float", size),
                 g.texture("gbuffer.normal", "rgba16float", size),
                 g.texture("gbuffer.material", "rgba16float", size),
                 g.texture("gbuffer.depth", "depth32float", size))
    add_scene_raster(g, "gbuffer", "frame/gbuffer.wgsl", scene,
                     {"frame": frame, "materials": scene.materials, "surface": scene.surface},
                     targets=(gb.position, gb.normal, gb.material), depth=gb.depth,
                     constants=scene.constants)
    return gb
