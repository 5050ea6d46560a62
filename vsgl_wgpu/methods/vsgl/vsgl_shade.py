"""VSGL shading: every pixel's indirect light from every VSGL, analytically (diffuse, glossy)."""

from __future__ import annotations

import re

from ...core.graph import FrameGraph, Texture
from ...core.passes import add_compute
from ...core.shaders import load_shader
from ...frame.gbuffer import GBuffer
from .vsgl_build import Vsgls

SHADER = "vsgl/vsgl_shade.wgsl"


def shader_block() -> tuple[int, int]:
    """The pixels each invocation shades (BLOCK_X, BLOCK_Y), read from the shader so that the
    dispatch cannot drift from it."""
    code = load_shader(SHADER)
    return tuple(int(re.search(rf"const BLOCK_{a}: u32 = (\d+)u;", code).group(1)) for a in "XY")


def vsgl_shade_pass(g: FrameGraph, frame, params, gbuffer: GBuffer, vsgls: Vsgls) -> Texture:
    out = g.texture("vsgl_shade.out", "rgba32float", gbuffer.size)
    add_compute(g, "vsgl_shade", SHADER, {
        "frame": frame, "params": params, "gbuffer_position": gbuffer.position,
        "gbuffer_normal": gbuffer.normal, "gbuffer_material": gbuffer.material,
        "vsgls": vsgls.lights, "cut": vsgls.cut, "indirect_out": out,
    }, size=out.size, block=shader_block())
    return out
