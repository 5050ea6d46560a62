#!/usr/bin/env python3
"""Indirect visibility on a family of scenes nobody tuned for: leak, error, energy and flicker of
every method on ≥ 50 generated instances (tools/scene_family.py), against the one-bounce
reference with and without y→x visibility; writes docs/visibility.md, docs/visibility.json and
pictures of the worst instances.

    .venv/bin/python tools/visibility.py                     # 50 instances, a local cluster
    .venv/bin/python tools/visibility.py --quick             # 6 instances, small images
    .venv/bin/python tools/visibility.py --scheduler tcp://host:8786   # a real dask cluster

Instances are farmed out through dask.distributed (a LocalCluster of --workers processes by
default), one task per instance: each worker opens its own GPU device, renders the reference and
every method, and returns numbers and small pictures. Results are merged in seed order, so the
output does not depend on which worker finished first.

Per instance and method, at default settings:
- leak: indirect light where the reference's is exactly 0 (truth/metrics.py unlit_mask) as a
  fraction of RSM's there (RSM has no visibility: 1 by definition); only where RSM puts light
  there (instances whose camera sees no such region have none). Exactly 0 at --mask-spp
  samples too (default 1024): a region unlit at 64 spp may hold light too faint for them (a
  sunlit window jamb seen through a door, instance 13: ISM's "leak" there was 0.52, and no
  pixel of it is unlit at 1024 spp, tests/test_visibility.py);
- relMSE and energy (mean ratio) against the reference WITH visibility, silhouettes masked;
- flicker: from a light that stood still for a frame, the light moves in --steps steps of
  1e-3 × the scene's diagonal (1.4 cm in a 14 m atrium), each method rendering as a frame loop
  does, with its temporal average (vsgl_wgpu/frame/temporal.py) at defaults; per step the mean change of the indirect image relative to the reference's mean
  (metrics.flicker_steps), its mean over steps, and the 99th percentile over pixels and steps
  of |ΔI| / mean I_ref. A light a few centimetres from a wall changes the true image by as
  much per step (the direct image's change, which is exact, is the instance's `direct_step`);
- fine flicker: the same for steps of 1e-5 × the diagonal (0.1 mm in 10 m), also relative to
  the method's own mean (`flicker_fine_own`: a method that leaks light into a view the
  reference hardly lights is judged against its own image). Light that moves
  continuously with the light changes 100× less there (RSM's and VSGL's do, on the instances
  checked, and the direct image's change is ~1e-4); what does not shrink with the step is
  flicker: RSM texels that switch surfaces, ISM splats that cover another texel, a cut that
  takes other clusters.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

# label → (method, settings of that method) at defaults
METHODS = {"rsm": ("rsm", {}), "vsgl": ("vsgl", {}), "vsgl+ism": ("vsgl", {"visibility": "ism"}),
           "ism": ("ism", {})}


def _moved(light, offset):
    if hasattr(light, "position"):
        kw = {"position": (light.position + offset).astype(light.position.dtype)}
        if hasattr(light, "target"):
            kw["target"] = (light.target + offset).astype(light.target.dtype)
        return dataclasses.replace(light, **kw)
    d = light.direction + offset  # a directional light turns by about the same angle
    return dataclasses.replace(light, direction=(d / np.linalg.norm(d)).astype(light.direction.dtype))


def leak_region(gpu, scene, ref, mask: np.ndarray, spp: int, mask_spp: int) -> np.ndarray:
    """Where the leak is measured: the pixels of `mask` whose one-bounce light is exactly 0 in
    the reference `ref` (`spp` samples) and, where it has any, in a second one of `mask_spp`
    samples, rendered only then: light too faint for `spp` samples is no region to leak into."""
    from vsgl_wgpu.truth.metrics import unlit_mask
    from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

    unlit = unlit_mask(ref.indirect, ref.indirect_novis, mask)
    if unlit.any() and mask_spp > spp:
        height, width = mask.shape
        dense = ReferenceRenderer(gpu, scene, width, height,
                                  ReferenceSettings(spp=mask_spp, seed=2)).render()
        unlit &= unlit_mask(dense.indirect, dense.indirect_novis, mask)
    return unlit


def evaluate(seed: int, width: int, height: int, spp: int, steps: int, mask_spp: int) -> dict:
    """One instance on this worker: the reference, then every method's metrics and pictures."""
    sys.path.insert(0, str(ROOT / "tools"))
    import scene_family
    from sweep import exposure_for, tonemap

    from vsgl_wgpu.apps import budget
    from vsgl_wgpu.core.device import get_gpu
    from vsgl_wgpu.frame.renderer import Renderer
    from vsgl_wgpu.scene.loader import load_scene
    from vsgl_wgpu.truth.metrics import energy_ratio, flicker_steps, leak, relmse, silhouette_mask
    from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

    t0 = time.perf_counter()
    gpu = get_gpu()
    inst = scene_family.instance(seed)
    with tempfile.TemporaryDirectory() as tmp:
        scene = load_scene(inst.write(Path(tmp) / f"family{seed}.json"))
    ref = ReferenceRenderer(gpu, scene, width, height, ReferenceSettings(spp=spp, seed=1)).render()
    lo, hi = scene.bounds
    way = np.random.default_rng(seed).normal(size=3)  # a fixed direction per instance
    way = float(np.linalg.norm(hi - lo)) * way / np.linalg.norm(way)
    step, fine = (way * 1e-3).astype(np.float32), (way * 1e-5).astype(np.float32)
    lights = list(scene.lights)
    out = {"seed": seed, "features": inst.features, "comment": inst.scene["_comment"], "methods": {}}
    ex = exposure_for(ref.indirect_novis)
    pictures = {"reference": tonemap(ref.indirect, ex), "reference (no visibility)": tonemap(ref.indirect_novis, ex)}
    unlit, rsm_img = None, None
    for label, (method, kw) in METHODS.items():
        r = Renderer(gpu, scene, width, height, method, budget.render_settings(method, kw))
        r.frame()
        first = r.images()
        ind = first.indirect.copy()
        if unlit is None:
            mask = silhouette_mask(r.graph.read_texture(r.gbuffer.position), r.graph.read_texture(r.gbuffer.normal))
            unlit = leak_region(gpu, scene, ref, mask, spp, mask_spp)
            rsm_img = ind
        scale = float(ref.indirect.mean(-1)[mask].mean())
        walks = {}
        for name, d in (("coarse", step), ("fine", fine)):
            # from a light that stood still for a frame, which fills the temporal average, as
            # a light that starts to move in the demo (frame/temporal.py; a still light renders
            # its first frame's image)
            r.set_lights(lights)
            r.frame()
            r.frame()
            frames = [r.images().indirect.copy()]
            direct = [first.direct.copy()] if label == "rsm" else None  # the same for all
            for k in range(1, steps + 1):
                r.set_lights([_moved(light, k * d) for light in lights])
                r.frame()
                img = r.images()
                frames.append(img.indirect.copy())
                if direct is not None:
                    direct.append(img.direct.copy())
            walks[name] = frames
            if direct is not None:
                out[f"direct_step_{name}"] = float(flicker_steps(direct, mask).mean())
        f = flicker_steps(walks["coarse"], mask, scale)
        m = np.asarray(walks["coarse"], np.float64).mean(-1)
        rel = np.abs(np.diff(m, axis=0))[:, mask] / max(scale, 1e-30)
        out["methods"][label] = {
            "leak": leak(ind, rsm_img, unlit) if unlit.any() else float("nan"),
            "relmse": relmse(ind, ref.indirect, mask),
            "energy": float(energy_ratio(ind, ref.indirect, mask).mean()),
            "relmse_novis": relmse(ind, ref.indirect_novis, mask),
            "flicker": float(f.mean()), "flicker_p99": float(np.percentile(rel, 99)),
            "flicker_fine": float(flicker_steps(walks["fine"], mask, scale).mean()),
            "flicker_fine_own": float(flicker_steps(walks["fine"], mask).mean()),
        }
        pictures[label] = tonemap(ind, ex)
    out["unlit_fraction"] = float(unlit.mean())
    out["pictures"] = {k: (np.clip(v, 0, 1) * 255).astype(np.uint8) for k, v in pictures.items()}
    out["seconds"] = time.perf_counter() - t0
    return out


def _fmt(v, f="{:.3g}"):
    return "—" if v is None or (isinstance(v, float) and math.isnan(v)) else f.format(v)


def write_docs(results: list[dict], out: Path, args_line: str, machine: str) -> None:
    import imageio.v3 as iio

    out.parent.mkdir(parents=True, exist_ok=True)
    pics = out.parent / "visibility"
    pics.mkdir(exist_ok=True)
    for old in pics.glob("*.png"):
        old.unlink()
    doc = [{k: v for k, v in r.items() if k != "pictures"} for r in results]
    out.with_suffix(".json").write_text(json.dumps({"machine": machine, "command": args_line,
                                                    "instances": doc}, indent=1))
    L = ["# Indirect visibility on a scene family", "",
         f"Written by `{args_line}` ({machine}). {len(results)} instances of "
         "`tools/scene_family.py` (seeds in order), every method at its defaults; metrics as "
         "defined in `tools/visibility.py`'s docstring. Leak: only instances whose camera sees "
         "a region where the reference's one-bounce light is exactly 0 (at --spp and at "
         "--mask-spp samples) and RSM's is not.", "",
         "## Distributions", "",
         "| method | leak median | leak worst | relMSE median | relMSE worst | energy median | energy range | flicker median | flicker worst | flicker p99 median | fine flicker median | fine flicker worst | fine, own mean: worst |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for label in METHODS:
        col = {k: np.array([r["methods"][label].get(k, np.nan) for r in results], float)
               for k in ("leak", "relmse", "energy", "flicker", "flicker_p99", "flicker_fine",
                         "flicker_fine_own")}
        lk = col["leak"][~np.isnan(col["leak"])]
        L.append(f"| {label} | {_fmt(np.median(lk) if lk.size else None)} | {_fmt(lk.max() if lk.size else None)} "
                 f"({lk.size} inst.) | {_fmt(np.median(col['relmse']))} | {_fmt(col['relmse'].max())} | "
                 f"{np.median(col['energy']):.3f} | {col['energy'].min():.3f}–{col['energy'].max():.3f} | "
                 f"{np.median(col['flicker']):.4f} | {col['flicker'].max():.4f} | {np.median(col['flicker_p99']):.4f} | "
                 f"{np.median(col['flicker_fine']):.6f} | {col['flicker_fine'].max():.4f} | "
                 f"{np.nanmax(col['flicker_fine_own']):.4f} |")
    direct = {k: np.array([r[f"direct_step_{k}"] for r in results]) for k in ("coarse", "fine")}
    L += ["", "Goals (the issue): leak ≤ 0.10 of RSM's on every instance for ISM and VSGL with "
          "visibility; flicker ≤ 0.005 mean for every method.", "",
          "The exact direct image changes per step by a median "
          f"{np.median(direct['coarse']):.4f} (worst {direct['coarse'].max():.4f}) at the flicker's "
          f"steps and {np.median(direct['fine']):.6f} (worst {direct['fine'].max():.6f}) at the fine "
          "flicker's: at the coarse steps the true image moves too wherever a light stands "
          "near a wall, so the coarse column counts true change as flicker; the fine column is "
          "what does not shrink with the step. The last column divides each step's change by "
          "the method's own mean instead of the reference's: where a method without visibility "
          "lights a view the reference hardly lights (its energy ≫ 1), the reference's scale "
          "counts the leaked light's flicker that many times over.", ""]
    for label in ("ism", "vsgl+ism"):
        worst = sorted((r for r in results if not math.isnan(r["methods"][label]["leak"])),
                       key=lambda r: -r["methods"][label]["leak"])[:3]
        L += [f"## Worst three by leak: {label}", "",
              "Each strip: reference, reference without visibility, " + ", ".join(METHODS) + " (one exposure).", ""]
        for r in worst:
            name = f"{label.replace('+', '_')}_leak_{r['seed']}.png"
            strip = np.concatenate(list(r["pictures"].values()), 1)
            iio.imwrite(pics / name, strip)
            m = r["methods"][label]
            L += [f"- seed {r['seed']}: leak {m['leak']:.3f}, relMSE {m['relmse']:.3g}, energy "
                  f"{m['energy']:.3f} — {r['comment']}", "", f"  ![seed {r['seed']}](visibility/{name})", ""]
    L += ["## Per instance", "",
          "| seed | rooms | walls cm | lights | unlit % | " + " | ".join(f"{m} leak / relMSE / energy / flicker / fine" for m in METHODS) + " |",
          "|---|---|---|---|---|" + "---|" * len(METHODS)]
    for r in results:
        f = r["features"]
        cells = [" / ".join([_fmt(m["leak"], "{:.2f}"), _fmt(m["relmse"]), f"{m['energy']:.2f}", f"{m['flicker']:.4f}",
                             f"{m['flicker_fine']:.4f}"])
                 for m in (r["methods"][k] for k in METHODS)]
        L.append(f"| {r['seed']} | {f['rooms']} | {f['wall_cm']} | {'; '.join(f['lights'])} | "
                 f"{100 * r['unlit_fraction']:.1f} | " + " | ".join(cells) + " |")
    out.write_text("\n".join(L) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--instances", type=int, default=50)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--size", default="96x72")
    ap.add_argument("--spp", type=int, default=128, help="reference samples per pixel")
    ap.add_argument("--steps", type=int, default=6, help="light steps for the flicker")
    ap.add_argument("--mask-spp", type=int, default=1024,
                    help="reference samples per pixel that must all find no one-bounce light "
                    "where the leak is measured (rendered only where --spp finds such pixels)")
    ap.add_argument("--quick", action="store_true", help="6 instances at 48×36, 48 spp, 3 steps")
    ap.add_argument("--scheduler", help="address of a dask scheduler (default: a local cluster)")
    ap.add_argument("--workers", type=int, default=2, help="local cluster: worker processes")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "visibility.md")
    a = ap.parse_args(argv)
    if a.quick:
        a.instances, a.size, a.spp, a.steps = 6, "48x36", 48, 3
    w, h = (int(v) for v in a.size.lower().split("x"))
    from dask.distributed import Client, LocalCluster, as_completed

    from sweep import Progress, machine_line

    from vsgl_wgpu.core.device import get_gpu

    if a.scheduler:
        client = Client(a.scheduler)
    else:
        client = Client(LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                                     dashboard_address=None))
    seeds = list(range(a.first_seed, a.first_seed + a.instances))
    futures = [client.submit(evaluate, s, w, h, a.spp, a.steps, a.mask_spp, pure=False)
               for s in seeds]
    prog = Progress(len(seeds))
    results = []
    for fut in as_completed(futures):
        r = fut.result()
        results.append(r)
        prog.step(f"seed {r['seed']} ({r['seconds']:.0f} s)")
    client.close()
    results.sort(key=lambda r: r["seed"])  # deterministic whatever the completion order
    args_line = "tools/visibility.py " + " ".join(argv if argv is not None else sys.argv[1:])
    write_docs(results, a.out, args_line.strip(), machine_line(get_gpu()))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
