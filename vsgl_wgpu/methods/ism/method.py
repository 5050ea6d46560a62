"""Imperfect shadow maps (Ritschel et al. 2008): VPLs importance-sampled from the RSM, each
with a tiny paraboloid depth map splatted from a point cloud, holes filled by pull-push."""

from __future__ import annotations

from ...core.graph import FrameGraph, Texture
from ..base import FrameInputs, Method, storage
from ..rsm.rsm_blur import rsm_blur_pass
from .ism_near import ism_near_pass
from .ism_points import ism_points_pass
from .ism_pull_push import ism_pull_push_pass
from .ism_shade import blur_params, ism_shade_pass
from .ism_splat import ism_splat_pass
from .ism_vpls import ism_vpl_passes
from .settings import IsmSettings, sample_points, scene_area

_R = 256  # the sweep's RSM size


def build_ism(g: FrameGraph, inp: FrameInputs, s: IsmSettings) -> Texture:
    """ISM (Ritschel et al. 2008): points → VPLs from the RSM → splats → pull-push → shading
    [→ interleave blur] [→ near field]."""
    tris, r = inp.scene.scene.triangles, inp.rsm.size
    n = s.vpl_count(r)
    params = storage(inp.device, "ism.params", s.params_bytes(r, scene_area(tris)))
    samples = storage(inp.device, "ism.samples", sample_points(tris, s.points, s.seed))
    pattern = storage(inp.device, "ism.pattern", s.vpl_pattern())
    points = ism_points_pass(g, params, samples, inp.scene.vertices, s.points)
    selected = ism_vpl_passes(g, inp.frame, params, pattern, inp.rsm, n,
                              importance=s.selection == "flux")
    vpls = selected.vpls
    depth = ism_splat_pass(g, params, points, vpls, n, s.tile, s.tile_words())
    if s.levels:
        ism_pull_push_pass(g, params, vpls, depth, n)
    out = ism_shade_pass(g, inp.frame, params, inp.gbuffer, vpls, depth, s.interleave)
    if s.interleave > 1:
        gather = storage(inp.device, "ism.blur_params", blur_params(s.normal_cos, s.distance_rel))
        out = rsm_blur_pass(g, inp.frame, gather, inp.gbuffer, out, name="ism_blur",
                            reconstruction="tent")
    if s.gathers_near():
        out = ism_near_pass(g, inp.frame, params, inp.gbuffer, inp.rsm, selected.cdf, out)
    return out


METHOD = Method("ism", "imperfect shadow maps (Ritschel et al. 2008)", build_ism, IsmSettings,
                pixel_grid=lambda s: s.interleave > 1,
                sweep=({"rsm_size": _R},) + tuple({"rsm_size": _R, **kw} for kw in (
                    {"tile": 16}, {"tile": 32}, {"points": 16384}, {"points": 262144},
                    {"points_per_vpl": 512}, {"points_per_vpl": 2048}, {"points_per_vpl": 16384},
                    {"vpls": 64}, {"vpls": 1024}, {"vpls": 64, "tile": 16, "points_per_vpl": 512},
                    {"near": "none"}, {"near_cells": 8})),
                temporal=({"rsm_size": _R},),
                colour="#2ca02c")
