"""Settings of imperfect shadow maps (Ritschel et al. 2008), their GPU form, the scene's point
samples and the atlas layout.

Points: P samples of the scene's surface, area-proportional, made once per scene in numpy
(sample_points: stratified along a low-discrepancy sequence, seeded) and stored as (triangle id,
barycentrics) so that the compute pass `ism_points` can follow moving geometry. VPL i takes the
window of M consecutive points starting at hash(i) mod P: an even area sample of its own,
different for every VPL and fixed for ever (point j belongs to VPL i iff (j − hash(i)) mod P <
M), so nothing flickers from frame to frame.

Atlas: one T×T paraboloid map per VPL; tile t holds its own pull-push pyramid (T², (T/2)², ...
words) in one u32 storage buffer, so pull-push never reads across tiles by construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.errors import UserError
from ...core.settings import setting
from ...core.shaders import struct_layout

PARAMS_LAYOUT = struct_layout("common/ism_params.wgsl", "IsmParams")


@dataclass(frozen=True)
class IsmSettings:
    vpls: int = setting(256, "ISM: number of VPLs (one paraboloid map each), importance-sampled "
                        "from the RSM by flux", 64, 1024)
    selection: str = setting("flux", "ISM: 'flux' samples --ism-vpls VPLs from the RSM by flux "
                             "(stratified, stable); 'texels' makes every RSM texel a VPL (the "
                             "convergence limit: R² maps)", choices=("flux", "texels"))
    tile: int = setting(64, "ISM: paraboloid map size per VPL, T×T texels (a power of 2)", 16, 128)
    points: int = setting(131072, "ISM: points sampled on the scene's surfaces", 1024, 2_000_000)
    points_per_vpl: int = setting(8192, "ISM: points splatted into each VPL's map (a fixed "
                                  "subset of --ism-points)", 64, 65536)
    splat_scale: float = setting(1.25, "ISM: splat radius as a multiple of a point's disc "
                                 "projected into the map", 0.1, 10)
    splat_max: float = setting(8.0, "ISM: largest splat semi-axis in texels (points near a VPL "
                               "need large splats to close its near field)", 0.5, 16)
    pull_levels: int = setting(2, "ISM: pull-push levels (0: raw splats; holes up to 2^levels "
                               "texels are filled)", 0, 7)
    pull_threshold: float = setting(2.0, "ISM pull-push: depths within this slope (tan of the "
                                    "incidence) × a texel's footprint of the front-most one "
                                    "count as one surface", 0, 100)
    push_threshold: float = setting(0.0, "ISM push: a texel with a depth is also replaced where "
                                    "it lies behind the coarser level by more than this slope × "
                                    "a texel's footprint (a back surface seen through a hole); "
                                    "0: only empty texels are filled (measured best)", 0, 1000)
    bias: float = setting(0.02, "ISM visibility: a texel's depth may lie this fraction of the "
                          "VPL-receiver distance d in front of the receiver's plane and still "
                          "count as that plane", 0, 1)
    interleave: int = setting(4, "ISM: I×I interleaved sampling (each pixel sums N/I² VPLs) "
                              "followed by a geometry-aware blur (1: off)", choices=(1, 2, 4))
    normal_cos: float = setting(0.9, "ISM blur: neighbours with n·n' ≥ this", -1, 1)
    distance_rel: float = setting(1.5, "ISM blur: neighbours within this × a pixel's world size "
                                  "of the tangent plane", 0, 100)
    vpl_offset: float = setting(0.0, "ISM: VPL moved this × sqrt(its area) behind its surface "
                                "when lighting", 0, 10)
    vpl_clamp: float = setting(0.3, "ISM: VPL singularity: d² clamped to ≥ this × the area a "
                               "VPL stands for", 0, 100)
    near: str = setting("gather", "ISM: 'gather': the light of the RSM texels within the VPLs' "
                        "spacing of a receiver is gathered in cells, each shaded as its surface "
                        "patch (no visibility), and the VPLs give up that share (contacts: the "
                        "foot of a face); 'none': VPLs only",
                        choices=("gather", "none"))
    near_radius: float = setting(1.25, "ISM near field: its reach as a multiple of sqrt(the area "
                                  "a VPL stands for)", 0.05, 4)
    near_cells: int = setting(4, "ISM near field: RSM texels gathered per half-width of its "
                              "window, in each axis ((2n + 1)² per pixel, evenly spaced)", 1, 16)
    seed: int = setting(1, "ISM: seed of the point samples and the VPL pattern", 0, 2**31 - 1)

    def vpl_count(self, rsm_size: int) -> int:
        return rsm_size * rsm_size if self.selection == "texels" else self.vpls

    def validate(self, rsm_size: int) -> None:
        if self.tile & (self.tile - 1):
            raise UserError(f"--ism-tile must be a power of 2, got {self.tile}")
        if self.points_per_vpl > self.points:
            raise UserError(f"--ism-points-per-vpl ({self.points_per_vpl}) must not exceed "
                            f"--ism-points ({self.points})")
        n = self.vpl_count(rsm_size)
        if self.selection == "texels" and n > 65535:
            raise UserError(f"--ism-selection texels: {n} VPLs (RSM {rsm_size}²) exceed 65535")
        if 4 * n * self.tile_words() > 128 << 20:
            raise UserError(f"ISM atlas of {n} × {self.tile}² texels exceeds WebGPU's 128 MiB "
                            "storage-buffer binding: fewer VPLs or a smaller tile")

    @property
    def levels(self) -> int:
        return min(self.pull_levels, int(math.log2(self.tile)))

    def tile_words(self) -> int:
        return sum((self.tile >> k) ** 2 for k in range(self.levels + 1))

    def params_bytes(self, rsm_size: int, scene_area: float) -> np.ndarray:
        self.validate(rsm_size)
        return PARAMS_LAYOUT.pack({
            "vpl_count": self.vpl_count(rsm_size), "tile": self.tile,
            "tile_words": self.tile_words(), "levels": self.levels, "points": self.points,
            "points_per_vpl": self.points_per_vpl, "interleave": self.interleave,
            "selection": int(self.selection == "texels"), "seed": self.seed & 0xFFFFFFFF,
            "rsm_size": rsm_size, "_pad0": 0, "_pad1": 0,
            "point_radius": self.point_radius(scene_area), "splat_scale": self.splat_scale,
            "splat_max": self.splat_max, "pull_threshold": self.pull_threshold,
            "bias": self.bias, "push_threshold": self.push_threshold,
            "vpl_offset": self.vpl_offset, "vpl_clamp": self.vpl_clamp,
            "near_half": self.near_half(rsm_size), "near_radius": self.near_radius,
            "near_stride": self.near_stride(rsm_size), "_pad2": 0,
        })

    def gathers_near(self) -> bool:
        """Whether the near-field pass runs (ism_near.wgsl): asked for, with VPLs sampled from
        the RSM (with every texel a VPL there is nothing to gather)."""
        return self.near == "gather" and self.selection == "flux"

    def near_half(self, rsm_size: int) -> float:
        """The near field's RSM window, half-width in texels: its reach where the lit texels
        fill the map (R²/N texels per VPL), 0 without it."""
        if not self.gathers_near():
            return 0.0
        return self.near_radius * rsm_size / math.sqrt(self.vpls)

    def near_stride(self, rsm_size: int) -> int:
        """Every this-many-th texel of the window is gathered: at most 2·near_cells + 1 per
        axis."""
        return max(1, math.ceil(self.near_half(rsm_size) / self.near_cells))

    def point_radius(self, scene_area: float) -> float:
        """A point's disc: M of them cover the scene's area."""
        return math.sqrt(scene_area / (math.pi * self.points_per_vpl))

    def vpl_pattern(self) -> np.ndarray:
        """(N, 4) float32 (u1, u2, 0, 0): the R2 low-discrepancy set (Roberts 2018) that VPL
        selection inverts through the RSM's flux CDF (u1 → row, u2 → column in that row). Fixed
        numbers: as the light moves the CDF changes continuously and so do the VPLs."""
        g = 1.32471795724474602596
        i = np.arange(self.vpls)
        out = np.zeros((self.vpls, 4), np.float32)
        out[:, 0] = np.mod(0.5 + i / g, 1.0)
        out[:, 1] = np.mod(0.5 + i / (g * g), 1.0)
        return out


def scene_area(triangles: np.ndarray) -> float:
    t = np.asarray(triangles, np.float64)
    return float(0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())


def sample_points(triangles: np.ndarray, count: int, seed: int) -> np.ndarray:
    """(count, 4) uint32: triangle id, barycentrics b1, b2 (f32 bits), 0; area-proportional,
    p = (1 − b1 − b2) v0 + b1 v1 + b2 v2, stratified so that every window of consecutive points
    covers the surface evenly.

    Point j sits at u_j = frac(u_0 + j/φ) of the scene's area (a golden-ratio sequence: the gaps
    of any M consecutive u_j take at most three lengths, within a factor φ of 1/M), mapped to its
    triangle by the area CDF and then along a space-filling curve inside it. The curve is
    newest-vertex bisection from the longest edge: each step halves the triangle through the
    midpoint of the edge between its first and last vertex, the children (A, M, B) and (B, M, C)
    of (A, B, C), which keeps the cells' shapes within a few similarity classes and neighbours
    along u neighbours in space. Evenly spaced u then cover area evenly: with M points splatted
    at splat_scale 1.25 of the equal-area disc, 9 % of a plane is left uncovered against 21 %
    (e^(−1.25²)) for uniform random points, and 2 % against 11 % at 1.5
    (tests/test_ism_splat.py test_points_cover_a_plane)."""
    t = np.asarray(triangles, np.float64)
    edges = np.stack([np.linalg.norm(t[:, (k + 1) % 3] - t[:, k], axis=1) for k in range(3)], 1)
    area = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    cdf = np.cumsum(area)
    start = np.random.default_rng(seed).random()
    u = np.mod(start + np.arange(count) * 0.61803398874989484820, 1.0) * cdf[-1]
    tri = np.minimum(np.searchsorted(cdf, u, side="right"), len(t) - 1)
    below = np.where(tri > 0, cdf[np.maximum(tri - 1, 0)], 0.0)
    u = np.clip((u - below) / np.maximum(area[tri], 1e-300), 0.0, 1.0 - 1e-12)
    # barycentric (b1, b2) of the cell's vertices (A, B, C), A–C the longest edge (edge k: k → k+1)
    corner = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    cell = corner[np.array([[1, 2, 0], [2, 0, 1], [0, 1, 2]])[np.argmax(edges[tri], 1)]]
    for _ in range(24):  # cells of 2^-24 of the triangle: below f32's resolution of it
        u = 2.0 * u
        second = u >= 1.0
        u -= second
        a, b, c = cell[:, 0], cell[:, 1], cell[:, 2]
        m = 0.5 * (a + c)
        cell = np.where(second[:, None, None], np.stack([b, m, c], 1), np.stack([a, m, b], 1))
    bary = cell.mean(1)
    out = np.zeros((count, 4), np.uint32)
    out[:, 0] = tri
    out[:, 1] = bary[:, 0].astype(np.float32).view(np.uint32)
    out[:, 2] = bary[:, 1].astype(np.float32).view(np.uint32)
    return out


def basis(n: np.ndarray) -> np.ndarray:
    """ism_basis of ism_params.wgsl: rows t, b, n (world → VPL frame)."""
    n = np.asarray(n, np.float64)
    s = 1.0 if n[2] >= 0 else -1.0
    a = -1.0 / (s + n[2])
    b = n[0] * n[1] * a
    t = np.array([1 + s * n[0] * n[0] * a, s * b, -s * n[0]])
    bt = np.array([b, s + n[1] * n[1] * a, -n[1]])
    return np.stack([t, bt, n])


def paraboloid_directions(tile: int, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World directions through the centres of a T×T paraboloid map for normal n, (T, T, 3), and
    the mask of texels inside the unit disc (row index = tile y)."""
    c = (np.arange(tile) + 0.5) / tile * 2 - 1
    u, v = np.meshgrid(c, c)  # u along x (columns), v along y (rows)
    rho2 = u * u + v * v
    local = np.stack([2 * u, 2 * v, 1 - rho2], -1) / (1 + rho2)[..., None]
    return local @ basis(n), rho2 < 1
