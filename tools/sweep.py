#!/usr/bin/env python3
"""Speed against accuracy: every scene × method × setting, timed and compared with the
one-bounce reference; path tracing (the project's reference and Mitsuba 3) timed to equal error.

    .venv/bin/python tools/sweep.py            # full: docs/sweep/ (≈ 15–25 min on 2 idle cores)
    .venv/bin/python tools/sweep.py --quick    # development: small images, few settings, ~2 min
    .venv/bin/python tools/sweep.py --scenes light_leak,glossy --methods rsm,vsgl

Per configuration: GPU time per pass and per frame (median of --frames frames after --warmup;
the host clock where the adapter has no timestamps) and, on the indirect and the total image
with silhouettes masked, relMSE (ε = 1e-2), RMSE, energy ratio and mean HDR-ꟻLIP against the
reference; relMSE also against the reference without y → x visibility, which splits a method's
error into its missing visibility and its own approximation. "relMSE corr." subtracts the
reference's own noise (mean var/(r² + ε)).

Equal-error speedup: per renderer, the per-sample variance σ² (the cached reference's variance of
the mean × spp, a Mitsuba pilot's batches) gives the spp a path tracer needs for a method's error
e, N = mean(σ²/(r² + ε))/e (at least 1), and its time N × (seconds per spp, timed in this run).
Speedup = that time / the method's frame time.

Writes docs/sweep/<scene>.json (read by `render --budget-ms/--budget-error`, see
vsgl_wgpu/apps/budget.py), docs/sweep/README.md (tables), docs/sweep/<scene>_pareto.png (time vs error,
log-log, one curve per method, the Pareto front over all methods marked) and
docs/sweep/<scene>_equal_time.png (each method's best configuration within one frame time beside
the reference, with error maps). Reference images are cached in out/sweep_cache/ keyed by the
scene, size, spp and the reference's source, so reruns only redo the fast part.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import gc
import hashlib
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp/xdg")
os.makedirs(os.environ["XDG_RUNTIME_DIR"], exist_ok=True)

from vsgl_wgpu.apps import budget  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings  # noqa: E402
from vsgl_wgpu.methods.registry import METHODS, REGISTRY  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth.metrics import (  # noqa: E402
    REL_EPS,
    energy_ratio,
    flip_map,
    noise_relmse,
    relmse,
    rmse,
    silhouette_mask,
)

OUT = ROOT / "docs" / "sweep"
CACHE = ROOT / "out" / "sweep_cache"
DEFAULT_SCENES = ("cornell_box", "glossy", "light_leak", "vpl_corner", "glossy_receiver", "thin_geometry")

def configs_for(method: str, quick: bool) -> list[dict]:
    """The sweep's configurations of `method` (its registry entry), filtered to the fields that
    exist now."""
    top = {f.name for f in dataclasses.fields(RenderSettings)}
    field = budget.method_settings_field(method)
    own = {f.name for f in dataclasses.fields(type(getattr(RenderSettings(), field)))} if field else set()
    out, seen = [], set()
    m = REGISTRY[method]
    for c in (m.sweep_quick if quick else m.sweep):
        c = {k: v for k, v in c.items() if k in top or k in own}
        key = json.dumps(c, sort_keys=True)
        if key not in seen:
            seen.add(key)
            out.append(c)
    return out


# VSGL with ISM visibility is its own curve and column: its own time-error trade, not VSGL's
CURVE_COLOURS = {"vsgl+ism": "#9467bd"}


def curve(row: dict) -> str:
    """The curve a swept row belongs to: its method, or vsgl+ism."""
    if row["method"] == "vsgl" and row["config"].get("visibility") == "ism":
        return "vsgl+ism"
    return row["method"]


def curve_colour(name: str):
    return CURVE_COLOURS.get(name) or (REGISTRY[name].colour if name in REGISTRY else None)


def label(method: str, config: dict) -> str:
    short = {"rsm_size": "R", "samples": "s", "low_factor": "k", "count": "n"}
    parts = [method]
    for k, v in config.items():
        parts.append(f"{short[k]}{v}" if k in short else f"{k}={v}")
    return " ".join(parts)


# ----------------------------------------------------------------------------- environment


def machine_line(gpu) -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{platform.node() or 'host'} · {cpu} × {os.cpu_count()} · adapter: {gpu.description}"
            f" · load {os.getloadavg()[0]:.1f} · {datetime.date.today().isoformat()}")


class Progress:
    """A one-line progress bar on stderr (no dependency)."""

    def __init__(self, total: int, width: int = 30):
        self.total, self.done, self.width, self.t0 = max(total, 1), 0, width, time.perf_counter()

    def step(self, what: str, n: int = 1) -> None:
        self.done = min(self.done + n, self.total)
        f = self.done / self.total
        bar = "█" * int(f * self.width) + "·" * (self.width - int(f * self.width))
        el = time.perf_counter() - self.t0
        eta = el / f - el if f > 0 else 0
        sys.stderr.write(f"\r[{bar}] {self.done}/{self.total} {el:5.0f}s (eta {eta:4.0f}s) {what[:48]:<48}")
        sys.stderr.flush()
        if self.done == self.total:
            sys.stderr.write("\n")

    def note(self, text: str) -> None:
        sys.stderr.write("\r" + " " * 118 + "\r" + text + "\n")


def sources_hash() -> str:
    h = hashlib.sha1()
    for p in ("vsgl_wgpu/truth/reference.py", "wgsl/truth/reference.wgsl", "vsgl_wgpu/truth/bvh.py", "wgsl/common/bvh.wgsl"):
        f = ROOT / p
        if f.is_file():
            h.update(f.read_bytes())
    return h.hexdigest()[:12]


# ----------------------------------------------------------------------------- reference


def reference(gpu, scene, scene_path, w, h, spp, seed=1):
    """The high-spp reference (cached) and a timing pilot rendered in this run."""
    from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

    key = f"{Path(scene_path).stem}_{budget.scene_hash(scene, scene_path)}_{w}x{h}_{spp}_{seed}_{sources_hash()}"
    CACHE.mkdir(parents=True, exist_ok=True)
    path = CACHE / f"{key}.npz"
    if path.is_file():
        z = np.load(path)
        ref = {k: z[k] for k in z.files}
        ref["cached"] = True
    else:
        r = ReferenceRenderer(gpu, scene, w, h, ReferenceSettings(spp=spp, seed=seed)).render()
        ref = {"direct": r.direct, "indirect": r.indirect, "indirect_novis": r.indirect_novis,
               "total": r.total, "var_indirect": r.variance["indirect"],
               "var_total": r.variance["total"], "spp": np.array(r.spp),
               "seconds": np.array(r.seconds)}
        np.savez_compressed(path, **ref)
        ref["cached"] = False
    return ref


def time_reference(gpu, scene, w, h, spp):
    """Seconds per spp of the reference at this size, timed now (after a warm-up)."""
    from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

    rr = ReferenceRenderer(gpu, scene, w, h, ReferenceSettings(spp=spp, seed=77))
    ReferenceRenderer(gpu, scene, w, h, ReferenceSettings(spp=1, seed=78)).render()
    r = rr.render()
    return r.seconds / r.spp


def time_mitsuba(scene, w, h, spp, ref, mask):
    """Mitsuba 3 pilot at this size: seconds per spp and per-sample variance factors."""
    from vsgl_wgpu.truth import mitsuba_export as mx

    variant = mx.choose_variant(None)
    mx.render_mitsuba(scene, w, h, 4, seed=99, variant=variant)  # JIT / scene build warm-up
    m = mx.render_mitsuba(scene, w, h, spp, seed=5, variant=variant)
    out = {"variant": m.variant, "spp": int(m.spp), "seconds": float(m.seconds),
           "s_per_spp": float(m.seconds) / m.spp}
    for part in ("indirect", "total"):
        sig2 = np.asarray(m.variance[part], np.float64) * m.spp
        out[f"k_{part}"] = float(np.mean((sig2 / (ref[part].astype(np.float64) ** 2 + REL_EPS))[mask]))
        out[f"relmse_{part}_vs_ref"] = relmse(getattr(m, part), ref[part], mask)
    return out


# ----------------------------------------------------------------------------- one configuration


def measure(gpu, scene, w, h, method, config, frames, warmup):
    r = Renderer(gpu, scene, w, h, method, budget.render_settings(method, config))
    for _ in range(warmup):
        r.frame()
    runs = [r.frame() for _ in range(frames)]
    names = [p.name for p in runs[0].passes]
    passes = {n: float(np.median([f.passes[i].ms for f in runs])) for i, n in enumerate(names)}
    gpu_ms = (float(np.median([f.gpu_ms for f in runs])) if runs[0].gpu_ms is not None
              else float(np.median([f.host_ms for f in runs])))
    host_ms = float(np.median([f.host_ms for f in runs]))
    img = r.images()
    pos, nor = r.graph.read_texture("gbuffer.position"), r.graph.read_texture("gbuffer.normal")
    del r
    gc.collect()
    return passes, gpu_ms, host_ms, img.indirect.copy(), img.total.copy(), (pos, nor)


def errors(test, ref, var, mask):
    fm = flip_map(test, ref)
    e = relmse(test, ref, mask)
    noise = noise_relmse(var, ref, mask)
    return {"relmse": e, "relmse_corrected": max(e - noise, 0.0), "rmse": rmse(test, ref, mask),
            "energy": [float(x) for x in energy_ratio(test, ref, mask)],
            "flip": float(fm[mask].mean())}, fm


def pareto(points):
    """Indices of the points (time, error) not dominated by another (lower-left is better)."""
    idx = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in idx:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


# ----------------------------------------------------------------------------- figures


def tonemap(x, exposure):
    c = np.clip(np.asarray(x, np.float64) * exposure, 0, 1)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)


def exposure_for(img, mask=None):
    v = img[mask] if mask is not None else img
    hi = float(np.percentile(v, 99.0)) if v.size else 1.0
    return 1.0 / hi if hi > 0 else 1.0


def chart(doc, path, machine):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    rows = doc["rows"]
    panels = [("indirect", "relmse_corrected", "indirect relMSE (noise-corrected)"),
              ("total", "relmse_corrected", "total relMSE (noise-corrected)"),
              ("indirect", "flip", "indirect mean FLIP (HDR)")]
    fig, axes = plt.subplots(1, 3, figsize=(16, 5.4))
    for ax, (part, key, title) in zip(axes, panels):
        pts = [(r["gpu_ms"], max(r[part][key], 1e-7)) for r in rows]
        for m in dict.fromkeys(curve(r) for r in rows):
            ii = [i for i, r in enumerate(rows) if curve(r) == m]
            xs = [pts[i] for i in ii]
            own = [ii[j] for j in pareto(xs)]
            c = curve_colour(m)
            ax.scatter([pts[i][0] for i in ii], [pts[i][1] for i in ii], s=22, color=c, alpha=0.55,
                       label=f"{m} ({len(ii)})")
            ax.plot([pts[i][0] for i in own], [pts[i][1] for i in own], "-", color=c, lw=1.5)
        front = pareto(pts)
        fx = [pts[i][0] for i in front]
        fy = [pts[i][1] for i in front]
        ax.step(fx, fy, where="post", color="k", lw=1, ls="--", zorder=1)
        ax.scatter(fx, fy, s=90, facecolors="none", edgecolors="k", lw=1.4, zorder=3,
                   label="Pareto front (all methods)")
        for i in front:
            ax.annotate(rows[i]["label"].replace(" R256", ""), pts[i], fontsize=6.5,
                        xytext=(4, 3), textcoords="offset points")
        if key != "flip":
            floor = doc["reference"][f"noise_{part}"]
            ax.axhline(floor, color="0.5", lw=0.8, ls=":")
            ax.text(ax.get_xlim()[0] if False else min(p[0] for p in pts), floor,
                    " reference noise (subtracted)", fontsize=7, color="0.4", va="bottom")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_major_locator(matplotlib.ticker.LogLocator(base=10, subs=(1, 2, 5)))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("GPU time per frame [ms]" + ("" if doc["timestamps"] else " (host clock)"))
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", alpha=0.25)
    axes[0].legend(fontsize=8, loc="best")
    w, h = doc["size"]
    fig.suptitle(f"{doc['scene']} {w}×{h}: time against error ({doc['mode']} sweep; reference "
                 f"{doc['reference']['spp']} spp)", fontsize=12)
    fig.text(0.5, 0.01, machine, ha="center", fontsize=8, color="0.3")
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def equal_time_sheet(doc, images, ref, mask, path, machine):
    """Per method its most accurate configuration within T = the largest of the methods'
    cheapest times (so every method has one), beside the reference; error maps below."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = doc["rows"]
    gi = [m for m in dict.fromkeys(curve(r) for r in rows) if m != "direct"]
    if not gi:
        return None
    T = max(min(r["gpu_ms"] for r in rows if curve(r) == m) for m in gi)
    T = max(T, float(np.median([r["gpu_ms"] for r in rows if curve(r) in gi])))
    pick = {}
    for m in gi:
        cand = [i for i, r in enumerate(rows) if curve(r) == m and r["gpu_ms"] <= T * 1.0001]
        pick[m] = min(cand, key=lambda i: rows[i]["indirect"]["relmse"])
    cols = ["reference", "no-vis"] + gi
    nrow = 5
    aspect = ref["indirect"].shape[0] / ref["indirect"].shape[1]
    fig, axes = plt.subplots(nrow, len(cols), figsize=(2.9 * len(cols), 2.9 * nrow * aspect + 1.4),
                             squeeze=False, layout="constrained")
    e_tot = exposure_for(ref["total"], mask)
    e_ind = exposure_for(ref["indirect"], mask)
    r_ind, r_nv = ref["indirect"].mean(-1), ref["indirect_novis"].mean(-1)

    def signed(ax, x, r):
        return ax.imshow(np.where(mask, (x - r) / (r + 0.1), np.nan), cmap="RdBu_r", vmin=-1, vmax=1)

    im_flip = im_d = None
    for c, name in enumerate(cols):
        if name == "reference":
            tot, ind = ref["total"], ref["indirect"]
            title = f"reference, {doc['reference']['spp']} spp"
        elif name == "no-vis":
            ind = ref["indirect_novis"]
            tot = ref["total"] - ref["indirect"] + ind
            title = "reference without y→x visibility\n(what RSM/VSGL approximate)"
        else:
            i = pick[name]
            ind, tot = images[i]
            r = rows[i]
            title = (f"{r['label']}\n{r['gpu_ms']:.1f} ms · relMSE {r['indirect']['relmse']:.2g}"
                     f" · FLIP {r['indirect']['flip']:.3f}")
        axes[0, c].imshow(tonemap(tot, e_tot))
        axes[1, c].imshow(tonemap(ind, e_ind))
        if name != "reference":
            im_flip = axes[2, c].imshow(np.where(mask, flip_map(ind, ref["indirect"]), np.nan),
                                        cmap="magma", vmin=0, vmax=1)
            im_d = signed(axes[3, c], ind.mean(-1), r_ind)
            if name != "no-vis":
                signed(axes[4, c], ind.mean(-1), r_nv)
        axes[0, c].set_title(title, fontsize=7.5)
        for rr in range(nrow):
            ax = axes[rr, c]
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_facecolor((0.35, 0.35, 0.35))
            if not ax.images:
                ax.axis("off")
    for rr, text in enumerate(("total", "indirect (ref. exposure)", "FLIP vs reference (indirect)",
                               "(t − r)/(r + 0.1) vs reference", "(t − r)/(r + 0.1) vs no-vis")):
        axes[rr, 0 if rr < 2 else 1 if rr < 4 else 2].set_ylabel(text, fontsize=7.5)
        axes[rr, 0].axis("on") if rr < 2 else None
    axes[2, 0].text(0.5, 0.5, "grey: masked silhouettes\nred: brighter than r\nblue: darker",
                    ha="center", va="center", fontsize=8, transform=axes[2, 0].transAxes)
    if im_flip is not None:
        fig.colorbar(im_flip, ax=axes[2, :].tolist(), shrink=0.8, pad=0.01)
        fig.colorbar(im_d, ax=axes[3:, :].ravel().tolist(), shrink=0.6, pad=0.01)
    w, h = doc["size"]
    fig.suptitle(f"{doc['scene']} {w}×{h}: each method's most accurate configuration within "
                 f"{T:.1f} ms", fontsize=11)
    fig.text(0.5, 0.005, machine, ha="center", fontsize=7, color="0.3")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return T, {m: rows[i]["label"] for m, i in pick.items()}


# ----------------------------------------------------------------------------- markdown


def fmt(v, f="{:.3g}"):
    return "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f.format(v)


def markdown(docs, args_line):
    L = ["# Speed against accuracy", "",
         f"Written by `{args_line}`. Method, definitions and caveats: the docstring of "
         "`tools/sweep.py`; the JSON beside this file is what the budget "
         "chooser reads (`render --budget-ms T` / `--budget-error E`, `vsgl_wgpu/apps/budget.py`). Temporal stability: [temporal.md](temporal.md) "
         "(`tools/temporal.py`). Failure cases (`scenes/vpl_corner.json`, `glossy_receiver.json`, "
         "`thin_geometry.json`, `light_leak.json`; bounds in `tests/test_failure_cases.py`) are "
         "swept like the other scenes: their equal-time sheets are their pictures.", "",
         "Scenes: " + ", ".join(f"[{d['scene']}](#{d['scene'].replace('_', '_')}-{d['size'][0]}{d['size'][1]}-{d['mode']})"
                                for d in docs), ""]
    for doc in docs:
        w, h = doc["size"]
        ref, mi = doc["reference"], doc.get("mitsuba")
        L += [f"## {doc['scene']} ({w}×{h}, {doc['mode']})", "",
              f"- machine: {doc['machine']}",
              f"- times: {'GPU timestamps' if doc['timestamps'] else 'host clock'}, median of "
              f"{doc['frames']} frames after {doc['warmup']} warm-up",
              f"- reference: {ref['spp']} spp (noise relMSE indirect {ref['noise_indirect']:.2g}, "
              f"total {ref['noise_total']:.2g}); timed in this run at {ref['s_per_spp'] * 1e3:.3g} ms/spp "
              f"(k_indirect = mean σ²/(r²+ε) = {ref['k_indirect']:.3g})",
              ]
        if mi:
            L.append(f"- Mitsuba 3 `{mi['variant']}`: pilot {mi['spp']} spp, {mi['s_per_spp'] * 1e3:.3g} "
                     f"ms/spp (k_indirect {mi['k_indirect']:.3g}); its pilot's indirect relMSE vs the "
                     f"reference {mi['relmse_indirect_vs_ref']:.3g} (≈ its own noise k/spp = "
                     f"{mi['k_indirect'] / mi['spp']:.3g} if they agree)")
        else:
            L.append("- Mitsuba 3: not measured in this run")
        L += [f"- silhouette mask keeps {doc['mask_fraction']:.1%} of the pixels", "",
              f"![{doc['scene']} Pareto]({doc['scene']}_pareto.png)", "",
              f"![{doc['scene']} equal time]({doc['scene']}_equal_time.png)", "",
              "| configuration | GPU ms | ind. relMSE | corr. | vs no-vis | RMSE | energy | FLIP | "
              "tot. relMSE | tot. FLIP | ×ref | ×Mitsuba | front |",
              "|---|" + "---|" * 12]
        for r in sorted(doc["rows"], key=lambda r: (r["method"], r["gpu_ms"])):
            ind, tot = r["indirect"], r["total"]
            L.append(
                f"| {r['label']} | {r['gpu_ms']:.2f} | {ind['relmse']:.3g} | {ind['relmse_corrected']:.3g} | "
                f"{r['relmse_novis']:.3g} | {ind['rmse']:.3g} | {np.mean(ind['energy']):.3f} | "
                f"{ind['flip']:.3f} | {tot['relmse']:.3g} | {tot['flip']:.3f} | "
                f"{fmt(r.get('speedup_reference'), '{:.3g}')} | {fmt(r.get('speedup_mitsuba'), '{:.3g}')} | "
                f"{'●' if r['pareto_indirect'] else ''} |")
        L += ["", "Per-pass GPU ms (median):", "",
              "| configuration | " + " | ".join(doc["pass_names"]) + " |",
              "|---|" + "---|" * len(doc["pass_names"])]
        for r in sorted(doc["rows"], key=lambda r: (r["method"], r["gpu_ms"])):
            L.append(f"| {r['label']} | " + " | ".join(fmt(r["passes"].get(p), "{:.2f}")
                                                     for p in doc["pass_names"]) + " |")
        L.append("")
    L += ["## Equal-error speedup against path tracing (summary)", "",
          "Per scene and method: its most accurate configuration, and its configuration with the "
          "largest speedup at its own error over the reference (path tracing timed in the same run, "
          "the reference and Mitsuba 3). Speedup = path-tracing time to the configuration's "
          "noise-corrected indirect relMSE / its GPU frame time; (1 spp) marks errors that one "
          "path-traced sample per pixel already reaches.", "",
          "| scene | method | most accurate | ms | relMSE | ×ref | ×Mitsuba | largest speedup | ms | "
          "relMSE | ×ref | ×Mitsuba |", "|---|---|" + "---|" * 10]

    def cells(b):
        one = " (1 spp)" if b.get("pt_spp_reference", 2) <= 1 else ""
        return (f"{b['label']} | {b['gpu_ms']:.1f} | {b['indirect']['relmse_corrected']:.3g} | "
                f"{fmt(b.get('speedup_reference'))}{one} | {fmt(b.get('speedup_mitsuba'))}")

    for doc in docs:
        for m in dict.fromkeys(curve(r) for r in doc["rows"]):
            if m == "direct":
                continue
            rows = [r for r in doc["rows"] if curve(r) == m]
            acc = min(rows, key=lambda r: (r["indirect"]["relmse_corrected"], r["gpu_ms"]))
            fast = max(rows, key=lambda r: r.get("speedup_reference") or 0)
            L.append(f"| {doc['scene']} | {m} | {cells(acc)} | {cells(fast)} |")
    L.append("")
    return "\n".join(L)


# ----------------------------------------------------------------------------- main


def sweep_scene(gpu, name, a, prog, machine):
    path = ROOT / "scenes" / f"{name}.json" if not name.endswith(".json") else Path(name)
    scene = load_scene(path)
    w = max(16, int(round(scene.width * a.scale)))
    h = max(16, int(round(scene.height * a.scale)))
    methods = [m for m in (a.methods or METHODS) if m in METHODS]
    confs = [(m, c) for m in methods for c in configs_for(m, a.quick)]
    prog.step(f"{name}: reference {a.ref_spp} spp", 0)
    ref = reference(gpu, scene, path, w, h, a.ref_spp)
    prog.step(f"{name}: reference {'cached' if ref['cached'] else 'rendered'}")
    images, rows, mask = [], [], None
    for m, c in confs:
        try:
            passes, gms, hms, ind, tot, gb = measure(gpu, scene, w, h, m, c, a.frames, a.warmup)
        except Exception as exc:  # noqa: BLE001 — a method that fails is reported, not fatal
            prog.note(f"{name}: {label(m, c)} failed: {type(exc).__name__}: {exc}")
            prog.step(f"{name}: {label(m, c)} failed")
            continue
        if mask is None:
            mask = silhouette_mask(*gb)
            m3 = mask
        ei, fi = errors(ind, ref["indirect"], ref["var_indirect"], m3)
        et, _ = errors(tot, ref["total"], ref["var_total"], m3)
        rows.append({"method": m, "config": c, "label": label(m, c), "gpu_ms": gms, "host_ms": hms,
                     "passes": passes, "indirect": ei, "total": et,
                     "relmse_novis": relmse(ind, ref["indirect_novis"], m3)})
        images.append((ind, tot))
        prog.step(f"{name}: {label(m, c)} {gms:.1f} ms")
    # path tracing timed in this run
    spp = int(ref["spp"])
    refinfo = {"spp": spp, "cached": bool(ref["cached"]),
               "noise_indirect": noise_relmse(ref["var_indirect"], ref["indirect"], mask),
               "noise_total": noise_relmse(ref["var_total"], ref["total"], mask)}
    for part in ("indirect", "total"):
        refinfo[f"k_{part}"] = refinfo[f"noise_{part}"] * spp  # mean σ²/(r²+ε), per sample
    refinfo["s_per_spp"] = time_reference(gpu, scene, w, h, a.pilot_spp)
    prog.step(f"{name}: reference timed")
    mi = None
    if not a.no_mitsuba:
        try:
            mi = time_mitsuba(scene, w, h, a.mitsuba_spp, ref, mask)
        except Exception as exc:  # noqa: BLE001 — Mitsuba is optional
            prog.note(f"{name}: Mitsuba unavailable ({type(exc).__name__}: {exc})")
    prog.step(f"{name}: Mitsuba timed")
    for r in rows:
        e = max(r["indirect"]["relmse_corrected"], 1e-12)
        n = max(1.0, refinfo["k_indirect"] / e)
        r["pt_spp_reference"] = n
        r["speedup_reference"] = n * refinfo["s_per_spp"] * 1e3 / r["gpu_ms"]
        if mi:
            nm = max(1.0, mi["k_indirect"] / e)
            r["pt_spp_mitsuba"] = nm
            r["speedup_mitsuba"] = nm * mi["s_per_spp"] * 1e3 / r["gpu_ms"]
    for part in ("indirect", "total"):
        front = set(pareto([(r["gpu_ms"], r[part]["relmse_corrected"]) for r in rows]))
        for i, r in enumerate(rows):
            r[f"pareto_{part}"] = i in front
    pass_names = list(dict.fromkeys(p for r in rows for p in r["passes"]))
    doc = {"scene": path.stem, "scene_file": str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path),
           "scene_hash": budget.scene_hash(scene, path), "size": [w, h],
           "adapter": gpu.description, "timestamps": gpu.has_timestamps, "machine": machine,
           "load_average": os.getloadavg()[0], "date": datetime.datetime.now().isoformat(timespec="seconds"),
           "mode": "quick" if a.quick else "full", "frames": a.frames, "warmup": a.warmup,
           "mask_fraction": float(mask.mean()), "reference": refinfo, "mitsuba": mi,
           "pass_names": pass_names, "rows": rows}
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / f"{path.stem}.json").write_text(json.dumps(doc, indent=1))
    chart(doc, a.out / f"{path.stem}_pareto.png", machine)
    sheet = equal_time_sheet(doc, images, ref, mask, a.out / f"{path.stem}_equal_time.png", machine)
    if sheet:
        doc["equal_time"] = {"ms": sheet[0], "picks": sheet[1]}
        (a.out / f"{path.stem}.json").write_text(json.dumps(doc, indent=1))
    prog.step(f"{name}: charts written")
    return doc


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="small images, few settings, short timings")
    ap.add_argument("--scenes", default=",".join(DEFAULT_SCENES), help="comma-separated scene names or JSON paths")
    ap.add_argument("--methods", default=None, help=f"comma-separated subset of {','.join(METHODS)}")
    ap.add_argument("--scale", type=float, default=None, help="image size × the scene's render size (0.5; quick 0.25)")
    ap.add_argument("--frames", type=int, default=None, help="timed frames per configuration (15; quick 4)")
    ap.add_argument("--warmup", type=int, default=None, help="warm-up frames (3; quick 1)")
    ap.add_argument("--ref-spp", type=int, default=None, help="reference spp (2048; quick 256)")
    ap.add_argument("--pilot-spp", type=int, default=None, help="reference timing pilot spp (64; quick 16)")
    ap.add_argument("--mitsuba-spp", type=int, default=None, help="Mitsuba pilot spp (256; quick 64)")
    ap.add_argument("--no-mitsuba", action="store_true")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--markdown-only", action="store_true",
                    help="rewrite README.md and the Pareto charts from the JSON in --out (no rendering)")
    a = ap.parse_args(argv)
    if a.markdown_only:
        docs = [json.loads(p.read_text()) for p in sorted(a.out.glob("*.json"))
                if not p.name.startswith("temporal_")]
        order = {s: i for i, s in enumerate(DEFAULT_SCENES)}
        docs.sort(key=lambda d: order.get(d["scene"], len(order)))
        for d in docs:
            chart(d, a.out / f"{d['scene']}_pareto.png", d["machine"])
        cmd = docs[0].get("command", ".venv/bin/python tools/sweep.py") if docs else ""
        (a.out / "README.md").write_text(markdown(docs, cmd))
        return 0
    q = a.quick
    a.scale = a.scale or (0.25 if q else 0.5)
    a.frames = a.frames or (4 if q else 15)
    a.warmup = a.warmup or (1 if q else 3)
    a.ref_spp = a.ref_spp or (256 if q else 2048)
    a.pilot_spp = a.pilot_spp or (16 if q else 64)
    a.mitsuba_spp = a.mitsuba_spp or (64 if q else 256)
    a.methods = a.methods.split(",") if a.methods else None
    scenes = [s for s in a.scenes.split(",") if s]

    from vsgl_wgpu.core.device import get_gpu

    gpu = get_gpu()
    machine = machine_line(gpu)
    methods = [m for m in (a.methods or METHODS) if m in METHODS]
    total = sum(4 + sum(len(configs_for(m, q)) for m in methods) for _ in scenes)
    prog = Progress(total)
    docs = [sweep_scene(gpu, s, a, prog, machine) for s in scenes]
    argv_line = " ".join([".venv/bin/python tools/sweep.py", *(argv if argv is not None else sys.argv[1:])])
    for d in docs:
        d["command"] = argv_line
        (a.out / f"{d['scene']}.json").write_text(json.dumps(d, indent=1))
    text = markdown(docs, argv_line)
    (a.out / "README.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
