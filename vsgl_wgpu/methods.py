"""The methods, each one registered `Method`: its name, its settings dataclass and its `build`,
which takes the frame's shared handles and returns the handle of its indirect light (None: no
indirect light). A method builds only the passes it uses.

    direct: G-buffer → RSM (as shadow map) → direct → composite
    rsm:    ... → RSM gather (low-res, or full-res) [→ interleave blur] [→ interpolation →
            refinement of the pixels that could not be interpolated] → composite
    vsgl:   ... → RSM mip pyramid → VSGL build (a level, a cut or FIS kernels) → VSGL shading
            → composite
    ism:    ... → points → VPLs from the RSM flux CDF → splats → pull-push → ISM shading
            [→ interleave blur] → composite

The command line, the demo's keys, the sweep and temporal tools and the budget chooser read
`REGISTRY`; adding a method is a `Method` and one line there.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import wgpu

from .device import check_loop_iterations
from .graph import FrameGraph, Texture
from .ism_settings import IsmSettings
from .passes.gbuffer import GBuffer
from .passes.rsm import Rsm
from .rsm_settings import RsmSettings
from .vsgl_settings import VsglSettings


@dataclass(frozen=True)
class FrameInputs:
    """What every method gets: the frame's uniform, the scene and the shared passes' outputs."""

    device: wgpu.GPUDevice
    frame: wgpu.GPUBuffer  # struct Frame (wgsl/common/frame.wgsl)
    scene: object  # GpuScene
    gbuffer: GBuffer
    rsm: Rsm
    loop_cap: int | None = None  # Gpu.loop_cap: lavapipe's loop iterations per invocation


@dataclass(frozen=True)
class Method:
    name: str
    summary: str  # one line, for --help and the docs
    build: Callable[[FrameGraph, FrameInputs, object], Texture | None]
    settings: type | None = None  # its settings dataclass (CLI flags --<name>-<field>)
    # configurations for tools/sweep.py (quick and full) and tools/temporal.py: dicts of
    # RenderSettings fields (rsm_size) and fields of `settings`
    sweep: tuple[dict, ...] = ({"rsm_size": 256},)
    sweep_quick: tuple[dict, ...] = ({"rsm_size": 256},)
    temporal: tuple[dict, ...] = ()
    colour: str = "#7f7f7f"  # in charts


def _storage(device, label, data) -> wgpu.GPUBuffer:
    return device.create_buffer_with_data(label=label, data=data.tobytes(),
                                          usage=wgpu.BufferUsage.STORAGE)


def build_direct(g: FrameGraph, inp: FrameInputs, s: None) -> None:
    return None


def build_rsm(g: FrameGraph, inp: FrameInputs, s: RsmSettings) -> Texture:
    from .passes.rsm_blur import rsm_blur_pass
    from .passes.rsm_gather import rsm_gather_pass, rsm_refine_pass
    from .passes.rsm_interpolate import rsm_interpolate_pass

    r, gb = inp.rsm.size, inp.gbuffer
    params = _storage(inp.device, "rsm.params", s.params_bytes())
    pattern = _storage(inp.device, "rsm.pattern", s.pattern_array(r))
    if s.gather == "full":
        check_loop_iterations(inp.loop_cap, r + r * -(-r // 4),  # 4 VPLs per iteration
                              f"the full RSM gather at RSM {r}²",
                              "use --rsm-size 256 or less, or --rsm-gather sampled")
        return rsm_gather_pass(g, inp.frame, params, pattern, gb, inp.rsm, gb.size, full=True)
    w, h = gb.size
    grid = (-(-w // s.k), -(-h // s.k)) if s.k > 1 else (w, h)
    out = rsm_gather_pass(g, inp.frame, params, pattern, gb, inp.rsm, grid, full=False)
    if s.rotated:
        out = rsm_blur_pass(g, inp.frame, params, gb, out)
    if s.k > 1:
        interp = rsm_interpolate_pass(g, inp.frame, params, gb, out)
        rsm_refine_pass(g, inp.frame, params, pattern, gb, inp.rsm, interp.indirect,
                        interp.refine_list)
        out = interp.indirect
    return out


def build_vsgl(g: FrameGraph, inp: FrameInputs, s: VsglSettings) -> Texture:
    from .passes.rsm_mips import rsm_mips_pass
    from .passes.vsgl_build import vsgl_build_passes
    from .passes.vsgl_shade import vsgl_shade_pass

    glossy = any(m.diffuse_weight < 1.0 for m in inp.scene.scene.materials)
    # the shading's light loops: diffuse, glossy receivers, SG lobes (glossy reflectors or
    # lobes = sg); a cut holds up to about 3× --vsgl-count lights
    loops = 1 + glossy + (glossy or s.lobes == "sg")
    per_count = 3 if s.placement == "cut" else 1  # lights per --vsgl-count
    check_loop_iterations(inp.loop_cap, loops * per_count * s.count,
                          f"VSGL shading of up to {per_count * s.count} lights in {loops} light "
                          "loop(s)",
                          f"use --vsgl-count {(inp.loop_cap or 0) // (loops * per_count)} or less")
    r = inp.rsm.size
    params = _storage(inp.device, "vsgl.params", s.params_bytes(r, glossy))
    clusters = rsm_mips_pass(g, inp.frame, inp.rsm, sg_diffuse=s.lobes == "sg")
    vsgls = vsgl_build_passes(g, inp.frame, params, clusters, r, s.placement, s.count)
    return vsgl_shade_pass(g, inp.frame, params, inp.gbuffer, vsgls)


def build_ism(g: FrameGraph, inp: FrameInputs, s: IsmSettings) -> Texture:
    """ISM (Ritschel et al. 2008): points → VPLs from the RSM → splats → pull-push → shading
    [→ interleave blur]; the pieces live in passes/ism_*.py and ism_settings.py."""
    from .ism_settings import sample_points, scene_area
    from .passes.ism_points import ism_points_pass
    from .passes.ism_pull_push import ism_pull_push_passes
    from .passes.ism_shade import blur_params, ism_shade_pass
    from .passes.ism_splat import ism_splat_passes
    from .passes.ism_vpls import ism_vpl_passes
    from .passes.rsm_blur import rsm_blur_pass

    tris, r = inp.scene.scene.triangles, inp.rsm.size
    n = s.vpl_count(r)
    params = _storage(inp.device, "ism.params", s.params_bytes(r, scene_area(tris)))
    samples = _storage(inp.device, "ism.samples", sample_points(tris, s.points, s.seed))
    pattern = _storage(inp.device, "ism.pattern", s.vpl_pattern())
    points = ism_points_pass(g, params, samples, inp.scene.vertices, s.points)
    vpls = ism_vpl_passes(g, inp.frame, params, pattern, inp.rsm, n,
                          importance=s.selection == "flux")
    depth = ism_splat_passes(g, params, points, vpls, n, s.tile, s.tile_words(),
                             s.points_per_vpl)
    if s.levels:
        ism_pull_push_passes(g, params, depth, n)
    out = ism_shade_pass(g, inp.frame, params, inp.gbuffer, vpls, depth)
    if s.interleave > 1:
        gather = _storage(inp.device, "ism.blur_params", blur_params(s.normal_cos, s.distance_rel))
        out = rsm_blur_pass(g, inp.frame, gather, inp.gbuffer, out, name="ism_blur")
    return out


_R = 256  # the sweep's RSM size

REGISTRY: dict[str, Method] = {m.name: m for m in (
    Method("direct", "direct light only (indirect = 0)", build_direct),
    Method("rsm", "RSM gather (Dachsbacher & Stamminger 2005)", build_rsm, RsmSettings,
           sweep=tuple(
               [{"rsm_size": _R, "samples": n, "low_factor": k}
                for n in (32, 64, 128, 256, 512) for k in (4, 2, 1)]
               + [{"rsm_size": _R, "samples": n, "low_factor": 2, "pattern": "fixed"}
                  for n in (64, 256)]
               + [{"rsm_size": r, "samples": 256, "low_factor": 2} for r in (128, 512)]
               + [{"rsm_size": 64, "gather": "full"}]),  # the convergence limit, coarse map
           sweep_quick=tuple({"rsm_size": _R, "samples": n, "low_factor": k}
                             for n, k in ((32, 4), (64, 2), (256, 2), (256, 1))),
           temporal=({"rsm_size": _R}, {"rsm_size": _R, "samples": 64, "pattern": "fixed"}),
           colour="#1f77b4"),
    Method("vsgl", "virtual spherical Gaussian lights (Tokuyoshi 2015)", build_vsgl, VsglSettings,
           sweep=tuple(
               [{"rsm_size": _R, "count": c} for c in (4, 16, 64, 256, 1024, 4096)]
               + [{"rsm_size": _R, "count": 256, "lobes": "sg"},
                  {"rsm_size": 128, "count": 1024}]
               + [{"rsm_size": _R, "count": c, "placement": "fis"} for c in (64, 256, 1024)]),
           sweep_quick=tuple({"rsm_size": _R, "count": c} for c in (16, 64, 256, 1024)),
           temporal=({"rsm_size": _R}, {"rsm_size": _R, "count": 64},
                     {"rsm_size": _R, "placement": "fis"},
                     {"rsm_size": _R, "placement": "fis", "fis_filter": "box"}),
           colour="#d62728"),
    Method("ism", "imperfect shadow maps (Ritschel et al. 2008)", build_ism, IsmSettings,
           sweep=({"rsm_size": _R},) + tuple({"rsm_size": _R, **kw} for kw in (
               {"tile": 16}, {"tile": 64}, {"points": 4096}, {"points": 16384},
               {"points": 262144}, {"points_per_vpl": 512}, {"points_per_vpl": 8192},
               {"vpls": 64}, {"vpls": 1024}, {"vpls": 64, "tile": 16, "points_per_vpl": 512})),
           temporal=({"rsm_size": _R},),
           colour="#2ca02c"),
)}

METHODS = tuple(REGISTRY)
