"""Export a project Scene to Mitsuba 3 and render direct / one-bounce indirect with it.

The export follows CONVENTIONS.md, which was written to match these Mitsuba 3 plugins exactly
(checked against their sources, Mitsuba 3.9):

- ``spot`` emitter: ``intensity`` is the on-axis radiant intensity (W/sr), ``cutoff_angle`` and
  ``beam_width`` in degrees; falloff 1 inside the beam, ``(cutoff − θ)/(cutoff − beam)`` linear in
  the *angle* between them, 0 outside; irradiance ``I·falloff/d²`` (no 1/π). Local +z is the
  axis, so ``to_world = look_at(position, target, up)``.
- ``point`` emitter: ``intensity`` (W/sr, every direction) at ``position``; ``directional``:
  ``irradiance`` (W/m² on a surface facing it), ``direction`` = the way the light travels.
  Every light of ``Scene.lights`` is one emitter; Mitsuba's emitters add.
- Lambert: ``twosided(diffuse)``, f = albedo/π.
- GGX: ``twosided(roughconductor)`` with ``distribution='ggx'``, ``alpha`` = the scene's α,
  ``sample_visible``, no ``material`` preset, so Mitsuba's default complex IOR η = 0 + 1i, whose
  conductor Fresnel term is exactly 1 at every angle (r_s = r_p = 1 in ``fresnel_conductor``);
  ``specular_reflectance`` = albedo. Mitsuba's ``G`` is the separable Smith product with
  G1 = 2/(1 + sqrt(1 + α² tan²θ)), as in CONVENTIONS.md.
- ``diffuse_weight`` w: ``blendbsdf`` with ``weight`` = w, ``bsdf_0`` = GGX, ``bsdf_1`` = diffuse
  (blend = (1 − w)·bsdf_0 + w·bsdf_1), the whole wrapped in ``twosided``.
- Meshes: one ``mi.Mesh`` per scene material, built from the world-space triangles without
  vertex normals (and with ``face_normals``), so shading uses the geometric normal; a scene with
  smooth normals (``"normals": "vertex"``) gives its per-corner normals as ``vertex_normals``
  (``face_normals`` false: Mitsuba interpolates them, CONVENTIONS.md), and UVs as
  ``vertex_texcoords``.
- Textures: a textured material's reflectance (diffuse ``reflectance``, GGX
  ``specular_reflectance``) is a ``bitmap`` of the albedo factor × the texture's level 0 in
  linear float32 (the 8-bit sRGB texels decoded exactly as the GPU decodes them),
  ``raw`` (no second decode), ``filter_type='bilinear'``, ``wrap_mode='repeat'``: the
  reference's filter (texture.wgsl). Mitsuba's UV (0, 0) is the bitmap's first row, as ours.
- Sensor: ``perspective``, ``fov_axis='y'``, ``to_world = look_at(eye, target, up)``. Mitsuba's
  look_at puts local +x on ``up × f`` (= −r) and its camera-to-sample map mirrors x, so pixel
  (x, y) from the top-left looks along f + (2x/W − 1)·tan(fov/2)·(W/H)·r + (1 − 2y/H)·tan(fov/2)·u,
  exactly the CONVENTIONS pinhole (verified by rendering, see tests). ``hdrfilm`` with a ``box``
  reconstruction filter (radius 0.5: each sample lands in exactly one pixel, so a pixel is its
  area average), ``pixel_format='rgb'``, float32.
- Integrator: ``path`` with ``hide_emitters``; ``max_depth`` 2 = direct only, 3 = direct + one
  bounce. Russian roulette starts at depth 5 (``rr_depth`` default), so it never acts here.

Indirect = (max_depth 3) − (max_depth 2) rendered with the same seed: Mitsuba's path integrator
draws the same random numbers for the camera ray and the first vertex in both (the depth-2 run
stops before drawing the second vertex's light sample), so the difference is the one-bounce
contribution sample by sample and carries none of the direct image's noise. This holds in the
llvm variant (one wavefront, one random stream per lane, i.e. per sample). In scalar_rgb the
samples of a pixel share one stream, which the depth-3 run advances further, so there it holds
only for one sample per pixel per call: ``render_mitsuba`` renders scalar batches one sample per
call (each with its own seed). It checks the result (no pixel may go negative).

Variant: ``llvm_ad_rgb`` needs a libLLVM ≥ 17 (Debian 12: ``apt-get install libllvm19``); with
LLVM 15/16 the first llvm render aborts the whole process. The library is found on disk before
Mitsuba is imported (``DRJIT_LIBLLVM_PATH`` is pointed at it), and the version Dr.Jit actually
loaded is checked (``drjit.detail.llvm_version()``, which renders nothing) before llvm is
chosen. Otherwise ``scalar_rgb``. ``VSGL_MITSUBA_VARIANT`` overrides the choice.
"""

from __future__ import annotations

import glob
import math
import os
import re
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from ..scene.camera import any_up
from ..scene.loader import DirectionalLight, Light, PointLight, Scene

MIN_LLVM_MAJOR = 17
_LLVM_DIRS = (
    "/usr/lib/x86_64-linux-gnu",
    "/usr/lib/aarch64-linux-gnu",
    "/usr/lib64",
    "/usr/lib",
    "/usr/local/lib",
    "/usr/lib/llvm-*/lib",
    "/opt/homebrew/opt/llvm/lib",
    "/usr/local/opt/llvm/lib",
)


# ----------------------------------------------------------------------------- variant choice


def _llvm_major(path: str) -> int | None:
    """Major version from a libLLVM file name: libLLVM-19.so, libLLVM.so.19.1, libLLVM-14.0.6.so.1."""
    name = os.path.basename(os.path.realpath(path))
    for pat in (r"libLLVM-(\d+)", r"libLLVM\.so\.(\d+)", r"libLLVM\.(\d+)\.dylib"):
        m = re.search(pat, name)
        if m:
            return int(m.group(1))
    m = re.search(r"llvm-(\d+)", path)  # /usr/lib/llvm-19/lib/libLLVM.so
    return int(m.group(1)) if m else None


def find_libllvm(min_major: int = MIN_LLVM_MAJOR) -> str | None:
    """Newest libLLVM ≥ min_major found on disk (no library is loaded), or None."""
    best: tuple[int, str] | None = None
    for d in _LLVM_DIRS:
        for p in glob.glob(os.path.join(d, "libLLVM*.so*")) + glob.glob(os.path.join(d, "libLLVM*.dylib")):
            major = _llvm_major(p)
            if major is not None and major >= min_major and (best is None or major > best[0]):
                best = (major, p)
    return best[1] if best else None


def _prepare_llvm_env() -> bool:
    """Point Dr.Jit at a usable libLLVM before it loads one. True if one looks usable."""
    given = os.environ.get("DRJIT_LIBLLVM_PATH")
    if given:
        major = _llvm_major(given)
        return major is None or major >= MIN_LLVM_MAJOR  # unknown name: checked after import
    if "drjit" in sys.modules:  # too late to steer the search; the loaded version is checked
        return True
    lib = find_libllvm()
    if lib is None:
        return False
    os.environ["DRJIT_LIBLLVM_PATH"] = lib
    return True


_LLVM_ON_DISK = _prepare_llvm_env()

import drjit as dr  # noqa: E402  (after DRJIT_LIBLLVM_PATH is set)
import mitsuba as mi  # noqa: E402

_CHOSEN: str | None = None


def llvm_usable() -> bool:
    """Whether the llvm variants can render without aborting the process (LLVM ≥ 17 loaded)."""
    if not _LLVM_ON_DISK or "llvm_ad_rgb" not in mi.variants():
        return False
    try:
        if not dr.has_backend(dr.JitBackend.LLVM):
            return False
        return tuple(dr.detail.llvm_version())[0] >= MIN_LLVM_MAJOR
    except Exception:
        return False


def choose_variant(variant: str | None = None) -> str:
    """Set and return the Mitsuba variant: `variant`, $VSGL_MITSUBA_VARIANT, llvm_ad_rgb, scalar_rgb."""
    global _CHOSEN
    variant = variant or os.environ.get("VSGL_MITSUBA_VARIANT") or _CHOSEN
    if variant is None:
        variant = "llvm_ad_rgb" if llvm_usable() else "scalar_rgb"
    if variant.startswith("llvm") and not llvm_usable():
        raise RuntimeError(
            f"Mitsuba variant {variant} needs libLLVM >= {MIN_LLVM_MAJOR} (Debian: apt-get install "
            "libllvm19); with an older one the first llvm render aborts the process. Use scalar_rgb."
        )
    if not variant.endswith("_rgb"):
        raise ValueError(f"need an RGB variant (the project renders RGB), got {variant}")
    mi.set_variant(variant)
    _CHOSEN = variant
    return variant


# ----------------------------------------------------------------------------- export


def _rgb(v) -> dict:
    return {"type": "rgb", "value": [float(x) for x in v]}


def _reflectance(mat) -> dict:
    """The albedo as a Mitsuba texture: a constant, or the bitmap of albedo × texture."""
    if mat.texture is None:
        return _rgb(mat.albedo)
    image = np.ascontiguousarray(mat.texture.linear(0) * np.asarray(mat.albedo, np.float32))
    return {"type": "bitmap", "bitmap": mi.Bitmap(image), "raw": True,
            "filter_type": "bilinear", "wrap_mode": "repeat"}


def material_bsdf(mat) -> dict:
    """Mitsuba BSDF dict of a project Material (CONVENTIONS.md materials)."""
    diffuse = {"type": "diffuse", "reflectance": _reflectance(mat)}
    if mat.roughness is None or mat.diffuse_weight >= 1.0:
        inner = diffuse
    else:
        ggx = {
            "type": "roughconductor",
            "distribution": "ggx",
            "alpha": float(mat.roughness),
            "sample_visible": True,
            # no `material`: η = 0 + 1i, Fresnel ≡ 1 exactly; colour through specular_reflectance
            "eta": 0.0,
            "k": 1.0,
            "specular_reflectance": _reflectance(mat),
        }
        if mat.diffuse_weight <= 0.0:
            inner = ggx
        else:  # (1 − w)·bsdf_0 + w·bsdf_1
            inner = {"type": "blendbsdf", "weight": float(mat.diffuse_weight), "bsdf_0": ggx, "bsdf_1": diffuse}
    return {"type": "twosided", "material": inner}


def _mesh(name: str, tris: np.ndarray, bsdf: dict, normals: np.ndarray | None = None,
          uvs: np.ndarray | None = None):
    """A Mitsuba mesh of unshared world-space triangles: face normals only, or per-corner
    vertex normals; per-corner UVs where given."""
    props = mi.Properties()
    props["bsdf"] = mi.load_dict(bsdf)
    props["face_normals"] = normals is None
    n = len(tris)
    mesh = mi.Mesh(name, 3 * n, n, props=props, has_vertex_normals=normals is not None,
                   has_vertex_texcoords=uvs is not None)
    params = mi.traverse(mesh)

    def flat(key, a):  # flat x0 y0 z0 x1 ...; the buffers' own types (dynamic arrays, in every variant)
        params[key] = type(params[key])(np.ascontiguousarray(a, np.float32).reshape(-1))

    flat("vertex_positions", tris)
    params["faces"] = type(params["faces"])(np.arange(3 * n, dtype=np.uint32))
    if normals is not None:
        flat("vertex_normals", normals)
    if uvs is not None:
        flat("vertex_texcoords", uvs)
    params.update()
    return mesh


def _look_at(eye, target, up):
    return mi.ScalarTransform4f().look_at(
        origin=[float(x) for x in eye], target=[float(x) for x in target], up=[float(x) for x in up]
    )


def emitter_dict(light: Light) -> dict:
    """Mitsuba emitter dict of a project light (CONVENTIONS.md lights)."""
    if isinstance(light, PointLight):
        return {"type": "point", "position": [float(x) for x in light.position], "intensity": _rgb(light.intensity)}
    if isinstance(light, DirectionalLight):
        return {"type": "directional", "direction": [float(x) for x in light.direction],
                "irradiance": _rgb(light.irradiance)}
    return {
        "type": "spot",
        "intensity": _rgb(light.intensity),
        "cutoff_angle": float(light.cutoff_deg),
        "beam_width": float(light.beam_width_deg),
        "to_world": _look_at(light.position, light.target, any_up(light.axis)),
    }


def integrator_dict(max_depth: int) -> dict:
    return {"type": "path", "max_depth": int(max_depth), "hide_emitters": True}


def to_mitsuba_dict(scene: Scene, width: int, height: int, spp: int, max_depth: int = 3, seed: int = 0) -> dict:
    """Mitsuba 3 scene dict (for mi.load_dict) of `scene`, per CONVENTIONS.md.

    Meshes are mi.Mesh objects of the current variant (one is chosen if none was).
    """
    if _CHOSEN is None:
        choose_variant()
    cam = scene.camera
    lo, hi = scene.bounds
    extent = float(np.linalg.norm(np.maximum(hi, cam.eye) - np.minimum(lo, cam.eye)))
    d: dict = {
        "type": "scene",
        "integrator": integrator_dict(max_depth),
        "sensor": {
            "type": "perspective",
            "fov_axis": "y",
            "fov": float(cam.fov_y_deg),
            "near_clip": max(extent * 1e-6, 1e-7),
            "far_clip": extent * 10.0,
            "to_world": _look_at(cam.eye, cam.target, cam.up),
            "sampler": {"type": "independent", "sample_count": int(spp), "seed": int(seed)},
            "film": {
                "type": "hdrfilm",
                "width": int(width),
                "height": int(height),
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
                "component_format": "float32",
                "sample_border": False,
            },
        },
    }
    for i, light in enumerate(scene.lights):
        d[f"light_{i:03d}"] = emitter_dict(light)
    for i, mat in enumerate(scene.materials):
        sel = scene.material_ids == i
        if not np.any(sel):
            continue
        key = f"mesh_{i:03d}_" + re.sub(r"[^A-Za-z0-9_]", "_", mat.name)
        normals = None if scene.vertex_normals is None else scene.vertex_normals[sel]
        uvs = None if scene.uvs is None or mat.texture is None else scene.uvs[sel]
        d[key] = _mesh(key, scene.triangles[sel], material_bsdf(mat), normals, uvs)
    return d


# ----------------------------------------------------------------------------- rendering


@dataclass
class MitsubaResult:
    direct: np.ndarray  # (H, W, 3) float32, max_depth 2
    indirect: np.ndarray  # (H, W, 3) float32, max_depth 3 − max_depth 2, same seeds
    total: np.ndarray
    variance: dict = field(default_factory=dict)  # name → (H, W, 3) variance of the mean
    seconds: float = 0.0  # wall time of all renders (both depths, all batches)
    spp: int = 0
    batches: int = 0
    variant: str = ""
    samples_per_second: float = 0.0  # camera samples (one path, depth 3) per second


def _render(mscene, integrator, spp: int, seed: int) -> np.ndarray:
    img = mi.render(mscene, integrator=integrator, spp=spp, seed=seed)
    return np.array(img, dtype=np.float32)


def render_mitsuba(
    scene: Scene,
    width: int,
    height: int,
    spp: int,
    seed: int = 0,
    variant: str | None = None,
    batches: int | None = None,
) -> MitsubaResult:
    """Direct (max_depth 2) and one-bounce indirect (3 − 2, same seed) with Mitsuba.

    The spp are split into `batches` independent batches (different seeds); the per-pixel variance
    of the mean is the batches' sample variance / batches. Each batch renders both depths with the
    same seed, so the indirect image is free of the direct image's noise.
    """
    var = choose_variant(variant)
    if batches is None:
        batches = min(16, spp)
    batches = max(2, min(batches, spp))
    spp_b = max(1, math.ceil(spp / batches))
    mscene = mi.load_dict(to_mitsuba_dict(scene, width, height, spp_b, 3, seed))
    integ2 = mi.load_dict(integrator_dict(2))
    integ3 = mi.load_dict(integrator_dict(3))
    directs, indirects = [], []
    t0 = time.perf_counter()
    t3 = 0.0
    # llvm: one call per batch (one PCG stream per lane, i.e. per sample). scalar: a pixel's
    # samples share one stream, which the depth-3 run advances further, so sample k ≥ 2 would
    # differ between depths: render one sample per pixel per call instead.
    per_call = spp_b if var.startswith("llvm") else 1
    for b in range(batches):
        d2 = np.zeros((height, width, 3), np.float32)
        d3 = np.zeros((height, width, 3), np.float32)
        for j in range(spp_b // per_call):
            s = (int(seed) * 1000003 + b * 7919 + j * 104729 + 1) & 0x7FFFFFFF
            d2 += _render(mscene, integ2, per_call, s)
            ta = time.perf_counter()
            d3 += _render(mscene, integ3, per_call, s)
            t3 += time.perf_counter() - ta
        d2 /= spp_b // per_call
        d3 /= spp_b // per_call
        ind = d3 - d2
        # sample-by-sample difference: negative only by float rounding
        scale = max(float(np.abs(d3).max()), 1e-30)
        if float(ind.min()) < -1e-3 * scale:
            raise RuntimeError(
                f"Mitsuba {var}: depth-3 minus depth-2 went negative ({ind.min():.3g}): the two "
                "renders did not draw the same random numbers"
            )
        directs.append(d2)
        indirects.append(np.maximum(ind, 0.0))
    seconds = time.perf_counter() - t0
    D, I = np.stack(directs), np.stack(indirects)  # noqa: E741
    T = D + I
    k = len(D)

    def vmean(x):
        return (np.var(x, axis=0, ddof=1) / k).astype(np.float32)

    direct, indirect = D.mean(0).astype(np.float32), I.mean(0).astype(np.float32)
    return MitsubaResult(
        direct=direct,
        indirect=indirect,
        total=(direct + indirect).astype(np.float32),
        variance={"direct": vmean(D), "indirect": vmean(I), "total": vmean(T)},
        seconds=seconds,
        spp=spp_b * batches,
        batches=batches,
        variant=var,
        samples_per_second=width * height * spp_b * batches / max(t3, 1e-9),
    )


# ----------------------------------------------------------------------------- geometry helpers


def camera_rays(scene: Scene, width: int, height: int, offsets=((0.5, 0.5),)) -> np.ndarray:
    """CONVENTIONS pinhole directions (n_offsets, H, W, 3) for pixel + offset."""
    r, u, f = scene.camera.basis()
    t = math.tan(math.radians(scene.camera.fov_y_deg) / 2)
    out = []
    for ox, oy in offsets:
        x = (np.arange(width) + ox) / width
        y = (np.arange(height) + oy) / height
        X, Y = np.meshgrid(x, y)
        d = f + ((2 * X - 1) * t * width / height)[..., None] * r + ((1 - 2 * Y) * t)[..., None] * u
        out.append(d / np.linalg.norm(d, axis=-1, keepdims=True))
    return np.stack(out)


def raycast(scene: Scene, origin: np.ndarray, dirs: np.ndarray, chunk: int = 2048) -> tuple[np.ndarray, np.ndarray]:
    """Closest hit (triangle index, -1 for none; distance, inf) of rays, brute-force Möller–Trumbore."""
    tri = scene.triangles.astype(np.float64)
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    shp = dirs.shape[:-1]
    D = dirs.reshape(-1, 3).astype(np.float64)
    ids = np.full(len(D), -1, np.int64)
    dist = np.full(len(D), np.inf)
    s = origin.astype(np.float64) - v0  # (T, 3)
    q = np.cross(s, e1)  # (T, 3)
    tt = np.einsum("tk,tk->t", q, e2)
    for a in range(0, len(D), chunk):
        d = D[a : a + chunk]
        p = np.cross(d[:, None, :], e2[None])  # (R, T, 3)
        det = np.einsum("rtk,tk->rt", p, e1)
        ok = np.abs(det) > 1e-14
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        uu = np.einsum("rtk,tk->rt", p, s) * inv
        vv = (d @ q.T) * inv
        t = tt[None] * inv
        hit = ok & (uu >= 0) & (vv >= 0) & (uu + vv <= 1) & (t > 0)
        t = np.where(hit, t, np.inf)
        j = np.argmin(t, axis=1)
        best = t[np.arange(len(d)), j]
        ids[a : a + chunk] = np.where(np.isfinite(best), j, -1)
        dist[a : a + chunk] = best
    return ids.reshape(shp), dist.reshape(shp)


def silhouette_mask(scene: Scene, width: int, height: int) -> np.ndarray:
    """(H, W) bool, True for pixels to KEEP: pixels whose 3×3 neighbourhood (pixel corners and
    centres) sees one material on one plane and no depth jump. Masks object silhouettes, creases
    between faces and material borders, where pixel area averages vary fastest."""
    offs = [(0.5, 0.5), (0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
    ids, _ = raycast(scene, scene.camera.eye, camera_rays(scene, width, height, offs))
    n = scene.face_normals().astype(np.float64)
    off = np.einsum("tk,tk->t", n, scene.triangles[:, 0].astype(np.float64))
    lo, hi = scene.bounds
    ext = float(np.linalg.norm(hi - lo))
    # a "plane id" per triangle: material, normal up to sign, offset
    sign = np.where((n[:, 0] < -1e-9) | ((np.abs(n[:, 0]) <= 1e-9) & ((n[:, 1] < -1e-9) | ((np.abs(n[:, 1]) <= 1e-9) & (n[:, 2] < 0)))), -1.0, 1.0)
    key = np.column_stack([scene.material_ids, np.round(n * sign[:, None] * 1e3), np.round(off * sign / ext * 1e3)])
    _, plane = np.unique(key, axis=0, return_inverse=True)
    plane = np.asarray(plane).reshape(-1)
    pid = np.where(ids >= 0, plane[np.maximum(ids, 0)], -1)  # (5, H, W)
    same = np.all(pid == pid[0:1], axis=0)
    keep = same & (pid[0] >= 0)
    # dilate the rejected set by one pixel (3×3 neighbourhood; the image border is no silhouette)
    k = np.pad(keep, 1, mode="edge")
    out = np.ones_like(keep)
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            out &= k[dy : dy + height, dx : dx + width]
    return out
