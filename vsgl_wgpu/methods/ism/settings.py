"""Settings of imperfect shadow maps (Ritschel et al. 2008), their GPU form, the scene's point
samples and the atlas layout.

Points: P samples of the scene's surface, area-proportional (a triangle by its area, uniform
barycentrics), drawn once per scene in numpy from a seeded generator and stored as (triangle id,
barycentrics) so that the compute pass `ism_points` can follow moving geometry. The list is in
random order, so VPL i takes the window of M consecutive points starting at hash(i) mod P: a
uniform area sample of its own, different for every VPL and fixed for ever (point j belongs to
VPL i iff (j − hash(i)) mod P < M), so nothing flickers from frame to frame.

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
    splat_max: float = setting(8.0, "ISM: largest splat radius in texels (points near a VPL "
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
        })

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
    p = (1 − b1 − b2) v0 + b1 v1 + b2 v2, in random order."""
    t = np.asarray(triangles, np.float64)
    area = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    cdf = np.cumsum(area)
    rng = np.random.default_rng(seed)
    tri = np.minimum(np.searchsorted(cdf, rng.random(count) * cdf[-1], side="right"), len(t) - 1)
    r1, r2 = rng.random(count), rng.random(count)
    s = np.sqrt(r1)
    out = np.zeros((count, 4), np.uint32)
    out[:, 0] = tri
    out[:, 1] = (s * (1 - r2)).astype(np.float32).view(np.uint32)
    out[:, 2] = (s * r2).astype(np.float32).view(np.uint32)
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
