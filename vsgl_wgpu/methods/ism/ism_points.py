"""ISM point cloud: world positions of the scene's (triangle id, barycentrics) samples, one
invocation per point, from the scene's vertex buffer (so that the points follow moving geometry)."""

from __future__ import annotations

from ...core.graph import Buffer, FrameGraph
from ...core.passes import add_compute

POINT_BYTES = 32  # 2 vec4: position, normal


def ism_points_pass(g: FrameGraph, params, samples, vertices, count: int) -> Buffer:
    points = g.buffer("ism.points", POINT_BYTES * count)
    add_compute(g, "ism_points", "ism/ism_points.wgsl", {
        "params": params, "samples": samples, "vertices": vertices, "points": points,
    }, invocations=count)
    return points
