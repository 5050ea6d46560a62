#!/usr/bin/env python3
"""Render a scene with the project's GPU reference and with Mitsuba 3, and compare.

    python tools/mitsuba_crosscheck.py scenes/cornell_box.json --size 64x64 --spp 256
    python tools/mitsuba_crosscheck.py scenes/cornell_box.json --time-to-error

Prints, for direct and one-bounce indirect, per channel: the image means, the energy ratio
(reference / Mitsuba), relMSE (CONVENTIONS.md, ε = 1e-2, Mitsuba as r), the relMSE that the two
renders' noise alone would give (their variances of the mean over r² + ε: agreement means the
measured figure is about this), and z-score statistics. Silhouette pixels are masked. Writes
side-by-side PNGs [reference | Mitsuba | 4×|difference|] and docs/mitsuba_crosscheck.md.

--time-to-error measures, for both renderers in the same run, the time to reach relMSE 1e-3 on
the Cornell box indirect image at 256² (see the method in the written document).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth import mitsuba_export as mx  # noqa: E402

EPS = 1e-2
TARGET = 1e-3


# ----------------------------------------------------------------------------- metrics


def relmse(t, r, mask):
    return float(np.mean(((t - r) ** 2 / (r**2 + EPS))[mask]))


def noise_relmse(var_t, var_r, r, mask):
    """Expected relMSE of t vs r from their noise alone (unbiased renders)."""
    return float(np.mean(((var_t + var_r) / (r**2 + EPS))[mask]))


def pooled(var):
    p = np.pad(var, ((1, 1), (1, 1), (0, 0)), mode="edge")
    h, w = var.shape[:2]
    return sum(p[dy : dy + h, dx : dx + w] for dy in range(3) for dx in range(3)) / 9.0


def compare(a, va, b, vb, mask):
    """Per-channel comparison of a (reference) with b (Mitsuba)."""
    n = int(mask.sum())
    m3 = mask[..., None]
    mean_a = (a * m3).sum((0, 1)) / n
    mean_b = (b * m3).sum((0, 1)) / n
    sig = np.sqrt(((va + vb) * m3).sum((0, 1))) / n
    var = pooled(va) + pooled(vb)
    # variances at float32 rounding (constant radiance, e.g. a Lambertian plane in the sun) are
    # no noise: a z-score against them only measures rounding
    tiny = 1e-6 * max(float(np.abs(b).max()), 1e-30)
    live = m3 & (var > tiny * tiny)
    z = np.where(live, (a - b) / np.sqrt(np.where(live, var, 1)), 0)
    out = {
        "mean_ref": mean_a,
        "mean_mi": mean_b,
        "ratio": mean_a / np.maximum(mean_b, 1e-30),
        "mean_z": (mean_a - mean_b) / np.maximum(sig, 1e-30),
        "relmse": np.array([relmse(a[..., c], b[..., c], mask) for c in range(3)]),
        "noise_relmse": np.array([noise_relmse(va[..., c], vb[..., c], b[..., c], mask) for c in range(3)]),
        "frac_z4": np.array([float(np.mean(np.abs(z[..., c][live[..., c]]) > 4)) if live[..., c].any() else 0.0
                             for c in range(3)]),
    }
    return out


# ----------------------------------------------------------------------------- images


def tonemap(x, exposure):
    c = np.clip(x * exposure, 0, 1)
    s = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)
    return np.round(s * 255).astype(np.uint8)


def side_by_side(path, a, b, scale_to=256):
    import imageio.v3 as iio

    hi = float(np.percentile(np.concatenate([a.ravel(), b.ravel()]), 99.5)) or 1.0
    e = 1.0 / hi
    row = np.concatenate([tonemap(a, e), tonemap(b, e), tonemap(4 * np.abs(a - b), e)], 1)
    k = max(1, scale_to // a.shape[0])
    iio.imwrite(path, row.repeat(k, 0).repeat(k, 1))


# ----------------------------------------------------------------------------- renderers


class Reference:
    def __init__(self):
        os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp/xdg")
        os.makedirs(os.environ["XDG_RUNTIME_DIR"], exist_ok=True)
        from vsgl_wgpu.core.device import get_gpu
        from vsgl_wgpu.truth import reference as ref_mod

        self.mod = ref_mod
        self.gpu = get_gpu()

    def render(self, scene, w, h, spp, seed=0):
        t0 = time.perf_counter()
        r = self.mod.ReferenceRenderer(self.gpu, scene, w, h, self.mod.ReferenceSettings(spp=spp, seed=seed)).render()
        wall = time.perf_counter() - t0
        return {
            "direct": np.asarray(r.direct, np.float32),
            "indirect": np.asarray(r.indirect, np.float32),
            "var": {k: np.asarray(r.variance[k], np.float32) for k in ("direct", "indirect")},
            "seconds": float(getattr(r, "seconds", wall)),
            "wall": wall,
            "spp": spp,
        }


def mitsuba(scene, w, h, spp, seed=0, variant=None):
    t0 = time.perf_counter()
    r = mx.render_mitsuba(scene, w, h, spp, seed=seed, variant=variant)
    return {
        "direct": r.direct,
        "indirect": r.indirect,
        "var": r.variance,
        "seconds": r.seconds,
        "wall": time.perf_counter() - t0,
        "spp": r.spp,
        "variant": r.variant,
        "sps": r.samples_per_second,
    }


# ----------------------------------------------------------------------------- time to error


def time_to_error(ref, scene, variant, log, budget, size=256):
    """Per renderer: pilot render → per-sample variance σ² → spp N* = mean(σ²/(r²+ε))/1e-3 for
    relMSE 1e-3 → render N* spp, time it, and measure its relMSE against the other renderer's
    N*-spp image, minus the other image's own noise term."""
    W = H = size
    mask = mx.silhouette_mask(scene, W, H)
    rows = {}
    pilots = {}
    renderers = {"mitsuba": lambda spp, seed: mitsuba(scene, W, H, spp, seed, variant)}
    if ref is not None:
        renderers["reference"] = lambda spp, seed: ref.render(scene, W, H, spp, seed)
    for name, fn in renderers.items():
        fn(4, 99)  # warm-up: kernel/shader compilation, BVH upload
        pilots[name] = fn(64, 7)
        log(f"  {name}: pilot 64 spp in {pilots[name]['seconds']:.2f} s")
    # denominator image: the pilots combined (r only sets the relative weights; ε dominates dark pixels)
    r_img = np.mean([p["indirect"] for p in pilots.values()], axis=0)
    finals = {}
    for name, fn in renderers.items():
        p = pilots[name]
        sig2 = p["var"]["indirect"] * p["spp"]
        k = float(np.mean((sig2 / (r_img**2 + EPS))[np.broadcast_to(mask[..., None], sig2.shape)]))
        n_star = max(1, math.ceil(k / TARGET))
        sec_per_spp = p["seconds"] / p["spp"]
        predicted = n_star * sec_per_spp
        row = {"n_star": n_star, "predicted_s": predicted, "pilot_s_per_spp": sec_per_spp, "k": k}
        if predicted <= budget:
            f = fn(n_star, 1234)
            finals[name] = f
            row["measured_s"] = f["seconds"]
            row["spp_done"] = f["spp"]
            log(f"  {name}: {f['spp']} spp in {f['seconds']:.2f} s")
        else:
            log(f"  {name}: predicted {predicted:.1f} s over the budget {budget:.0f} s: not rendered")
        rows[name] = row
    names = list(finals)
    for name in names:
        others = [o for o in names if o != name]
        m3 = np.broadcast_to(mask[..., None], r_img.shape)
        f = finals[name]
        # self-predicted relMSE of the final render (its own variance)
        rows[name]["predicted_relmse"] = float(np.mean((f["var"]["indirect"] / (r_img**2 + EPS))[m3]))
        if others:
            o = finals[others[0]]
            meas = float(np.mean(((f["indirect"] - o["indirect"]) ** 2 / (o["indirect"] ** 2 + EPS))[m3]))
            other_noise = float(np.mean((o["var"]["indirect"] / (o["indirect"] ** 2 + EPS))[m3]))
            rows[name]["measured_relmse_vs_other"] = meas - other_noise
    return rows


# ----------------------------------------------------------------------------- main


def fmt3(v, f="{:.4g}"):
    return " ".join(f.format(float(x)) for x in v)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--size", default="64x64", help="WxH (default 64x64)")
    ap.add_argument("--spp", type=int, default=256, help="reference spp (default 256)")
    ap.add_argument("--mitsuba-spp", type=int, default=None, help="Mitsuba spp (default: 4 × --spp)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--variant", default=None, help="Mitsuba variant (default: llvm_ad_rgb if usable, else scalar_rgb)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "mitsuba_crosscheck"), help="PNG folder")
    ap.add_argument("--doc", default=str(ROOT / "docs" / "mitsuba_crosscheck.md"))
    ap.add_argument("--mitsuba-only", action="store_true", help="skip the reference (export smoke test)")
    ap.add_argument("--time-to-error", action="store_true",
                    help="also time both renderers to relMSE 1e-3 on the Cornell box indirect at 256²")
    ap.add_argument("--tte-budget", type=float, default=300.0, help="max seconds per renderer for --time-to-error")
    a = ap.parse_args(argv)
    try:
        W, H = (int(x) for x in a.size.lower().split("x"))
    except ValueError:
        ap.error(f"--size must be WxH, got {a.size!r}")
    scene = load_scene(a.scene)
    mspp = a.mitsuba_spp or 4 * a.spp
    lines: list[str] = []

    def log(s=""):
        print(s)
        lines.append(s)

    ref = None
    if not a.mitsuba_only:
        try:
            ref = Reference()
        except Exception as exc:  # noqa: BLE001
            print(f"reference unavailable ({type(exc).__name__}: {exc}); Mitsuba only", file=sys.stderr)
    variant = mx.choose_variant(a.variant)
    mask = mx.silhouette_mask(scene, W, H)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = Path(a.scene).stem

    m = mitsuba(scene, W, H, mspp, a.seed + 1, variant)
    r = ref.render(scene, W, H, a.spp, a.seed) if ref else None
    log(f"scene {a.scene}, {W}x{H}, silhouette mask keeps {mask.mean():.1%} of pixels")
    log(f"Mitsuba {m['variant']}: {m['spp']} spp in {m['seconds']:.2f} s "
        f"({m['sps'] / 1e6:.2f} M depth-3 paths/s; depth 2 and 3 rendered per batch)")
    table = []
    pngs = []
    if r is not None:
        log(f"reference: {a.spp} spp in {r['seconds']:.2f} s")
        hdr = "| part | channel | mean ref | mean Mitsuba | ratio | mean z | relMSE | noise-only relMSE | frac abs(z)>4 |"
        table += [hdr, "|" + "---|" * 9]
        for part in ("direct", "indirect"):
            c = compare(r[part], r["var"][part], m[part], m["var"][part], mask)
            for ch, name in enumerate("RGB"):
                table.append(f"| {part} | {name} | {c['mean_ref'][ch]:.5g} | {c['mean_mi'][ch]:.5g} | {c['ratio'][ch]:.4f} "
                             f"| {c['mean_z'][ch]:+.2f} | {c['relmse'][ch]:.3g} | {c['noise_relmse'][ch]:.3g} "
                             f"| {c['frac_z4'][ch]:.4f} |")
            png = out / f"{stem}_{part}.png"
            side_by_side(png, r[part], m[part])
            pngs.append(png)
    else:
        for part in ("direct", "indirect"):
            png = out / f"{stem}_{part}_mitsuba.png"
            side_by_side(png, m[part], m[part])
            pngs.append(png)
            table.append(f"| {part} | Mitsuba mean {fmt3(m[part][mask].mean(0))} |")
    for t in table:
        log(t)

    tte = None
    if a.time_to_error:
        log("time to relMSE 1e-3, Cornell box indirect, 256²:")
        log(f"  load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores "
            "(timings are only comparable on an otherwise idle machine)")
        cb = load_scene(ROOT / "scenes" / "cornell_box.json")
        tte = time_to_error(ref, cb, variant, log, a.tte_budget)
        log(f"  load average after: {os.getloadavg()[0]:.2f}")
        for name, row in tte.items():
            log(f"  {name}: " + ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()))

    write_doc(Path(a.doc), a, W, H, m, r, mask, table, pngs, tte, lines)
    print(f"wrote {a.doc} and {', '.join(str(p) for p in pngs)}")
    return 0


def write_doc(path, a, W, H, m, r, mask, table, pngs, tte, lines):
    import platform

    path.parent.mkdir(parents=True, exist_ok=True)
    rel = lambda p: os.path.relpath(p, path.parent)  # noqa: E731
    doc = [
        "# Cross-check against Mitsuba 3",
        "",
        f"Written by `python tools/mitsuba_crosscheck.py {a.scene} --size {W}x{H} --spp {a.spp}"
        + (" --time-to-error" if a.time_to_error else "") + "`"
        + f" on {platform.machine()} with {os.cpu_count()} CPU cores.",
        "",
        "## How the scene is exported",
        "`vsgl_wgpu/truth/mitsuba_export.py` builds a Mitsuba scene dict from the loaded scene (its docstring",
        "lists each convention and the Mitsuba source it was checked against): `path` integrator with",
        "`max_depth` 2 (direct) and 3 (direct + one bounce), `hide_emitters`; one emitter per light:",
        "`spot` with `intensity`, `cutoff_angle`, `beam_width` (Mitsuba's falloff is linear in the",
        "angle, as in CONVENTIONS.md), `point` with `intensity`, `directional` with `irradiance` and",
        "`direction`; `twosided(diffuse)`; `twosided(roughconductor)` with `ggx`, `alpha` = α,",
        "`sample_visible`, η = 0 + 1i (conductor Fresnel exactly 1) and `specular_reflectance` = albedo;",
        "`blendbsdf` for `diffuse_weight`; `perspective` sensor with `fov_axis` y and `look_at`",
        "(the image is not mirrored: checked against the CONVENTIONS pinhole); `hdrfilm` with a `box`",
        "filter; meshes without vertex normals (face normals).",
        "",
        "Mitsuba's indirect image is max-depth 3 minus max-depth 2 rendered with the same seed: both",
        "draw the same random numbers up to the first vertex, so the difference is the one-bounce",
        "contribution sample by sample (llvm: one wavefront, a random stream per sample; scalar_rgb:",
        "one sample per pixel per call, since there a pixel's samples share a stream). Variances of",
        "the mean come from 16 independent seed batches; z-scores pool them over 3×3 pixels.",
        "",
        f"## Agreement ({W}×{H})",
        f"Mitsuba `{m['variant']}`: {m['spp']} spp, {m['seconds']:.2f} s, "
        f"{m['sps'] / 1e6:.2f} M depth-3 paths/s (the depth-2 render of each batch costs extra).",
    ]
    if r is not None:
        doc.append(f"Reference: {a.spp} spp, {r['seconds']:.2f} s.")
    doc += [
        f"Silhouette pixels masked (kept {mask.mean():.1%}): a pixel is kept when its centre and",
        "four corners see one material on one plane, dilated by one pixel.",
        "",
        "relMSE uses Mitsuba as r (ε = 1e-2). \"noise-only relMSE\" is what two unbiased renders",
        "with these variances would give; a measured relMSE near it means no detectable bias.",
        "",
        *table,
        "",
    ]
    for p in pngs:
        doc.append(f"![{p.stem}]({rel(p)})  ")
    doc.append("")
    doc.append("Images: reference | Mitsuba | 4 × |difference|, same exposure.")
    doc.append("")
    if tte is not None:
        doc += [
            "## Time to relMSE 1e-3 (Cornell box, indirect, 256²)",
            "Measured in one run on the same machine. Method, per renderer: a 64-spp pilot gives the",
            "per-pixel per-sample variance σ² (variance of the mean × spp); with r the pilots' mean",
            "indirect image, relMSE(N) = mean(σ²/(r² + ε))/N, so N* = mean(σ²/(r² + ε))/1e-3 spp.",
            "Then N* spp are rendered and timed (after a warm-up render that compiles kernels). The",
            "check: that render's relMSE against the other renderer's N*-spp image, minus the other",
            "image's own noise term mean(var/(r² + ε)), should be ≈ 1e-3. Mitsuba's time includes",
            "both the depth-2 and depth-3 renders that its indirect image needs.",
            "",
            "| renderer | N* (spp) | predicted s | measured s | predicted relMSE | relMSE vs other, noise-corrected |",
            "|---|---|---|---|---|---|",
        ]
        for name, row in tte.items():
            g = lambda k, f="{:.3g}": f.format(row[k]) if k in row else "—"  # noqa: E731
            doc.append(f"| {name} | {row['n_star']} | {g('predicted_s')} | {g('measured_s')} | "
                       f"{g('predicted_relmse')} | {g('measured_relmse_vs_other')} |")
        doc.append("")
    doc += ["## Log", "```", *lines, "```", ""]
    path.write_text("\n".join(doc))


if __name__ == "__main__":
    sys.exit(main())
