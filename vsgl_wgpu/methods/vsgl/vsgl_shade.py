"""VSGL shading: every pixel's indirect light from every VSGL, analytically (diffuse, glossy), in
the kernel shape of the adapter (RenderSettings.kernel_shape): a block of pixels per invocation
on CPU adapters, one pixel per invocation with the VSGLs staged in workgroup memory on GPUs."""

from __future__ import annotations

import re

from ...core.graph import FrameGraph, Texture
from ...core.passes import add_compute
from ...core.shaders import load_shader
from ...frame.gbuffer import GBuffer
from .vsgl_build import Vsgls

SHADER = "vsgl/vsgl_shade.wgsl"


def shader_block() -> tuple[int, int]:
    """The pixels each invocation of the block shape shades (BLOCK_X, BLOCK_Y), read from the
    shader so that the dispatch cannot drift from it."""
    code = load_shader(SHADER)
    return tuple(int(re.search(rf"const BLOCK_{a}: u32 = (\d+)u;", code).group(1)) for a in "XY")


def light_loops(shape: str, pairs: int) -> int:
    """The light loops one invocation runs, each over every VSGL (Gpu.loop_cap): in the block
    shape one per pair of lobes the scene needs (`pairs`), in the pixel shape one for all."""
    return pairs if shape == "cpu" else 1


def vsgl_shade_pass(g: FrameGraph, frame, params, gbuffer: GBuffer, vsgls: Vsgls,
                    shape: str) -> Texture:
    """`shape`: "cpu" (shade_blocks) or "gpu" (shade_pixels), see Gpu.kernel_shape."""
    out = g.texture("vsgl_shade.out", "rgba32float", gbuffer.size)
    blocks = shape == "cpu"
    add_compute(g, "vsgl_shade", SHADER, {
        "frame": frame, "params": params, "gbuffer_position": gbuffer.position,
        "gbuffer_normal": gbuffer.normal, "gbuffer_material": gbuffer.material,
        "vsgls": vsgls.lights, "cut": vsgls.cut, "indirect_out": out,
    }, entry_point="shade_blocks" if blocks else "shade_pixels", size=out.size,
        block=shader_block() if blocks else (1, 1))
    return out
