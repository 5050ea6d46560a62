"""VSGL shading: every pixel's indirect light from every VSGL, analytically (diffuse, glossy), in
the kernel shape of the adapter (RenderSettings.kernel_shape): a block of pixels per invocation
on CPU adapters, one pixel per invocation with the VSGLs staged in workgroup memory on GPUs. Then
the near field: where a pixel lies within a few σ of a VSGL, near its plane, its sub-lights
(vsgl_build.wgsl) shade in its stead (vsgl_shade.wgsl near_blocks / near_pixels)."""

from __future__ import annotations

import re

from ...core.graph import Buffer, FrameGraph, Texture
from ...core.passes import add_compute
from ...core.shaders import load_shader
from ...frame.gbuffer import GBuffer
from ...frame.rsm import Rsm
from .vsgl_build import Vsgls

SHADER = "vsgl/vsgl_shade.wgsl"


def _constant(name: str) -> int:
    return int(re.search(rf"const {name}: u32 = (\d+)u;", load_shader(SHADER)).group(1))


NEAR_LIST = _constant("NEAR_LIST")  # VSGLs a block's near field refines at most


def shader_block() -> tuple[int, int]:
    """The pixels each invocation of the block shape shades (BLOCK_X, BLOCK_Y), read from the
    shader so that the dispatch cannot drift from it."""
    return _constant("BLOCK_X"), _constant("BLOCK_Y")


def light_loops(shape: str, pairs: int) -> int:
    """The light loops one invocation runs, each over every VSGL (Gpu.loop_cap): in the block
    shape one per pair of lobes the scene needs (`pairs`), in the pixel shape one for all."""
    return pairs if shape == "cpu" else 1


def _add_shading(g: FrameGraph, name: str, entry_points: tuple[str, str], frame, params,
                 gbuffer: GBuffer, vsgls: Vsgls, shape: str, **bindings) -> Texture:
    """One of the two kernels' passes over the G-buffer and the VSGLs, in `shape`'s entry point
    (block shape, pixel shape), into a new indirect texture."""
    out = g.texture(f"{name}.out", "rgba32float", gbuffer.size)
    blocks = shape == "cpu"
    add_compute(g, name, SHADER, {
        "frame": frame, "params": params, "gbuffer_position": gbuffer.position,
        "gbuffer_normal": gbuffer.normal, "gbuffer_material": gbuffer.material,
        "vsgls": vsgls.lights, "cut": vsgls.cut, "indirect_out": out, **bindings,
    }, entry_point=entry_points[0 if blocks else 1], size=out.size,
        block=shader_block() if blocks else (1, 1))
    return out


def vsgl_shade_pass(g: FrameGraph, frame, params, gbuffer: GBuffer, vsgls: Vsgls,
                    shape: str) -> Texture:
    """`shape`: "cpu" (shade_blocks) or "gpu" (shade_pixels), see Gpu.kernel_shape."""
    return _add_shading(g, "vsgl_shade", ("shade_blocks", "shade_pixels"), frame, params,
                        gbuffer, vsgls, shape)


NEAR_ENTRIES = {"refine": ("near_blocks", "near_pixels"),
                "deep": ("near_blocks_deep", "near_pixels_deep"),
                "patches": ("near_blocks_patches", "near_pixels_patches")}


def vsgl_near_pass(g: FrameGraph, frame, params, gbuffer: GBuffer, vsgls: Vsgls, shaded: Texture,
                   rsm: Rsm, clusters: Buffer, shape: str, near: str) -> Texture:
    """`shaded` (vsgl_shade_pass) with the VSGLs' near fields refined by their sub-lights and,
    as `near` (VsglSettings.near) asks, the sub-lights' by their own sub-lights (`deep`, from
    `clusters`, the pyramid) or by their patches (`patches`)."""
    entries = NEAR_ENTRIES[near]
    return _add_shading(g, "vsgl_near", entries, frame, params, gbuffer, vsgls, shape,
                        near=vsgls.near, shaded=shaded, rsm_position=rsm.position,
                        rsm_normal=rsm.normal, rsm_flux=rsm.flux, clusters=clusters)
