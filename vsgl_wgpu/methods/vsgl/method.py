"""Virtual spherical Gaussian lights (Tokuyoshi 2015): the RSM mip pyramid clustered into SG
lights (a level, a flux cut or filtered importance sampling), shaded analytically."""

from __future__ import annotations

from ...core.device import check_loop_iterations
from ...core.graph import FrameGraph, Texture
from ..base import FrameInputs, Method, storage
from ..ism.ism_shade import blur_params
from ..rsm.rsm_blur import rsm_blur_pass
from .rsm_mips import rsm_mips_pass
from .settings import VsglSettings
from .vsgl_build import vsgl_build_passes
from .vsgl_shade import NEAR_LIST, light_loops, vsgl_near_pass, vsgl_shade_pass
from .vsgl_shade_visible import ClassLight, vsgl_shade_visible_pass
from .vsgl_shadow_ratio import vsgl_shadow_ratio_pass
from .vsgl_visibility import vsgl_visibility_passes
from .vsgl_visibility_classes import vsgl_visibility_classes_pass

_R = 256  # the sweep's RSM size


def near_budget(loop_cap: int | None) -> int:
    """The loop iterations a near-field invocation may spend on its loop over the VSGLs (the
    cut's size, which the shader charges first: a cut outgrows any multiple of --vsgl-count at
    low counts) and its sub-lights' loops: lavapipe's loop cap less the loop over the VSGLs it
    lists (vsgl_shade.wgsl near_blocks, NEAR_LIST); unbounded without a cap."""
    if loop_cap is None:
        return 0xFFFFFFFF
    return max(loop_cap - NEAR_LIST, 0)


def build_vsgl(g: FrameGraph, inp: FrameInputs, s: VsglSettings) -> Texture:
    glossy = any(m.diffuse_weight < 1.0 for m in inp.scene.scene.materials)
    # the shading's pairs of lobes: diffuse, glossy receivers, SG lobes (glossy reflectors or
    # lobes = sg); a cut holds up to about 3× --vsgl-count lights
    shape = inp.kernel_shape
    loops = light_loops(shape, 1 + glossy + (glossy or s.lobes == "sg"))
    per_count = s.lights_per_count()
    check_loop_iterations(inp.loop_cap, loops * per_count * s.count,
                          f"VSGL shading of up to {per_count * s.count} lights in {loops} light "
                          f"loop(s) ({shape} kernel shape)",
                          f"use --vsgl-count {(inp.loop_cap or 0) // (loops * per_count)} or less")
    r = inp.rsm.size
    params = storage(inp.device, "vsgl.params",
                     s.params_bytes(r, glossy, near_budget(inp.loop_cap)))
    clusters = rsm_mips_pass(g, inp.frame, inp.rsm, sg_diffuse=s.lobes == "sg")
    vsgls = vsgl_build_passes(g, inp.frame, params, clusters, r, s.placement, s.count,
                              s.near_lights(r))

    def shade():
        light = vsgl_shade_pass(g, inp.frame, params, inp.gbuffer, vsgls, shape)
        if not s.refines_near():
            return light
        return vsgl_near_pass(g, inp.frame, params, inp.gbuffer, vsgls, light, inp.rsm, clusters,
                              shape, s.near)

    if s.visibility == "none":
        return shade()
    ism = s.visibility_maps()
    maps = vsgl_visibility_passes(g, inp, vsgls, ism, s.capacity(r))
    classes = vsgl_visibility_classes_pass(g, maps.params, vsgls)
    light = vsgl_shade_visible_pass(g, inp.frame, params, inp.gbuffer, vsgls, maps, classes,
                                    ism.interleave)
    if ism.interleave == 1:
        return light.shadowed
    # interleaved: every VSGL's exact unshadowed light times its class's blurred visibility
    unshadowed = shade()
    blur = storage(inp.device, "vsgl.blur_params", blur_params(ism.normal_cos, ism.distance_rel))
    blurred = ClassLight(*(rsm_blur_pass(g, inp.frame, blur, inp.gbuffer, t, name=name,
                                         reconstruction="tent")
                           for t, name in ((light.shadowed, "vsgl_blur"),
                                           (light.unshadowed, "vsgl_blur_unshadowed"))))
    return vsgl_shadow_ratio_pass(g, unshadowed, blurred)


METHOD = Method("vsgl", "virtual spherical Gaussian lights (Tokuyoshi 2015)", build_vsgl, VsglSettings,
                pixel_grid=lambda s: s.visibility == "ism" and s.visibility_interleave > 1,
                sweep=tuple(
                    [{"rsm_size": _R, "count": c} for c in (4, 16, 64, 256, 1024, 4096)]
                    + [{"rsm_size": _R, "count": 256, "lobes": "sg"},
                       {"rsm_size": 128, "count": 1024}]
                    # without the near field: what it buys against more lights
                    + [{"rsm_size": _R, "count": c, "near": "none"} for c in (256, 512)]
                    # the sub-lights' near field as the cut's one level (cheaper at few
                    # VSGLs), or as patches
                    + [{"rsm_size": _R, "count": c, "near": "refine"} for c in (16, 64, 256)]
                    + [{"rsm_size": _R, "count": 256, "near": "patches"}]
                    + [{"rsm_size": _R, "count": c, "placement": "fis"} for c in (64, 256, 1024)]
                    + [{"rsm_size": _R, "count": c, "visibility": "ism"} for c in (64, 256)]),
                sweep_quick=tuple({"rsm_size": _R, "count": c} for c in (16, 64, 256, 1024)),
                temporal=({"rsm_size": _R}, {"rsm_size": _R, "count": 64},
                          {"rsm_size": _R, "placement": "fis"},
                          {"rsm_size": _R, "placement": "fis", "fis_filter": "box"}),
                colour="#d62728")
