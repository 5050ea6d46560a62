#!/usr/bin/env python3
"""Temporal stability: the spot moves along a path over N frames; per method, how much its
frame-to-frame change departs from the reference's.

    .venv/bin/python tools/temporal.py                 # cornell_box, 24 frames
    .venv/bin/python tools/temporal.py --quick         # 8 frames, small images
    .venv/bin/python tools/temporal.py --scene glossy --frames 32

Flicker of a method M against the reference R over frames t (indirect image, silhouettes
masked, channels averaged):

    F = mean_t mean_px |(M_{t+1} − M_t) − (R_{t+1} − R_t)|  /  mean_t mean_px R_t

0 means the method changes exactly as the light-driven change of the ground truth (its bias may
still be large, but it does not shimmer); temporal noise, popping VPLs or clusters and
interleave patterns that move with the light all add to it. The reference renders every frame
with the same seed (common random numbers), so most of its Monte Carlo noise cancels in R_{t+1}
− R_t; the noise that remains is estimated as the same figure for the reference at a second
seed against the first, over √2 (the "reference floor"); methods near it are indistinguishable from
stable. The light's position moves along a horizontal circle of --radius × the scene's size
around its position in the scene, its target fixed.

Writes docs/sweep/temporal_<scene>.json, temporal_<scene>.png (flicker per frame and the means)
and temporal_<scene>.gif (the worst configuration beside the reference and |ΔM − ΔR|).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sweep import OUT, ROOT, Progress, label, machine_line, tonemap  # noqa: E402

from vsgl_wgpu.apps import budget  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer  # noqa: E402
from vsgl_wgpu.methods.registry import REGISTRY  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth.metrics import silhouette_mask  # noqa: E402


def light_path(light, n, radius):
    p0 = np.asarray(light.position, np.float64)
    out = []
    for t in range(n):
        a = 2 * math.pi * t / n
        p = p0 + radius * np.array([math.cos(a) - 1.0, 0.0, math.sin(a)])
        out.append(dataclasses.replace(light, position=p.astype(light.position.dtype)))
    return out


def flicker(frames, ref, mask):
    """Per transition t → t+1: mean |ΔM − ΔR| over the mask, over the mean of R."""
    m = np.asarray(frames, np.float64).mean(-1)
    r = np.asarray(ref, np.float64).mean(-1)
    dm, dr = np.diff(m, axis=0), np.diff(r, axis=0)
    scale = r[:, mask].mean()
    return np.abs(dm - dr)[:, mask].mean(-1) / scale


def write_markdown(out: Path) -> None:
    """docs/sweep/temporal.md from every temporal_<scene>.json there."""
    L = ["# Temporal stability", "",
         "Written by `.venv/bin/python tools/temporal.py [--scene NAME]`; the figure F and the "
         "reference floor are defined in the docstring of `tools/temporal.py`.", ""]
    for p in sorted(out.glob("temporal_*.json")):
        d = json.loads(p.read_text())
        w, h = d["size"]
        L += [f"## {d['scene']} ({w}×{h}, {d['frames']} frames, reference {d['reference_spp']} spp "
              "per frame)", "", f"- machine: {d['machine']}",
              f"- reference floor (its own residual noise): {d['reference_floor']:.4f}", "",
              f"![flicker](temporal_{d['scene']}.png)", "",
              f"![worst case: reference | method | 4 × abs(ΔM − ΔR)](temporal_{d['scene']}.gif)", "",
              "| configuration | flicker F | F − floor |", "|---|---|---|"]
        for r in sorted(d["results"], key=lambda r: r["flicker"]):
            L.append(f"| {r['label']} | {r['flicker']:.4f} | {r['flicker'] - d['reference_floor']:+.4f} |")
        L.append("")
    (out / "temporal.md").write_text("\n".join(L))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default="cornell_box")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--frames", type=int, default=None, help="frames (24; quick 8)")
    ap.add_argument("--scale", type=float, default=None, help="× the scene's render size (0.25; quick 0.1875)")
    ap.add_argument("--spp", type=int, default=None, help="reference spp per frame (768; quick 64)")
    ap.add_argument("--radius", type=float, default=0.08, help="light path radius × the scene's size")
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    q = a.quick
    n = a.frames or (8 if q else 24)
    a.scale = a.scale or (0.1875 if q else 0.25)
    spp = a.spp or (64 if q else 768)

    from vsgl_wgpu.core.device import get_gpu
    from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

    gpu = get_gpu()
    machine = machine_line(gpu)
    path = ROOT / "scenes" / f"{a.scene}.json" if not a.scene.endswith(".json") else Path(a.scene)
    scene = load_scene(path)
    w, h = max(16, round(scene.width * a.scale)), max(16, round(scene.height * a.scale))
    lo, hi = scene.bounds
    lights = light_path(scene.light, n, a.radius * float(np.linalg.norm(hi - lo)))
    confs = [(m.name, dict(c)) for m in REGISTRY.values() for c in m.temporal]
    prog = Progress(n + 1 + len(confs))

    ref, ref2 = [], None
    for t, light in enumerate(lights):
        scene.light = light
        ref.append(ReferenceRenderer(gpu, scene, w, h, ReferenceSettings(spp=spp, seed=3)).render().indirect)
        if t == 1:  # the noise floor: transition 0 → 1 at another seed
            ref2 = [ReferenceRenderer(gpu, scene, w, h, ReferenceSettings(spp=spp, seed=11)).render().indirect
                    for scene.light in (lights[0], lights[1])]
            scene.light = light
        prog.step(f"reference frame {t + 1}/{n}")
    scene.light = lights[0]

    results, mask = [], None
    for m, c in confs:
        try:
            r = Renderer(gpu, scene, w, h, m, budget.render_settings(m, c))
            frames = []
            for light in lights:
                r.set_light(light)
                r.frame()
                frames.append(r.images().indirect.copy())
            if mask is None:
                mask = silhouette_mask(r.graph.read_texture("gbuffer.position"),
                                       r.graph.read_texture("gbuffer.normal"))
            del r
        except Exception as exc:  # noqa: BLE001 — a failing method is reported, not fatal
            prog.note(f"{label(m, c)} failed: {type(exc).__name__}: {exc}")
            prog.step(f"{label(m, c)} failed")
            continue
        results.append({"method": m, "config": c, "label": label(m, c), "frames": frames})
        prog.step(label(m, c))
    if mask is None:
        raise SystemExit("no method rendered")
    for res in results:
        res["per_frame"] = flicker(res["frames"], ref, mask)
        res["flicker"] = float(res["per_frame"].mean())
    # floor: the reference's own residual noise in a transition (seed 11 against seed 3)
    # (two independent noises: /√2 for the one the methods' figures contain)
    floor = float(flicker(ref2, ref[:2], mask).mean()) / math.sqrt(2) if ref2 else float("nan")
    prog.step("done")

    a.out.mkdir(parents=True, exist_ok=True)
    stem = path.stem
    doc = {"scene": stem, "size": [w, h], "frames": n, "reference_spp": spp, "radius": a.radius,
           "adapter": gpu.description, "machine": machine, "reference_floor": floor,
           "results": [{"method": r["method"], "config": r["config"], "label": r["label"],
                        "flicker": r["flicker"], "per_frame": [float(x) for x in r["per_frame"]]}
                       for r in results]}
    (a.out / f"temporal_{stem}.json").write_text(json.dumps(doc, indent=1))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 4.6), gridspec_kw={"width_ratios": [2, 1]})
    for i, res in enumerate(results):
        col = REGISTRY[res["method"]].colour
        ls = "-" if res["config"] == {"rsm_size": 256} else "--"
        ax.plot(np.arange(1, n), res["per_frame"], ls, color=col, label=f"{res['label']}: {res['flicker']:.4f}")
    ax.axhline(floor, color="0.4", ls=":", label=f"reference floor (2 seeds): {floor:.4f}")
    ax.set_xlabel("transition t → t+1")
    ax.set_ylabel("mean |ΔM − ΔR| / mean R  (indirect)")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=8)
    names = [r["label"] for r in results]
    bx.barh(names, [r["flicker"] for r in results], color=[REGISTRY[r["method"]].colour for r in results])
    bx.axvline(floor, color="0.4", ls=":")

    bx.set_xlabel("flicker F (mean over the path)")
    bx.tick_params(axis="y", labelsize=8)
    fig.suptitle(f"{stem} {w}×{h}: temporal stability, spot on a circle of {a.radius:g} × the scene "
                 f"size, {n} frames, reference {spp} spp/frame (same seed)", fontsize=11)
    fig.text(0.5, 0.01, machine, ha="center", fontsize=8, color="0.3")
    fig.tight_layout(rect=(0, 0.04, 1, 0.94))
    fig.savefig(a.out / f"temporal_{stem}.png", dpi=110)
    plt.close(fig)

    # GIF: the worst configuration beside the reference, and |ΔM − ΔR| (×4 at the same exposure)
    import imageio.v3 as iio

    worst = max(results, key=lambda r: r["flicker"])
    e = 1.0 / max(float(np.percentile(np.asarray(ref)[:, mask], 99)), 1e-6)
    gif = []
    k = max(1, 192 // h)
    for t in range(n):
        dm = worst["frames"][t] - worst["frames"][t - 1] if t else np.zeros_like(ref[0])
        dr = ref[t] - ref[t - 1] if t else np.zeros_like(ref[0])
        row = np.concatenate([tonemap(ref[t], e), tonemap(worst["frames"][t], e),
                              tonemap(4 * np.abs(dm - dr), e)], 1)
        gif.append((np.clip(row, 0, 1) * 255).astype(np.uint8).repeat(k, 0).repeat(k, 1))
    iio.imwrite(a.out / f"temporal_{stem}.gif", np.stack(gif), duration=120, loop=0)
    write_markdown(a.out)
    print(f"{stem} {w}x{h}, {n} frames, reference {spp} spp (floor {floor:.4f}):")
    for res in sorted(results, key=lambda r: r["flicker"]):
        print(f"  {res['label']:<32} F = {res['flicker']:.4f}")
    print(f"worst: {worst['label']} → {a.out / f'temporal_{stem}.gif'} "
          "(reference | method | 4 × |ΔM − ΔR|)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
