"""The work of every pass of a built Renderer (tools/roofline.py's `Work`): bytes from the frame
graph, generically (each handle a pass reads or writes, once, at its allocated size), and its
operations from a small model per pass name, counted by hand from the pass's shader at this
commit (each constant below names what it counts; rough: the roofline wants the order of
magnitude and the limiting resource, not the last FMA).

A model sees the pass's dimensions: image and RSM sizes, the method's settings, and what the
frame decided on the GPU (covered pixels, the VSGL cut's length, the pixels left to refinement),
read back after the timed frames; where the work depends on what each invocation decided, a CPU
replica of that decision (the VSGLs each near-field invocation refines). A pass without a model
(a name added after this tool) gets its bytes only, marked "no op model"; a model whose
assumptions no longer hold (a constant gone from
its shader) says so in the same place instead of failing the table.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np

from roofline import Ops, Work
from vsgl_wgpu.core.graph import Buffer, Pass, Texture
from vsgl_wgpu.core.shaders import load_shader
from vsgl_wgpu.methods.ism.settings import scene_area
from vsgl_wgpu.methods.vsgl.rsm_mips import CLUSTER_BYTES
from vsgl_wgpu.methods.vsgl.method import near_budget
from vsgl_wgpu.methods.vsgl.vsgl_build import NEAR_SUBLIGHTS, VSGL, VSGL_BYTES
from vsgl_wgpu.methods.vsgl.vsgl_shade import NEAR_LIST

TEXEL_BYTES = {"rgba32float": 16, "rgba16float": 8, "rgba8unorm": 4, "r32float": 4,
               "r32uint": 4, "depth32float": 4}


def handle_bytes(h) -> int:
    if isinstance(h, Texture):
        return h.size[0] * h.size[1] * TEXEL_BYTES.get(h.format, 4)
    return h.size


# --- per-unit counts (hand counts from the shaders) -----------------------------------------

# frame/direct.wgsl patch_flux: 4 bilerps (18 FMA each), 2 triangle_solid_angle (3 lengths, a
# cross, 3 dots, an atan2 each), light_at (inverseSqrt, sqrt, a division, the spot's atan2)
DIRECT_PATCH = Ops(atan2=3, rsqrt=10, alu=230, iterations=1)
# pixel setup: 4 screen_plane_point (a ray-plane division each), the footprint's 2×2 solve,
# brdf_eval, light_at
DIRECT_PIXEL = Ops(atan2=1, rsqrt=10, alu=250)
# common/shadow.wgsl shadow_visibility: a 4×4 matrix, a division, 4 texels compared
SHADOW_TAP = Ops(rsqrt=3, alu=50, near_texels=4)
# composite: pow per channel (exp2 ∘ log2), exposure, clamp
COMPOSITE_PIXEL = Ops(exp=6, alu=20)
ADD_PIXEL = Ops(alu=4)
# frame/temporal.wgsl accumulate_still (a still camera, as benchmarks run): this frame's texel,
# its position, one history texel and its position, the footprint (two lengths), the blend
TEMPORAL_STILL = Ops(rsqrt=2, alu=40, near_texels=4)
# accumulate_moving, counted from the shader: this frame's three texels; 16 Catmull-Rom taps of
# two texels, a distance and ~12 operations each; the clamp's 9 neighbours of three texels, a
# normalisation and ~15 operations each; the projection and weights
TEMPORAL_MOVING = Ops(rsqrt=28, alu=390, near_texels=62)
KEEP_PIXEL = Ops(near_texels=2)  # temporal keep: two copies
# temporal lit_motion: per RSM texel of its ≤ LIT_SUBSET² subset two loads, a distance, a division;
# then a 256-lane tree reduction (8 barriers) in one workgroup
LIT_TEXEL = Ops(rsqrt=2, alu=12, near_texels=2, iterations=1)
# vsgl_shadow_ratio: three texels, a ratio per channel and of the sums, the product
SHADOW_RATIO_PIXEL = Ops(alu=30, near_texels=3)
# a raster's fragment: interpolated attributes, packing (fixed-function raster not counted)
FRAGMENT = Ops(alu=30)
VERTEX = Ops(alu=40)  # a 4×4 transform, the shading attributes
# rsm_gather.wgsl: sin, cos, the polar texel; read_vpl (3 textureLoads, normalize, inverseSqrt,
# a division); light_dir_at (normalize); vpl_radiance (sqrt, inverseSqrt, two divisions, two
# Lambert brdf_eval). Its loop bound `params.samples` is re-read from storage every iteration.
RSM_SAMPLE = Ops(sin_cos=2, rsqrt=8, alu=110, texel_loads=3, iterations=1, bound_loads=1)
# gather_full: every lane walks the same texels in order, 4 per iteration
RSM_TEXEL = Ops(rsqrt=6, alu=100, near_texels=3, iterations=0.25)
# rsm_blur.wgsl: 6×6 neighbours (box: the outer ones fill classes a crease cuts off) or 7×7
# (tent), 3 textureLoads and two dots each, then 16 classes summed
BLUR_TAP = Ops(alu=20, near_texels=3, iterations=1)
# rsm_interpolate.wgsl: 4 low-resolution neighbours (position, normal, radiance each)
INTERPOLATE_TAP = Ops(rsqrt=1, alu=25, near_texels=3, iterations=1)
REFINE_LISTING = Ops(atomics=4)  # atomicAdd on the count, 3 atomicMax on the dispatch size
# rsm_mips.wgsl: a leaf from 3 RSM texels (normalize, the VPL's area), a parent from 4 children
# (96-byte clusters loaded lane by lane; the merged lobe's sharpness from its mean cosine;
# the leaf's second moments and lobe normal: ~25 more)
MIP_LEAF = Ops(rsqrt=3, alu=105, near_texels=3)
MIP_PARENT_REGISTERS = Ops(exp=2, rsqrt=4, alu=150, iterations=4)
# vsgl_build.wgsl cut_mark: a cluster's test (flux, normal spread: 5 floats, a length), its
# parent's (the walk stops at the first parent that fails, mostly the first), parent_of's loop
# (bound `params.levels` re-read every iteration; a leaf leaves it at once)
# vsgl_build.wgsl cut_mark, top-down: every cluster reads its parent's mark; only those under
# a cluster above the cut read their own (fluxes, normals, moments) to test it
CUT_MARK = Ops(alu=8, storage_loads=1, iterations=1)
CUT_TEST = Ops(rsqrt=3, alu=60, storage_loads=21)  # + `flat`: the moments along the normal
CUT_BLOCK = 64  # vsgl_build.wgsl BLOCK: clusters per block, counted, scanned and built as one
CUT_SCAN_ENTRY = Ops(alu=4, storage_loads=2, iterations=2)  # a block's count summed, then slotted
BUILD_CLUSTER = Ops(alu=10, storage_loads=1)
# + covariance, lobe normal, `convex` (its level, the normals' length; a cluster mixing faces,
# a minority, also reads its four children's flux, Σ w n and Σ w y)
BUILD_LIGHT = Ops(exp=2, rsqrt=7, alu=160, storage_loads=28)
FIS_LEVEL = Ops(exp=1, rsqrt=2, alu=70, storage_loads=112, iterations=1)  # a kernel, per level
# vsgl_shade.wgsl add_diffuse per pixel-VSGL pair: the offset, d², inverseSqrt, two cosines,
# vsgl_delta_scale4 (a division), sg_unit_clamped_cosine4 (exp, a division, inverseSqrt, the
# Horner series, Hill's fit), in_front4 (the spread along the receiver's normal from the
# VSGL's plane, two heights: 2 square roots, 4 divisions), the RGB accumulation
VSGL_PAIR = Ops(exp=1, rsqrt=9, alu=100)
VSGL_LIGHT_LOAD = Ops(storage_loads=15, iterations=1)  # per invocation (a 4×8 block) and VSGL
# vsgl_shade.wgsl near_weight4 per pixel (distance and height over the VSGL's plane: a square
# root) and, per invocation (a 4×8 block or a pixel) and VSGL, its mean, σ, plane and
# sub-light count loaded; the VSGLs listed and their sub-lights each add a VSGL_PAIR per pixel
VSGL_SHADE = "vsgl/vsgl_shade.wgsl"
NEAR_PIXEL_TEST = Ops(rsqrt=1, alu=13)
NEAR_LIGHT_LOAD = Ops(storage_loads=9, iterations=1)
# per pixel and sub-light of a listed VSGL: gaussian_weight4 (near_weight4, the irradiance
# bound: a square root, a division) and its weight taken again where it has cells
SUB_LIGHT_TEST = Ops(rsqrt=3, alu=40)
# common/patch.wgsl patch_cosine per pixel and cell: four edges clipped to the receiver's
# hemisphere, ≤ 5 of Lambert's edge terms (a cross product, its length, an acos counted as an
# exp, two lengths, a division each); per cell its texel read (read_vpl) and footprint
PATCH = Ops(exp=5, rsqrt=15, alu=160)
CELL_LOAD = Ops(rsqrt=4, alu=60, near_texels=3, iterations=1)
# `--vsgl-near deep`: per invocation and deeper sub-light, its cluster read (24 floats) and made
# a VSGL (vsgl_from_cluster, its convex test: BUILD_LIGHT), the rows' loop; a VSGL_PAIR a pixel
DEEP_LIGHT = BUILD_LIGHT + Ops(storage_loads=24, iterations=9)
# vsgl_visibility_classes.wgsl: per class, every VSGL's id hashed, twice (count, place)
CLASS_VISIT = Ops(alu=12, storage_loads=1, iterations=1)
# vsgl_shade_visible.wgsl: the pixel's class's slots, each VSGL's fields and its tile's origin
VISIBLE_PAIR = Ops(exp=1, rsqrt=9, alu=100, storage_loads=1 + 15 + 6, iterations=1)
# common/ism_lookup.wgsl ism_visibility: the basis, a length and a division, paraboloid
# coordinates; per texel of the 2×2 filter the receiver plane's depth along its direction
# (ism_plane_depth: a division), 4 depth words compared
ISM_LOOKUP = Ops(rsqrt=6, alu=120, storage_loads=4)
ISM_VPL_PAIR = Ops(rsqrt=4, alu=60, storage_loads=16, iterations=1)  # vpl_radiance from IsmVpl
ISM_POINT = Ops(alu=30, storage_loads=4 + 9 * 3)  # a sample, 3 vertices
ISM_CDF_TEXEL = Ops(alu=10, near_texels=2, iterations=1)  # a row, texel after texel
ISM_CDF_ROW = Ops(alu=2, storage_loads=1, iterations=1)
ISM_SELECT = Ops(rsqrt=5, alu=100, texel_loads=3)  # read_vpl + the IsmVpl fields
ISM_SEARCH_STEP = Ops(alu=4, storage_loads=1, iterations=1)
# ism_near.wgsl per window texel: read_vpl (3 textureLoads, normalize, a division),
# ism_near_weight (a length, a square root, two smoothsteps), cell_radiance (two texel edges
# normalised, the parallelogram clipped to the receiver's hemisphere, Lambert's formula over
# ≤ 5 edges: a cross product, three lengths and an acos each, and two BRDFs), the distance
# test for a split; the split cells' two corner loads and quarters (data-dependent) not
ISM_NEAR_TEXEL = Ops(rsqrt=25, alu=390, texel_loads=3, iterations=1)
# ism_shade.wgsl's share of it per pair: the texel unpacked, ism_near_weight
ISM_NEAR_SHARE = Ops(rsqrt=2, alu=30)
ISM_VISIBILITY_VPL = Ops(rsqrt=2, alu=40, storage_loads=20)  # vsgl_visibility_vpls.wgsl
# ism_splat.wgsl: a point into the VPL's paraboloid (the basis twice, length, a division, sqrt),
# its plane's depth gradient (a division, a length); the VPL and the settings are read once per
# workgroup, the point's two vec4s per point
ISM_SPLAT_POINT = Ops(rsqrt=6, alu=100, storage_loads=8)
ISM_SPLAT_BAND_WORDS = 4096  # ism_splat.wgsl BAND_WORDS: a workgroup's rows of a tile
# one (dx, dy) of the splat's square: the disc plane's depth along the texel's direction
# (ism_plane_depth: a division)
ISM_SPLAT_TEXEL = Ops(rsqrt=1, alu=25, iterations=1)
# ism_pull_push.wgsl: 4 children (pull) or parents (push) loaded and one word stored (lane by
# lane), two 4-step loops over a function-local array, an integer div and mod by the level size
ISM_PULL_TEXEL = Ops(alu=40, storage_loads=5, iterations=9)


# --- what the frame decided, read back once --------------------------------------------------


class Frame:
    """A rendered Renderer's dimensions and GPU-side counts, for the models."""

    def __init__(self, renderer):
        self.r = renderer
        self.s = renderer.settings
        self.w, self.h = renderer.width, renderer.height
        self.pixels = self.w * self.h
        pos = renderer.graph.read_texture(renderer.gbuffer.position)
        self.position = pos[..., :3].astype(np.float64)
        self.normal = renderer.graph.read_texture(renderer.gbuffer.normal)[..., :3].astype(
            np.float64)
        self.mask = pos[..., 3] > 0
        self.covered = float(np.count_nonzero(self.mask))
        # lanes per SIMD group: llvmpipe's "256 bits" are 8 f32 lanes; GPUs run 32 (or 64)
        self.simd = 8 if "llvmpipe" in renderer.gpu.description else 32
        self.triangles = renderer.gpu_scene.scene.triangles  # (T, 3, 3)

    def direct_pixels(self, near: float) -> tuple[float, float]:
        """(pixels facing the first light, of them those whose footprint is at least `near` ×
        their distance to it): where frame/direct.wgsl shades, and where it integrates the
        light over the pixel's footprint instead of taking the centre (CPU replica of its test:
        the footprint of a pixel on the surface's plane, from the G-buffer read back)."""
        light = self.r.scene.lights[0]
        if not hasattr(light, "position"):
            return self.covered, 0.0  # a directional light: never the footprint integration
        cam = self.r.scene.camera
        to_light = np.asarray(light.position, np.float64) - self.position
        to_eye = np.asarray(cam.eye, np.float64) - self.position
        d_light = np.linalg.norm(to_light, axis=-1)
        d_eye = np.linalg.norm(to_eye, axis=-1)
        facing = self.mask & (np.sum(self.normal * to_light, axis=-1) > 0)
        cos_v = np.abs(np.sum(self.normal * to_eye, axis=-1)) / np.maximum(d_eye, 1e-9)
        pixel = 2 * math.tan(math.radians(cam.fov_y_deg) / 2) / self.h * d_eye
        footprint = math.sqrt(2) * pixel / np.maximum(cos_v, 1e-3)  # its diagonal, as the shader
        return float(facing.sum()), simd_lanes(facing & (footprint >= near * d_light),
                                               self.simd)

    def buffer(self, p: Pass, prefix: str) -> Buffer:
        """The buffer that `p` binds whose name starts with `prefix`."""
        for h in (*p.reads, *p.writes):
            if isinstance(h, Buffer) and h.name.startswith(prefix):
                return h
        raise LookupError(f"binds no buffer {prefix}*")

    def word(self, p: Pass, prefix: str, index: int = 0) -> int:
        """A u32 of the buffer that `p` binds whose name starts with `prefix`."""
        raw = self.r.graph.read_buffer(self.buffer(p, prefix))
        return int(raw[4 * index: 4 * index + 4].view(np.uint32)[0])

    def texture(self, p: Pass, prefix: str) -> Texture:
        for h in (*p.reads, *p.writes):
            if isinstance(h, Texture) and h.name.startswith(prefix):
                return h
        raise LookupError(f"binds no texture {prefix}*")

    def rsm_size(self, p: Pass) -> int:
        return self.texture(p, "rsm.").size[0]

    def ism(self):
        """The ISM settings the ISM passes were built with (ISM itself, or VSGL's visibility maps
        as methods/vsgl/vsgl_visibility.py shapes them)."""
        if self.r.method == "vsgl":
            v = self.s.vsgl
            return dataclasses.replace(v.visibility_maps(), vpls=v.capacity(self.s.rsm_size),
                                       selection="flux")
        return self.s.ism

    def ism_count(self) -> int:
        return self.ism().vpl_count(self.s.rsm_size)


def simd_lanes(mask: np.ndarray, simd: int) -> float:
    """Lanes that run a branch taken where `mask` is true: every lane of a SIMD group (`simd`
    consecutive invocations of an 8×8 workgroup, row by row) with any pixel taking it, since a
    divergent group runs both sides."""
    h, w = mask.shape
    per_row = min(simd, 8)  # an 8×8 workgroup's row holds 8 invocations
    rows = max(simd // 8, 1)
    padded = np.zeros((-(-h // rows) * rows, -(-w // per_row) * per_row), bool)
    padded[:h, :w] = mask
    groups = padded.reshape(padded.shape[0] // rows, rows, -1, per_row).any(axis=(1, 3))
    return float(groups.sum() * simd)


def shader_const(shader: str, name: str, kind: type = int):
    """A `const` of `shader`: an i32/u32 (kind int) or an f32 (kind float)."""
    pattern = r"[iu]32 = (\d+)u?" if kind is int else r"f32 = ([0-9.eE+-]+)"
    m = re.search(rf"const {name}: {pattern};", load_shader(shader))
    if not m:
        raise LookupError(f"{shader} no longer declares {name}")
    return kind(m.group(1))


# --- the models: pass name → (Ops, how they were counted) -------------------------------------


def _direct(f: Frame, p: Pass):
    grid = shader_const("frame/direct.wgsl", "FOOTPRINT_GRID")
    levels = shader_const("frame/direct.wgsl", "FOOTPRINT_LEVELS")
    near = float(re.search(r"const NEAR_FOOTPRINT: f32 = ([0-9.]+);",
                           load_shader("frame/direct.wgsl")).group(1))
    half = grid // 2
    patches = (levels - 1) * (grid * grid - half * half) + grid * grid
    taps = 4 if f.s.shadow.pixel_rays > 1 else 1  # corners; all N² only where they disagree
    lit, integrated = f.direct_pixels(near)
    return (lit * (DIRECT_PIXEL + taps * SHADOW_TAP) + integrated * patches * DIRECT_PATCH,
            f"{lit:.0f} px facing the light × {taps} shadow taps; {integrated:.0f} lanes in SIMD "
            f"groups with a pixel near it × {patches} footprint patches")


def _composite(f, p):
    return f.pixels * COMPOSITE_PIXEL, "px × (3 pow)"


def _sum(f, p):
    return f.pixels * ADD_PIXEL, "px × 1 add"


def _temporal(f, p):
    if f.word(p, "temporal.still_dispatch", 1) == 0:
        return Ops(), "not dispatched (a moving camera)", {"": 0}
    return f.pixels * TEMPORAL_STILL, "px × one history texel (a still camera)"


def _temporal_moving(f, p):
    if f.word(p, "temporal.moving_dispatch", 1) == 0:
        return Ops(), "not dispatched (a still camera)", {"": 0}
    return f.pixels * TEMPORAL_MOVING, "px × 16 resampled history taps + 9 clamp neighbours"


def _temporal_lit_motion(f, p):
    r = f.rsm_size(p)
    side = r // max(r // shader_const("frame/temporal.wgsl", "LIT_SUBSET"), 1)
    return side * side * LIT_TEXEL, f"{side}² RSM texels in one workgroup"


def _temporal_keep(f, p):
    return f.pixels * KEEP_PIXEL, "px × 2 texel copies"


def _raster(f, p):
    w, h = p.targets[0].size
    return (w * h * FRAGMENT + 3 * len(f.triangles) * VERTEX,
            "target px × fragment + 3 × triangles × vertex (fixed-function raster not counted)")


def _gather_size(p: Pass) -> tuple[int, int]:
    return next(h for h in p.writes if isinstance(h, Texture)).size


def _rsm_gather(f, p):
    w, h = _gather_size(p)
    share = f.covered / f.pixels
    return (w * h * share * f.s.rsm.samples * RSM_SAMPLE,
            f"covered low-res px ({w}×{h}) × {f.s.rsm.samples} samples")


def _rsm_gather_full(f, p):
    r = f.rsm_size(p)
    return f.covered * r * r * RSM_TEXEL, f"covered px × {r}² texels"


def _rsm_refine(f, p):
    n = f.word(p, "rsm_gather.refine_list")
    return (n * f.s.rsm.samples * RSM_SAMPLE, f"{n} refined px × {f.s.rsm.samples} samples",
            {"rsm_gather.refine_list": 16 + 4 * n})


def _rsm_interpolate(f, p):
    n = f.word(p, "rsm_gather.refine_list")
    return (f.pixels * 4 * INTERPOLATE_TAP + n * REFINE_LISTING,
            f"px × 4 taps + {n} listed px × 4 contended atomics",
            {"rsm_gather.refine_list": 16 + 4 * n})


def _shadow_ratio(f, p):
    return f.pixels * SHADOW_RATIO_PIXEL, "px × 3 divisions"


def _blur(f, p):  # rsm_blur.wgsl box: the 6×6 window
    return f.pixels * (36 * BLUR_TAP + Ops(alu=4 * 16)), "px × 36 taps"


def _tent_blur(f, p):  # rsm_blur.wgsl tent: the 7×7 window, a weight per tap
    return f.pixels * (49 * (BLUR_TAP + Ops(alu=4)) + Ops(alu=4 * 16)), "px × 49 taps"


def _rsm_mips(f, p):
    # rsm_mips.wgsl: levels 1 and 2 are summed in registers from each invocation's 4×4 leaves;
    # the levels above read their four children back (4 × 24 floats a parent)
    r = f.rsm_size(p)
    levels = int(r).bit_length()
    in_registers = sum((r >> k) ** 2 for k in (1, 2) if k < levels)
    read_back = sum((r >> k) ** 2 for k in range(3, levels))
    ops = (r * r * MIP_LEAF + in_registers * MIP_PARENT_REGISTERS
           + read_back * (MIP_PARENT_REGISTERS + Ops(storage_loads=4 * (CLUSTER_BYTES // 4))))
    return ops, f"{r}² leaves + {in_registers} parents in registers + {read_back} read back"


def _cluster_count(r: int) -> int:
    from vsgl_wgpu.methods.vsgl.rsm_mips import cluster_count

    return cluster_count(r)


def _cut_mark(f, p):
    # the clusters tested are the children of those above the cut: the cut's own and their
    # siblings, about 4 per VSGL (an estimate; the marks are not read back)
    n, lights = _cluster_count(f.s.rsm_size), f.word(p, "vsgl.cut")
    tested = min(n, 4 * lights)
    return n * CUT_MARK + tested * CUT_TEST, f"{n} clusters, ~{tested} tested"


def _cut_scan(f, p):
    blocks = -(-_cluster_count(f.s.rsm_size) // CUT_BLOCK)
    return blocks * CUT_SCAN_ENTRY, f"{blocks} block counts, one workgroup", {"rsm.clusters": 0}


def _vsgl_build(f, p):
    lights = f.word(p, "vsgl.cut")
    if f.s.vsgl.placement == "level":
        return lights * BUILD_LIGHT, f"{lights} VSGLs", {"vsgl.lights": VSGL_BYTES * lights}
    # only blocks with members are walked: at most one per VSGL
    n = _cluster_count(f.s.rsm_size)
    walked = min(n, CUT_BLOCK * min(lights, -(-n // CUT_BLOCK)))
    return (walked * BUILD_CLUSTER + lights * BUILD_LIGHT, f"≤ {walked} clusters walked, "
            f"{lights} VSGLs", {"vsgl.lights": VSGL_BYTES * lights, "rsm.clusters": CLUSTER_BYTES * lights,
                                "vsgl.cut": 16 + 4 * walked})


def _vsgl_fis(f, p):
    lights, levels = f.word(p, "vsgl.cut"), int(f.s.rsm_size).bit_length()
    return (lights * levels * FIS_LEVEL, f"{lights} kernels × {levels} levels",
            {"vsgl.lights": VSGL_BYTES * lights})


def _vsgl_touched(n: int) -> dict[str, int]:
    """The VSGL list and the cut are allocated for every pyramid cluster; shading reads the
    header and the first n lights (methods/vsgl/vsgl_build.py VSGL_BYTES a light)."""
    return {"vsgl.lights": VSGL_BYTES * n, "vsgl.cut": 16}


def _vsgl_shade(f, p):
    n = f.word(p, "vsgl.cut")
    bx, by = p.block
    blocks = -(-f.w // bx) * -(-f.h // by)
    return (blocks * bx * by * n * VSGL_PAIR + blocks * n * VSGL_LIGHT_LOAD,
            f"px × {n} VSGLs; one VSGL load per {bx}×{by} block", _vsgl_touched(n))


def _fields(raw: np.ndarray, name: str, width: int, dtype=np.float32) -> np.ndarray:
    off = VSGL.offset(name)
    return raw[:, off: off + 4 * width].copy().view(dtype).astype(np.float64)


def _blend(q: np.ndarray, mean, inv_var, plane, reach) -> np.ndarray:
    """vsgl_shade.wgsl near_weight4 at receivers q (..., 3) of one light."""
    full, start, plane_full, plane_start = reach
    t = q - mean
    lam = np.einsum("...c,...c->...", t, t) * inv_var
    height = np.abs(t @ plane) * math.sqrt(max(inv_var, 0.0))
    return np.clip(np.maximum((lam - full) / (start - full),
                              (height - plane_full) / (plane_start - plane_full)), 0.0, 1.0)


def _levels(sub: np.ndarray, rsm: int) -> np.ndarray:
    """The pyramid level of each Vsgl's cluster, from its index (common/cluster_tree.wgsl
    cluster_level)."""
    ids = _fields(sub, "id", 1, np.uint32)[:, 0].astype(np.int64)
    x = 4 * rsm * rsm - 3 * ids
    return (2 * int(math.log2(rsm)) + 2 - np.ceil(np.log2(x)).astype(np.int64)) // 2


def _further_sides(sub: np.ndarray, rsm: int, near: str) -> np.ndarray:
    """vsgl_shade.wgsl further_side: with `patches` sub_light_cells' count a side (1 where the
    sub-light faces one way, else its texels up to CELLS_SIDE); with `deep` its own sub-lights'
    (4 a side, 2 at level 1, none at the leaves)."""
    level = _levels(sub, rsm)
    if near == "deep":
        return np.where(level == 0, 0, 2 ** np.minimum(level, 2))
    one_way = ((_fields(sub, "face_spread", 1)[:, 0] > 0)
               & (np.linalg.norm(_fields(sub, "normal", 3), axis=1)
                  >= shader_const("common/vsgl.wgsl", "COHERENT", float)))
    return np.where(one_way, 1, np.minimum(2 ** level, shader_const(VSGL_SHADE, "CELLS_SIDE")))


def near_lists(f: Frame, p: Pass, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(VSGLs listed, sub-lights shaded, further lights shaded: cells or deeper sub-lights) per
    invocation of the vsgl_near pass `p` (rows × columns of its blocks, or of pixels): a CPU
    replica of vsgl_shade.wgsl's near_blocks / near_pixels listing (near_weight4, `refines`
    with its NEAR_LIST and loop budget, then with `--vsgl-near deep` or `patches` each listed
    VSGL's sub-lights by gaussian_weight4 and `refines_further`) on the frame's read-back
    G-buffer, light loops' image and VSGLs. Deeper sub-lights are counted whether or not their
    cluster is empty (the shader skips the empty ones' shading, not their test)."""
    raw = f.r.graph.read_buffer(f.buffer(p, "vsgl.lights"))[:n * VSGL_BYTES].reshape(n, -1)
    mean, inv_var, plane = _fields(raw, "mean", 3), _fields(raw, "inv_variance", 1)[:, 0], \
        _fields(raw, "plane", 3)
    refine = _fields(raw, "refine", 1, np.uint32)[:, 0].astype(np.int64)
    reach = tuple(shader_const(VSGL_SHADE, k, float)
                  for k in ("NEAR_FULL", "NEAR_START", "NEAR_PLANE_FULL", "NEAR_PLANE_START"))
    budget = near_budget(f.r.gpu.loop_cap)
    bx, by = p.block
    # each invocation's pixels, clamped at the image's edge as read_row does
    ys = np.minimum(np.arange(-(-f.h // by) * by), f.h - 1)
    xs = np.minimum(np.arange(-(-f.w // bx) * bx), f.w - 1)
    rows, cols = len(ys) // by, len(xs) // bx

    def blocks(a):
        a = a[ys][:, xs].reshape(rows, by, cols, bx, *a.shape[2:]).swapaxes(1, 2)
        return a.reshape(rows * cols, bx * by, *a.shape[4:])

    q, nrm = blocks(f.position), blocks(f.normal)
    active = blocks(f.mask).any(axis=1)
    listed = np.zeros(len(q), np.int64)
    spent = np.where(active, n, 0).astype(np.int64)  # the loop over the VSGLs, charged first
    takes = []
    for j in range(n):
        w = _blend(q, mean[j], inv_var[j], plane[j], reach)
        take = (active & (listed < NEAR_LIST) & (w.min(axis=1) < 1.0) & (refine[j] > 0)
                & (spent + refine[j] <= budget))
        listed += take
        spent += take * refine[j]
        takes.append(take)
    subs = spent - np.where(active, n, 0)
    cells = np.zeros(len(q), np.int64)
    if f.s.vsgl.near in ("refine", "none") or f.s.vsgl.lobes == "sg":  # sg: no diffuse light
        return listed.reshape(rows, cols), subs.reshape(rows, cols), cells.reshape(rows, cols)
    # the receivers' thresholds: ε × their irradiance in the light loops' image
    material = f.r.graph.read_texture(f.r.gbuffer.material)[..., :3].astype(np.float64)
    weight = f.r.graph.read_texture(f.r.gbuffer.normal)[..., 3:].astype(np.float64)
    shaded = next(h for h in p.reads if isinstance(h, Texture) and h.name.startswith("vsgl_shade"))
    k = material * weight / math.pi
    e = f.r.graph.read_texture(shaded)[..., :3].astype(np.float64) / np.maximum(k, 1e-30)
    least = blocks(shader_const(VSGL_SHADE, "REFINE_SHARE", float)
                   * np.where(k > 1e-6, e, 0.0).sum(-1))
    near = f.r.graph.read_buffer(f.buffer(p, "vsgl.near")).reshape(-1, VSGL_BYTES)
    sides = _further_sides(near, f.s.rsm_size, f.s.vsgl.near)
    s_mean, s_inv, s_plane = _fields(near, "mean", 3), _fields(near, "inv_variance", 1)[:, 0], \
        _fields(near, "plane", 3)
    s_flux = _fields(near, "diffuse", 3).sum(1)
    cell_list = shader_const(VSGL_SHADE, "CELL_LIST")
    block_rows = shader_const(VSGL_SHADE, "BLOCK_Y")
    counted = np.zeros(len(q), np.int64)
    for j in range(n):
        at = np.nonzero(takes[j])[0]
        for i in range(j * NEAR_SUBLIGHTS, j * NEAR_SUBLIGHTS + refine[j]):
            if not at.size:
                break
            qa = q[at]
            g = _blend(qa, s_mean[i], s_inv[i], s_plane[i], reach)
            sigma = 1.0 / math.sqrt(s_inv[i])
            d_min = np.maximum(np.linalg.norm(qa - s_mean[i], axis=-1) - 2 * sigma, sigma)
            bound = s_flux[i] * 2 * math.pi * sigma * sigma / (d_min * d_min)
            share = np.clip(bound / np.maximum(least[at], 1e-30) - 1.0, 0.0, 1.0)
            g = np.where(np.abs(nrm[at] @ s_plane[i]) > 0.999, 1.0, 1.0 - (1.0 - g) * share)
            cost = int(sides[i]) ** 2 * (block_rows + 1 + 4 * (f.s.vsgl.near == "deep")) + 1
            take = ((g.min(axis=1) < 1.0) & (sides[i] > 0) & (counted[at] < cell_list)
                    & (spent[at] + cost <= budget))
            counted[at] += take
            spent[at] += take * cost
            cells[at] += take * int(sides[i]) ** 2
    return listed.reshape(rows, cols), subs.reshape(rows, cols), cells.reshape(rows, cols)


def _vsgl_near(f, p):
    n = f.word(p, "vsgl.cut")
    listed, subs, cells = near_lists(f, p, n)
    invocations, listed, subs, cells = listed.size, int(listed.sum()), int(subs.sum()), \
        int(cells.sum())
    bx, by = p.block
    k = bx * by
    test = k * NEAR_PIXEL_TEST + NEAR_LIGHT_LOAD
    # the block shape lists first and then, per listed VSGL, takes its weights again
    again = test if k > 1 else Ops()
    pair = k * VSGL_PAIR + VSGL_LIGHT_LOAD
    # with deep or patches, per sub-light its weights (near_weight4, the bound) and, per
    # further light, a patch or a VSGL pair at every pixel
    further = f.s.vsgl.near in ("deep", "patches")
    sub_test = k * SUB_LIGHT_TEST if further else Ops()
    deep = f.s.vsgl.near == "deep"
    per_further, what = ((k * VSGL_PAIR + DEEP_LIGHT, "deeper sub-lights") if deep
                         else (k * PATCH + CELL_LOAD, "cells"))
    return (invocations * n * test + listed * (again + pair) + subs * (pair + sub_test)
            + cells * per_further,
            f"{invocations} invocations ({bx}×{by} px) × {n} VSGLs tested, {listed} listed "
            f"with {subs} sub-lights, {cells} {what} (a CPU replica of the listing)",
            {**_vsgl_touched(n), "vsgl.near": VSGL_BYTES * NEAR_SUBLIGHTS * n})


def _vsgl_shade_visible(f, p):
    n = f.word(p, "vsgl.cut")
    stride = f.ism().interleave ** 2
    return (f.covered * n / stride * (VISIBLE_PAIR + ISM_LOOKUP),
            f"covered px × {n}/{stride} VSGLs of its class, each with an ISM lookup",
            _vsgl_touched(n))


def _vsgl_classes(f, p):
    n = f.word(p, "vsgl.cut")
    stride = f.ism().interleave ** 2
    return stride * n * CLASS_VISIT, f"{stride} classes × {n} VSGLs", _vsgl_touched(n)


def _vsgl_visibility_vpls(f, p):
    n = f.ism_count()
    return n * ISM_VISIBILITY_VPL, f"{n} maps", {"vsgl.lights": VSGL_BYTES * n, "vsgl.cut": 16}


def _ism_points(f, p):
    n = f.ism().points
    return n * ISM_POINT, f"{n} points"


def _ism_cdf_rows(f, p):
    r = f.rsm_size(p)
    return r * r * ISM_CDF_TEXEL, f"{r}² texels"


def _ism_cdf_total(f, p):
    r = f.s.rsm_size
    return r * ISM_CDF_ROW, f"{r} rows, one invocation", {"ism.cdf": 4 * 2 * r}


def _ism_vpls(f, p):
    n, r = f.ism_count(), f.rsm_size(p)
    steps = 2 * math.ceil(math.log2(r))
    return (n * (ISM_SELECT + steps * ISM_SEARCH_STEP), f"{n} VPLs × {steps} search steps",
            {"rsm.": 16 * n, "ism.cdf": 4 * steps * n})


def _ism_splat(f, p):
    s, n = f.ism(), f.ism_count()
    # the mean splat ellipse (ism_splat.wgsl) at a typical point: half the scene's extent away,
    # seen at 45° (cos_b = 0.7, v.z = 0.7), its axes diagonal to the texel grid; an estimate,
    # the splats are not read back
    corners = f.triangles.reshape(-1, 3)
    d = 0.5 * float(np.linalg.norm(corners.max(0) - corners.min(0)))
    major = min(s.splat_scale * s.tile * s.point_radius(scene_area(f.triangles)) / (2 * d * 1.7),
                s.splat_max)
    minor = 0.7 * major
    extent = math.sqrt((major * major + minor * minor) / 2)
    square = (2 * math.ceil(extent) + 1) ** 2
    disc = max(math.pi * major * minor, 1.0)
    radius = math.sqrt(major * minor)
    # every band of a tile walks all of the VPL's points (clipped to its rows); each band's
    # words are cleared and stored once (workgroup memory, then the atlas)
    bands = max(1, s.tile * s.tile // ISM_SPLAT_BAND_WORDS)
    per_point = ISM_SPLAT_POINT + square / bands * ISM_SPLAT_TEXEL + Ops(atomics=disc / bands)
    per_tile = Ops(atomics=2 * s.tile * s.tile)
    return (n * (bands * s.points_per_vpl * per_point + per_tile),
            f"{n} VPLs × {bands} band(s) × {s.points_per_vpl} points × ~{disc:.1f} workgroup "
            f"atomicMin (estimated mean radius {radius:.2f} texels)")


def _ism_pull_push(f, p):
    # one dispatch: pull levels 1..L, then push L..1 (ism_pull_push.wgsl)
    s, n = f.ism(), f.ism_count()
    texels = (sum((s.tile >> k) ** 2 for k in range(1, s.levels + 1))
              + sum((s.tile >> k) ** 2 for k in range(s.levels)))
    return n * texels * ISM_PULL_TEXEL + n * 64 * s.levels * Ops(bound_loads=1), \
        f"{n} tiles × {texels} texels (pull and push)"


def _ism_shade(f, p):
    s = f.ism()
    per = s.vpl_count(f.s.rsm_size) / s.interleave ** 2
    share = ISM_NEAR_SHARE if s.gathers_near() else Ops()
    return (f.covered * per * (ISM_VPL_PAIR + ISM_LOOKUP + share),
            f"covered px × {per:g} VPLs with an ISM lookup")


def _ism_near(f, p):
    s, r = f.ism(), f.rsm_size(p)
    cells = 2 * math.ceil(s.near_half(r) / s.near_stride(r)) + 1
    return (f.covered * cells * cells * ISM_NEAR_TEXEL,
            f"covered px × {cells}² RSM texels (every {s.near_stride(r)}th)")


MODELS = {
    "gbuffer": _raster, "shadow": _raster, "rsm": _raster, "direct": _direct,
    "direct_sum": _sum, "indirect_sum": _sum, "composite": _composite,
    "temporal": _temporal, "temporal_moving": _temporal_moving, "temporal_keep": _temporal_keep,
    "temporal_lit_motion": _temporal_lit_motion,
    "rsm_gather": _rsm_gather, "rsm_gather_full": _rsm_gather_full, "rsm_refine": _rsm_refine,
    "rsm_interpolate": _rsm_interpolate, "rsm_blur": _blur, "ism_blur": _tent_blur,
    "vsgl_blur": _tent_blur, "vsgl_blur_unshadowed": _tent_blur, "vsgl_shadow_ratio": _shadow_ratio,
    "rsm_mips": _rsm_mips, "vsgl_cut_mark": _cut_mark,
    "vsgl_cut_scan": _cut_scan, "vsgl_build": _vsgl_build, "vsgl_fis": _vsgl_fis,
    "vsgl_shade": _vsgl_shade, "vsgl_near": _vsgl_near, "vsgl_shade_visible": _vsgl_shade_visible,
    "vsgl_count_classes": _vsgl_classes, "vsgl_place_classes": _vsgl_classes,
    "vsgl_visibility_vpls": _vsgl_visibility_vpls, "ism_points": _ism_points,
    "ism_cdf_rows": _ism_cdf_rows, "ism_cdf_total": _ism_cdf_total, "ism_vpls": _ism_vpls,
    "ism_splat": _ism_splat, "ism_pull_push": _ism_pull_push, "ism_shade": _ism_shade,
    "ism_near": _ism_near,
}

_CONTENDED = {"rsm_interpolate"}  # its atomics all hit the refine list's 4-word header


def base_name(name: str) -> str:
    """The model's key: a pass name without its instance suffix (`direct@2` → `direct`)."""
    return name.split("@", 1)[0]


def graph_bytes(p: Pass, touched: dict[str, int] | None = None) -> tuple[int, int, int]:
    """(read, written, of both those in textures): every handle once, at its allocated size,
    or at `touched[prefix]` bytes for a handle whose name starts with a prefix (a buffer
    allocated for its capacity, of which the pass reads or writes a part)."""
    def size(h) -> int:
        for prefix, n in (touched or {}).items():
            if h.name.startswith(prefix):
                return min(n, handle_bytes(h))
        return handle_bytes(h)

    read = sum(size(h) for h in p.reads)
    written = sum(size(h) for h in p.writes)
    tex = sum(size(h) for h in (*p.reads, *p.writes) if isinstance(h, Texture))
    return read, written, tex


def pass_work(frame: Frame, p: Pass) -> Work:
    model = MODELS.get(base_name(p.name))
    if model is None:
        return Work(*graph_bytes(p))
    try:
        ops, how, *touched = model(frame, p)
    except (LookupError, ImportError, AttributeError, TypeError, ValueError) as exc:
        return Work(*graph_bytes(p), model=f"op model failed: {exc}")
    kind = "global_contended" if base_name(p.name) in _CONTENDED else "global"
    return Work(*graph_bytes(p, touched[0] if touched else None), ops, kind, how)
