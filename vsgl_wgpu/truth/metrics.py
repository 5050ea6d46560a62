"""Error metrics of CONVENTIONS.md (one definition everywhere) and the silhouette mask."""

from __future__ import annotations

import numpy as np

REL_EPS = 1e-2  # ε of relMSE


def relmse(test: np.ndarray, ref: np.ndarray, mask: np.ndarray | None = None) -> float:
    """mean over pixels and channels of (t − r)² / (r² + ε)."""
    t, r = np.asarray(test, np.float64), np.asarray(ref, np.float64)
    e = (t - r) ** 2 / (r * r + REL_EPS)
    return float(e[mask].mean() if mask is not None else e.mean())


def rmse(test: np.ndarray, ref: np.ndarray, mask: np.ndarray | None = None) -> float:
    d2 = (np.asarray(test, np.float64) - np.asarray(ref, np.float64)) ** 2
    return float(np.sqrt(d2[mask].mean() if mask is not None else d2.mean()))


def energy_ratio(test: np.ndarray, ref: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """mean(t) / mean(r) per channel."""
    t, r = np.asarray(test, np.float64), np.asarray(ref, np.float64)
    if mask is not None:
        t, r = t[mask], r[mask]
    return t.reshape(-1, 3).mean(0) / np.maximum(r.reshape(-1, 3).mean(0), 1e-30)


def noise_relmse(var_of_mean: np.ndarray, ref: np.ndarray, mask: np.ndarray | None = None) -> float:
    """The part of relMSE that the reference's own noise explains: E[(r̂ − r)²] = var."""
    e = np.asarray(var_of_mean, np.float64) / (np.asarray(ref, np.float64) ** 2 + REL_EPS)
    return float(e[mask].mean() if mask is not None else e.mean())


def silhouette_mask(position: np.ndarray, normal: np.ndarray, rel: float = 0.02) -> np.ndarray:
    """True where a pixel and its 8 neighbours show one surface (same normal, on the pixel's
    tangent plane within `rel` × its distance scale) — where pixel-centre shading (raster)
    and pixel-area averages (reference) can agree. position, normal: (H, W, 4) G-buffer."""
    p = position[..., :3].astype(np.float64)
    n = normal[..., :3].astype(np.float64)
    covered = position[..., 3] > 0
    h, w = covered.shape
    scale = rel * np.linalg.norm(p, axis=-1).max()
    ok = covered.copy()
    pad_p = np.pad(p, ((1, 1), (1, 1), (0, 0)), mode="edge")
    pad_n = np.pad(n, ((1, 1), (1, 1), (0, 0)), mode="edge")
    pad_c = np.pad(covered, 1, mode="edge")
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            q = pad_p[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
            nq = pad_n[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
            cq = pad_c[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
            same = cq & (np.sum(n * nq, -1) > 0.99) & (np.abs(np.sum(n * (q - p), -1)) < scale)
            ok &= same
    return ok


def flip_map(test: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Per-pixel NVIDIA ꟻLIP error (H, W) in [0, 1], HDR mode (`flip-evaluator` on PyPI), of
    linear radiance images; negative values are clipped to 0 (FLIP's HDR input domain)."""
    import flip_evaluator as flip

    r = np.ascontiguousarray(np.clip(np.asarray(ref, np.float32), 0, None))
    t = np.ascontiguousarray(np.clip(np.asarray(test, np.float32), 0, None))
    if not np.any(r > 0) and not np.any(t > 0):
        return np.zeros(r.shape[:2], np.float32)
    err, _, _ = flip.evaluate(r, t, "HDR", applyMagma=False)
    return np.asarray(err, np.float32).reshape(r.shape[:2])


def mean_flip(test: np.ndarray, ref: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Mean HDR-ꟻLIP over the (unmasked) pixels: CONVENTIONS.md's fourth metric."""
    e = flip_map(test, ref)
    return float(e[mask].mean() if mask is not None else e.mean())


def unlit_mask(ref_indirect: np.ndarray, ref_indirect_novis: np.ndarray,
               mask: np.ndarray | None = None, radius: int = 2) -> np.ndarray:
    """Where one-bounce light is exactly 0 — every reference sample of every pixel within
    `radius` (a (2r+1)² window), so that a dimly lit region whose few samples happened to miss
    some pixels (light through a small opening, sampled as scattered dots) is left out — but
    would not be without y→x visibility: where any light a method puts is a leak."""
    z = ref_indirect.max(-1) == 0
    h, w = z.shape
    p = np.pad(z, radius, constant_values=True)
    out = z.copy()
    for dy in range(2 * radius + 1):
        for dx in range(2 * radius + 1):
            out &= p[dy:dy + h, dx:dx + w]
    out &= ref_indirect_novis.max(-1) > 0
    return out if mask is None else out & mask


def leak(test: np.ndarray, rsm: np.ndarray, unlit: np.ndarray) -> float:
    """Indirect light a method puts where the reference's is 0, as a fraction of what RSM (no
    visibility) puts there; NaN where RSM puts none (nothing to leak)."""
    base = float(np.asarray(rsm, np.float64)[unlit].sum())
    return float(np.asarray(test, np.float64)[unlit].sum()) / base if base > 0 else float("nan")


def flicker_steps(frames: list[np.ndarray], mask: np.ndarray, scale: float | None = None) -> np.ndarray:
    """Per small light step k → k+1: mean |I_{k+1} − I_k| over the mask over `scale` (the
    reference's mean, so that a method that lights a view it should not, or hardly lights it,
    is not judged relative to its own mean; default the mean of I_k), channels averaged. The
    true image moves by ~1e-4 per step, so nearly all of it is flicker."""
    m = np.asarray(frames, np.float64).mean(-1)[:, mask]
    s = m[:-1].mean(-1) if scale is None else np.full(len(m) - 1, scale)
    return np.abs(np.diff(m, axis=0)).mean(-1) / np.maximum(s, 1e-30)


def contact_band(position: np.ndarray, normal: np.ndarray, eye: np.ndarray, fov_y_deg: float,
                 k: int = 4, crease_cos: float = 0.7071, gap: float = 3.0) -> np.ndarray:
    """True within k pixels (Chebyshev) of a contact or corner, on pixels whose 3×3 shows one
    surface (silhouette_mask): where two surfaces meet at a crease (neighbouring normals turn
    by more than acos(crease_cos), 45°) without a depth jump (the two points lie within `gap`
    pixel footprints |p − eye|·2·tan(fov_y/2)/H of each other, where a silhouette's lie far
    apart). The crease pixels themselves mix both surfaces in the reference's pixel-area
    average, hence the silhouette mask. position, normal: (H, W, 4) G-buffer."""
    p = position[..., :3].astype(np.float64)
    n = normal[..., :3].astype(np.float64)
    covered = position[..., 3] > 0
    h = covered.shape[0]
    foot = np.linalg.norm(p - np.asarray(eye, np.float64), axis=-1) * 2 * np.tan(
        np.radians(fov_y_deg) / 2) / h
    crease = np.zeros_like(covered)
    for axis in (0, 1):
        a = [slice(None)] * 2
        b = [slice(None)] * 2
        a[axis], b[axis] = slice(0, -1), slice(1, None)
        a, b = tuple(a), tuple(b)
        turn = np.sum(n[a] * n[b], -1) < crease_cos
        near = np.linalg.norm(p[a] - p[b], axis=-1) < gap * np.maximum(foot[a], foot[b])
        c = turn & near & covered[a] & covered[b]
        crease[a] |= c
        crease[b] |= c
    band = np.zeros_like(crease)
    pad = np.pad(crease, k)
    for dy in range(-k, k + 1):
        for dx in range(-k, k + 1):
            band |= pad[k + dy : k + dy + h, k + dx : k + dx + crease.shape[1]]
    return band & silhouette_mask(position, normal)


CONTACT_HEIGHTS = (0.0, 0.005, 0.01, 0.02, 0.04, 0.08)  # metres: the bands of light_by_height


def light_by_height(test: np.ndarray, ref: np.ndarray, position: np.ndarray, normal: np.ndarray,
                    mask: np.ndarray, edges=CONTACT_HEIGHTS) -> np.ndarray:
    """Mean of `test` over mean of `ref` on the upright faces (|n_y| < 0.1) of `mask`, in bands
    of height above the lowest covered point (the floor): how light falls off toward a contact
    (a block's base, a wall's foot), where the reference's irradiance from an even floor stays
    the same all the way down. NaN for an empty band. position, normal: (H, W, 4) G-buffer."""
    covered = position[..., 3] > 0
    h = position[..., 1] - position[..., 1][covered].min()
    upright = mask & covered & (np.abs(normal[..., 1]) < 0.1)
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = upright & (h >= lo) & (h < hi)
        out.append(float(test[band].mean() / ref[band].mean()) if band.any() else float("nan"))
    return np.asarray(out)


def ripple(test: np.ndarray, normal: np.ndarray, covered: np.ndarray, half: int = 4) -> float:
    """RMS of the image's luminance over its mean in the (2·half + 1)² window around each pixel,
    on the pixels whose whole window shows one plane's normal (flat faces away from creases and
    silhouettes): the lattice, blotches and streaks a viewer sees on a surface that should be
    smooth. The light's own curvature over the window adds to it (VSGL without an interleave is
    the floor to compare with). normal: (H, W, ≥3) G-buffer normals; covered: (H, W) bool."""
    lum = np.asarray(test, np.float64).mean(-1)
    n = np.asarray(normal, np.float64)[..., :3]
    h, w = lum.shape
    k = 2 * half + 1
    flat = covered.copy()
    flat[:half] = flat[h - half:] = False
    flat[:, :half] = flat[:, w - half:] = False
    pn, pc, pl = np.pad(n, ((half, half), (half, half), (0, 0))), np.pad(covered, half), np.pad(lum, half)
    total = np.zeros_like(lum)
    for dy in range(k):
        for dx in range(k):
            flat &= pc[dy:dy + h, dx:dx + w] & (np.sum(pn[dy:dy + h, dx:dx + w] * n, -1) > 0.999)
            total += pl[dy:dy + h, dx:dx + w]
    mean = total / (k * k)
    r = lum[flat] / np.maximum(mean[flat], 1e-30) - 1.0
    return float(np.sqrt(np.mean(r * r))) if r.size else float("nan")


def foot_profile(test: np.ndarray, ref: np.ndarray, position: np.ndarray, normal: np.ndarray,
                 rows=(1, 2, 3), smooth: int = 15) -> tuple[np.ndarray, np.ndarray]:
    """The light along the foot of upright faces, row by row up from a floor crease: in every
    column whose lowest upright-face pixel (|n_y| < 0.1) stands on a floor pixel (n_y > 0.9),
    the pixel k rows up, for k in `rows` (k = 0 mixes both surfaces in the reference's
    pixel-area average). Per k: the mean of test over the reference smoothed along the crease
    (a box of `smooth` columns, which averages the reference's noise away), and the RMS of test
    over its own smoothed profile less 1: the dots and dashes a viewer sees along a base, which
    the reference, smooth there, does not have. Runs of adjacent columns shorter than `smooth`
    and each run's ends are left out. A close-up (a few pixels per millimetre) resolves them."""
    t = np.asarray(test, np.float64).mean(-1)
    r = np.asarray(ref, np.float64).mean(-1)
    covered = position[..., 3] > 0
    face = covered & (np.abs(normal[..., 1]) < 0.1)
    floor = covered & (normal[..., 1] > 0.9)
    h, w = t.shape
    base = np.full(w, -1)
    for x in range(w):
        ys = np.nonzero(face[:, x])[0]
        if ys.size and ys[-1] + 1 < h and floor[ys[-1] + 1, x] and ys[-1] >= max(rows):
            base[x] = ys[-1]
    box = np.ones(smooth) / smooth
    means, ripples = [], []
    for k in rows:
        ratio, wiggle = [], []
        cols = np.nonzero(base >= 0)[0]
        for run in np.split(cols, np.nonzero(np.diff(cols) > 1)[0] + 1):
            if run.size < 2 * smooth:
                continue
            ys = base[run] - k
            pt, pr = t[ys, run], r[ys, run]
            keep = slice(smooth // 2, -(smooth // 2))
            st = np.convolve(pt, box, mode="same")[keep]
            sr = np.convolve(pr, box, mode="same")[keep]
            ratio.append(pt[keep] / np.maximum(sr, 1e-30))
            wiggle.append(pt[keep] / np.maximum(st, 1e-30) - 1.0)
        if not ratio:
            means.append(np.nan)
            ripples.append(np.nan)
            continue
        means.append(float(np.concatenate(ratio).mean()))
        ripples.append(float(np.sqrt(np.mean(np.concatenate(wiggle) ** 2))))
    return np.asarray(means), np.asarray(ripples)
