"""A bounding-volume hierarchy over the scene's triangles, built once in numpy, for WGSL traversal.

Build: top-down binned SAH (Wald 2007, "On fast construction of SAH-based bounding volume
hierarchies"): centroids binned into `BINS` slabs per axis, the split plane minimising
C_trav + C_isect · (A_L N_L + A_R N_R) / A is taken, or a leaf when N · C_isect is cheaper
(leaves of more than MAX_LEAF_FORCED triangles are split regardless; depth is capped for the
fixed-size traversal stacks).

Flattened layout (matches `BvhNode` / `BvhTri` in wgsl/common/bvh.wgsl):
- nodes: lo, hi bounds and two u32: interior nodes have `count == 0` and their two children at
  `a` and `a + 1` (allocated together, so one index suffices); leaves hold triangles
  `a .. a + count` of the reordered triangle array.
- triangles in leaf order as (v0, e1 = v1 − v0, e2 = v2 − v0) for Möller–Trumbore, the material
  in v0's fourth word.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import wgpu

BINS = 16
MAX_LEAF_FORCED = 64  # above this, split even if SAH prefers a leaf (keeps leaf loops short)
MAX_DEPTH = 30  # traversal stacks in bvh.wgsl hold BVH_STACK = 32 entries > depth + 1
C_TRAV = 4.0  # a node visit (two box tests, stack traffic) ≈ 4 triangle tests on lavapipe (measured)
C_ISECT = 1.0

NODE_DTYPE = np.dtype([("lo", "f4", 3), ("a", "u4"), ("hi", "f4", 3), ("count", "u4")])
TRI_DTYPE = np.dtype(
    [("v0", "f4", 3), ("material", "u4"), ("e1", "f4", 3), ("index", "u4"), ("e2", "f4", 3), ("_pad", "u4")]
)  # `index`: the triangle's position in Scene.triangles


@dataclass
class Bvh:
    nodes: np.ndarray  # NODE_DTYPE
    order: np.ndarray  # (T,) scene triangle index of each leaf slot
    depth: int

    def triangle_array(self, triangles: np.ndarray, material_ids: np.ndarray) -> np.ndarray:
        t = triangles[self.order].astype(np.float32)
        out = np.zeros(len(t), TRI_DTYPE)
        out["v0"] = t[:, 0]
        out["e1"] = t[:, 1] - t[:, 0]
        out["e2"] = t[:, 2] - t[:, 0]
        out["material"] = material_ids[self.order]
        out["index"] = self.order
        return out


def _area(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    d = np.maximum(hi - lo, 0.0)
    return 2.0 * (d[..., 0] * d[..., 1] + d[..., 1] * d[..., 2] + d[..., 2] * d[..., 0])


def _best_split(tlo, thi, cen, clo, chi):
    """(cost, mask of the left side) of the best binned SAH split over all three axes.

    The three axes are binned at once (keys axis·BINS + bin) so a node costs a few numpy calls.
    Returns None when no plane separates the centroids.
    """
    n = len(cen)
    extent = chi - clo
    scale = np.where(extent > 0, BINS / np.where(extent > 0, extent, 1.0), 0.0)
    b = np.minimum(((cen - clo) * scale).astype(np.int64), BINS - 1)  # (n, 3)
    keys = (b + BINS * np.arange(3)).T.ravel()  # axis-major: entry axis·n + i is triangle i
    srt = np.argsort(keys, kind="stable")
    starts = np.flatnonzero(np.r_[True, np.diff(keys[srt]) != 0])
    tri_of = srt % n
    lo = np.full((3 * BINS, 3), np.inf)
    hi = np.full((3 * BINS, 3), -np.inf)
    used = keys[srt][starts]
    lo[used] = np.minimum.reduceat(tlo[tri_of], starts)
    hi[used] = np.maximum.reduceat(thi[tri_of], starts)
    lo, hi = lo.reshape(3, BINS, 3), hi.reshape(3, BINS, 3)
    counts = np.bincount(keys, minlength=3 * BINS).reshape(3, BINS)
    # plane i separates bins <= i (left) from bins > i (right)
    llo, lhi = np.minimum.accumulate(lo, 1)[:, :-1], np.maximum.accumulate(hi, 1)[:, :-1]
    rlo = np.minimum.accumulate(lo[:, ::-1], 1)[:, ::-1][:, 1:]
    rhi = np.maximum.accumulate(hi[:, ::-1], 1)[:, ::-1][:, 1:]
    nl = np.cumsum(counts, 1)[:, :-1]
    nr = n - nl
    cost = _area(llo, lhi) * nl + _area(rlo, rhi) * nr
    cost = np.where((nl > 0) & (nr > 0) & (extent > 0)[:, None], cost, np.inf)
    axis, plane = np.unravel_index(int(np.argmin(cost)), cost.shape)
    if not np.isfinite(cost[axis, plane]):
        return None
    return float(cost[axis, plane]), b[:, axis] <= plane


def build_bvh(triangles: np.ndarray) -> Bvh:
    """Binned-SAH BVH over (T, 3, 3) triangles; every triangle lands in exactly one leaf."""
    tri = np.asarray(triangles, np.float64)
    t_count = len(tri)
    tlo, thi = tri.min(1), tri.max(1)
    cen = 0.5 * (tlo + thi)  # bounding-box centroids: robust for slivers

    nodes = np.zeros(max(1, 2 * t_count - 1), NODE_DTYPE)
    order = np.empty(t_count, np.int64)
    n_nodes, n_placed, max_depth = 1, 0, 0
    work = [(0, np.arange(t_count), 0)]  # (node slot, triangle ids, depth)
    while work:
        slot, ids, depth = work.pop()
        max_depth = max(max_depth, depth)
        lo, hi = tlo[ids].min(0), thi[ids].max(0)
        nodes[slot]["lo"], nodes[slot]["hi"] = lo, hi
        n = len(ids)
        left = None
        # a split costs at least C_TRAV: nodes of n ≤ C_TRAV / C_ISECT stay leaves untested
        if n * C_ISECT > C_TRAV and depth < MAX_DEPTH:
            split = _best_split(tlo[ids], thi[ids], cen[ids], cen[ids].min(0), cen[ids].max(0))
            if split is not None:
                cost, mask = split
                sah = C_TRAV + C_ISECT * cost / max(_area(lo, hi), 1e-300)
                if sah < C_ISECT * n or n > MAX_LEAF_FORCED:
                    left = mask
            elif n > MAX_LEAF_FORCED:  # all centroids equal: split by index
                left = np.arange(n) < n // 2
        if left is None:
            nodes[slot]["a"], nodes[slot]["count"] = n_placed, n
            order[n_placed : n_placed + n] = ids
            n_placed += n
            continue
        nodes[slot]["a"], nodes[slot]["count"] = n_nodes, 0
        work.append((n_nodes + 1, ids[~left], depth + 1))
        work.append((n_nodes, ids[left], depth + 1))
        n_nodes += 2
    return Bvh(nodes=nodes[:n_nodes].copy(), order=order, depth=max_depth)


@dataclass
class GpuBvh:
    """The BVH's storage buffers: bindings 0 (nodes) and 1 (triangles) of bvh.wgsl's group."""

    nodes: wgpu.GPUBuffer
    triangles: wgpu.GPUBuffer
    bvh: Bvh

    @classmethod
    def upload(cls, device: wgpu.GPUDevice, triangles: np.ndarray, material_ids: np.ndarray) -> "GpuBvh":
        bvh = build_bvh(triangles)
        usage = wgpu.BufferUsage.STORAGE
        nodes = device.create_buffer_with_data(label="bvh.nodes", data=bvh.nodes.tobytes(), usage=usage)
        tris = device.create_buffer_with_data(
            label="bvh.triangles", data=bvh.triangle_array(triangles, material_ids).tobytes(), usage=usage
        )
        return cls(nodes=nodes, triangles=tris, bvh=bvh)

    def bind_group(self, device: wgpu.GPUDevice, layout: wgpu.GPUBindGroupLayout) -> wgpu.GPUBindGroup:
        return device.create_bind_group(
            label="bvh",
            layout=layout,
            entries=[
                {"binding": 0, "resource": {"buffer": self.nodes}},
                {"binding": 1, "resource": {"buffer": self.triangles}},
            ],
        )
