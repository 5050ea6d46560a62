"""VSGL visibility (`--vsgl-visibility ism`): an imperfect shadow map per VSGL, splatted at its
mean from the scene's shared point cloud by the ISM passes (wgsl/vsgl/vsgl_visibility_vpls.wgsl,
then ism_points, ism_splat, ism_pull_push), looked up per pixel–VSGL pair by
vsgl_shade_visible.wgsl."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ...core.graph import Buffer, FrameGraph
from ...core.passes import add_compute
from ..base import FrameInputs, storage
from ..ism.ism_points import ism_points_pass
from ..ism.ism_pull_push import ism_pull_push_pass
from ..ism.ism_splat import ism_splat_pass
from ..ism.ism_vpls import VPL_BYTES
from ..ism.settings import IsmSettings, sample_points, scene_area
from .vsgl_build import Vsgls


@dataclass(frozen=True)
class VsglShadowMaps:
    params: object  # struct IsmParams of the atlas
    tiles: Buffer  # struct IsmVpl per VSGL: the maps' origins and normals
    depth: Buffer  # the atlas (one pull-push pyramid per tile)


def vsgl_visibility_passes(g: FrameGraph, inp: FrameInputs, vsgls: Vsgls, ism: IsmSettings,
                           capacity: int) -> VsglShadowMaps:
    """Maps for the first `capacity` VSGLs, shaped by `ism` (its VPL count is the capacity)."""
    tris, r = inp.scene.scene.triangles, inp.rsm.size
    ism = dataclasses.replace(ism, vpls=capacity, selection="flux")
    params = storage(inp.device, "vsgl_visibility.params", ism.params_bytes(r, scene_area(tris)))
    samples = storage(inp.device, "vsgl_visibility.samples", sample_points(tris, ism.points, ism.seed))
    points = ism_points_pass(g, params, samples, inp.scene.vertices, ism.points)
    tiles = g.buffer("vsgl_visibility.tiles", VPL_BYTES * capacity)
    add_compute(g, "vsgl_visibility_vpls", "vsgl/vsgl_visibility_vpls.wgsl", {
        "params": params, "vsgls": vsgls.lights, "cut": vsgls.cut, "tiles": tiles,
    }, invocations=capacity)
    depth = ism_splat_pass(g, params, points, tiles, capacity, ism.tile, ism.tile_words())
    if ism.levels:
        ism_pull_push_pass(g, params, tiles, depth, capacity)
    return VsglShadowMaps(params, tiles, depth)
