"""Settings of virtual spherical Gaussian lights (Tokuyoshi 2015) and their GPU form."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.errors import UserError
from ...core.settings import setting
from ...core.shaders import struct_layout

PARAMS_LAYOUT = struct_layout("common/vsgl.wgsl", "VsglParams")


@dataclass(frozen=True)
class VsglSettings:
    count: int = setting(256, "VSGL: number of lights; with --vsgl-placement level a power of 4 "
                         "up to R² (one per RSM texel, the convergence limit), with cut about it, "
                         "with fis exactly it",
                         1, 1 << 26)
    placement: str = setting(
        "cut", "VSGL: 'level' clusters one RSM mip level (equal footprints); 'cut' takes the "
        "coarsest clusters carrying ≤ 2/count of the flux whose normals agree (importance-"
        "driven; 1-3× count lights); 'fis' filters the pyramid over kernels around count "
        "stratified flux samples, each kernel holding 1/count of the flux (Tokuyoshi 2016); "
        "'fis-centre' sizes the kernels from the PDF at their centre (plain filtered importance "
        "sampling)", choices=("level", "cut", "fis", "fis-centre"))
    fis_filter: str = setting(
        "bilinear", "VSGL: with --vsgl-placement fis/fis-centre, a kernel's footprint within a "
        "pyramid level: 'bilinear', a tent over 2×2 clusters (texture filtering, as the paper), or "
        "'box', the one cluster holding the kernel's centre (never mixes neighbours across an "
        "edge)", choices=("bilinear", "box"))
    foreshortening: str = setting(
        "none", "VSGL: 'none' takes each Gaussian face-on (the author's code); 'cos' divides the "
        "emitted radiance by |ω·n| (the seed document's formula)", choices=("none", "cos"))
    lobes: str = setting(
        "cosine", "VSGL: diffuse VPLs emit as a clamped cosine about the cluster's mean normal "
        "('cosine', exact for coplanar VPLs) or as an SG lobe of sharpness 2.29 ('sg', the "
        "paper); glossy VPLs always as SG lobes", choices=("cosine", "sg"))
    near: str = setting(
        "deep", "VSGL: 'refine': where a pixel lies within 6σ of a VSGL and 4σ of its plane, "
        "its sub-lights (the clusters two levels down) shade in its stead, as a light cut is "
        "refined per receiver (contacts: a block's base); 'deep': besides, within a "
        "sub-light's own near field, wherever its light may pass a fiftieth of the pixel's, its "
        "own sub-lights (two levels further down) shade in its stead: the foot of a face lit "
        "at few VSGLs too, at 0.9-1.6x refine's near pass on lavapipe at 256 VSGLs and 2-7x "
        "at 4-64 (use refine there for speed); 'patches': there the sub-light shades as the "
        "patch of surface it is (its texels where its VPLs face several ways): no bright dots "
        "along the bases at high resolution, at about deep's cost at 64-256 VSGLs and twice it "
        "at 4-16; 'none' shades every VSGL as one light (the paper)",
        choices=("deep", "refine", "patches", "none"))
    visibility: str = setting(
        "none", "VSGL: y→x visibility; 'none' as the paper (light passes through walls), 'ism' "
        "an imperfect shadow map per VSGL at its mean from the shared point cloud",
        choices=("none", "ism"))
    visibility_tile: int = setting(64, "VSGL visibility: paraboloid map size per VSGL, T×T "
                                   "texels (a power of 2)", 8, 128)
    visibility_points: int = setting(131072, "VSGL visibility: points sampled on the scene's "
                                     "surfaces", 1024, 2_000_000)
    # As many as ISM's per VPL: a point's splat is capped at splat_max texels, so occluders
    # nearer than ~splat_scale·√(A/πM)·T/(2·splat_max) to a map's centre (A the scene's area)
    # are splatted with gaps. At M = 4096 that is 0.6 m in a 200 m² three-room instance, whose
    # VSGLs beside a wall saw through it (leak 0.104 of RSM's, family instance 20; 0.075 at
    # 8192, and lower on every leaking instance checked: 12 0.081 → 0.064, 9 0.034 → 0.008).
    visibility_points_per_light: int = setting(8192, "VSGL visibility: points splatted into each "
                                               "VSGL's map", 64, 65536)
    visibility_interleave: int = setting(4, "VSGL visibility: I×I interleaved sampling (each "
                                         "pixel sums N/I² VSGLs) followed by a geometry-aware "
                                         "blur (1: off)", choices=(1, 2, 4))

    def lights_per_count(self) -> int:
        """The VSGLs per --vsgl-count that the visibility maps and the loop-cap check plan for:
        a cut holds 1.3-3× at 256 lights and up on most scenes measured (tools/flicker.py's
        atrium: 4.9×), and up to 10× at 4 (its normals' test splits every crease whatever the
        count: the Cornell box's cut holds 28, 89, 243 and 681 VSGLs at 4, 16, 64 and 256).
        Those past the maps, the finest (vsgl_build.wgsl cut_build), are shaded without
        visibility."""
        return 3 if self.placement == "cut" else 1

    def refines_near(self) -> bool:
        """Whether the near-field pass runs (vsgl_shade.wgsl near_blocks): asked for, VSGLs of
        the pyramid (fis kernels have no sub-lights), face-on."""
        return (self.near != "none" and not self.placement.startswith("fis")
                and self.foreshortening == "none")

    def near_lights(self, rsm_size: int) -> int:
        """The VSGLs that get sub-lights (the first ones built, a cut's coarsest): none without
        the near pass; `level`'s every one; a cut's up to 16 × --vsgl-count, past the most it
        was measured to hold (10×, at 4 lights: lights_per_count; tests/test_vsgl.py
        test_the_near_list_holds_every_cut_at_few_lights), and at most one per 16 texels,
        so that the near list never outgrows the VSGL list itself (R² lights). 7 MB at the
        defaults (256 lights, RSM 512²) where R²/16 alone took 29 MB and 117 MB at 1024²."""
        if not self.refines_near():
            return 0
        per_count = 1 if self.placement == "level" else 16
        return min(per_count * self.count, rsm_size * rsm_size // 16)

    def capacity(self, rsm_size: int) -> int:
        """VSGLs the visibility maps are made for (a cut beyond it: the rest are shaded
        without visibility)."""
        return min(self.lights_per_count() * self.count, rsm_size * rsm_size)

    def visibility_maps(self):
        """The ISM settings of the per-VSGL maps (methods/ism/settings.py)."""
        from ..ism.settings import IsmSettings

        return IsmSettings(tile=self.visibility_tile, points=self.visibility_points,
                           points_per_vpl=self.visibility_points_per_light,
                           interleave=self.visibility_interleave, near="none")

    def level(self, rsm_size: int) -> int:
        if self.placement == "cut":
            if rsm_size > 1024:
                raise UserError("--vsgl-placement cut supports RSMs up to 1024² (dispatch size)")
            return 0
        if self.placement.startswith("fis"):
            if self.count > rsm_size * rsm_size:
                raise UserError(f"--vsgl-placement {self.placement} takes at most one VSGL per "
                                f"RSM texel ({rsm_size}²), got --vsgl-count {self.count}")
            return 0
        side = math.isqrt(self.count)
        if side * side != self.count or side & (side - 1) or side > rsm_size:
            raise UserError(f"--vsgl-count must be a power of 4 up to the RSM's {rsm_size}² "
                            f"texels, got {self.count}")
        return int(math.log2(rsm_size // side))

    def params_bytes(self, rsm_size: int, glossy_reflectors: bool,
                     near_budget: int = 0xFFFFFFFF) -> np.ndarray:
        """`near_budget`: the loop iterations a near-field invocation may spend (method.py
        near_budget: what lavapipe's loop cap leaves, Gpu.loop_cap; unbounded elsewhere)."""
        levels = int(rsm_size).bit_length()
        return PARAMS_LAYOUT.pack({
            "count": self.count, "level": self.level(rsm_size),
            "foreshortening": int(self.foreshortening == "cos"), "lobes": int(self.lobes == "sg"),
            "clusters": sum(4**k for k in range(levels)), "levels": levels,
            "glossy": int(glossy_reflectors or self.lobes == "sg"),
            "fis_kernel": int(self.placement == "fis-centre"),
            "fis_box": int(self.fis_filter == "box"), "near_budget": near_budget, "_pad1": 0,
            "_pad2": 0,
        })
