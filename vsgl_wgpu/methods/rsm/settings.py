"""Settings of the RSM gather (Dachsbacher & Stamminger 2005) and their GPU form."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.errors import UserError
from ...core.settings import setting
from ...core.shaders import struct_layout

PARAMS_LAYOUT = struct_layout("common/rsm_gather_params.wgsl", "GatherParams")


@dataclass(frozen=True)
class RsmSettings:
    gather: str = setting("sampled", "RSM: 'full' uses every texel as a VPL (the convergence "
                          "limit, slow); 'sampled' the polar pattern", choices=("sampled", "full"))
    samples: int = setting(256, "RSM: polar samples per pixel", 16, 1024)
    radius: float = setting(1.5, "RSM: sampling radius r_max as a fraction of the map's width",
                            0.01, 1.5)
    weights: str = setting("unbiased", "RSM: sample weights: 'unbiased' (∝ ξ1, the pattern's "
                           "inverse density) or 'paper' (∝ ξ1², as published)",
                           choices=("unbiased", "paper"))
    pattern: str = setting("rotated", "RSM: one 'fixed' pattern for all pixels, or 'rotated' per "
                           "pixel in a 4×4 interleave followed by a geometry-aware blur",
                           choices=("fixed", "rotated"))
    low_factor: int = setting(2, "RSM: screen-space interpolation from a W/k × H/k gather "
                              "(1: off)", 1, 16)
    normal_cos: float = setting(0.9, "RSM interpolation: suitable if n·n_sample ≥ this", -1, 1)
    distance_rel: float = setting(1.5, "RSM interpolation: suitable if within this × the world "
                                  "size of k pixels of the pixel's tangent plane", 0, 100)
    vpl_offset: float = setting(0.0, "VPL moved this × sqrt(texel area) behind its surface", 0, 10)
    vpl_clamp: float = setting(0.3, "VPL singularity: d² clamped to ≥ this × the VPL's area", 0, 100)

    # The full gather evaluates every pixel from every texel: nothing to interpolate or blur.
    @property
    def k(self) -> int:
        return 1 if self.gather == "full" else self.low_factor

    @property
    def rotated(self) -> bool:
        return self.gather == "sampled" and self.pattern == "rotated"

    def params_bytes(self) -> np.ndarray:
        return PARAMS_LAYOUT.pack({
            "samples": self.samples, "low_factor": self.k,
            "rotate": int(self.rotated), "_pad": 0,
            "vpl_offset": self.vpl_offset, "vpl_clamp": self.vpl_clamp,
            "normal_cos": self.normal_cos, "distance_rel": self.distance_rel,
        })

    def pattern_array(self, rsm_size: int) -> np.ndarray:
        """(N, 4) float32: ξ1·r_max (texels), ξ2, weight (texels a sample stands for), 0.

        (ξ1, ξ2) is the R2 low-discrepancy sequence (Roberts 2018): stratified in both, no
        clumps, deterministic. Positions s + r_max ξ1 (sin 2πξ2, cos 2πξ2) are denser near the
        centre: the area density is 1 / (2π r r_max), so the unbiased weight of a sample is
        2π ξ1 r_max² / N texels. The paper weights by ξ1² instead (normalised here to the same
        total), which over-weights the rim; `tools/bench_rsm.py` measures both.
        """
        n = self.samples
        if not 1 <= n <= 4096:
            raise UserError(f"--rsm-samples must be in [16, 1024], got {n}")
        g = 1.32471795724474602596  # plastic number
        i = np.arange(1, n + 1)
        xi1 = np.mod(0.5 + i / g, 1.0)
        xi2 = np.mod(0.5 + i / (g * g), 1.0)
        r_max = self.radius * rsm_size
        if self.weights == "unbiased":
            w = 2 * math.pi * xi1 * r_max**2 / n
        else:
            w = xi1**2 * (math.pi * r_max**2) / np.sum(xi1**2)
        out = np.zeros((n, 4), np.float32)
        out[:, 0], out[:, 1], out[:, 2] = xi1 * r_max, xi2, w
        return out
