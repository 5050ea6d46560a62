#!/usr/bin/env python3
"""Flicker under small light steps, the issue's case: a spot 14 m up in a 20 m atrium
(tools/bench_shadows.py) moves in 1 cm steps, which move the true image by ~1e-4 of its mean;
every method at its defaults, with the temporal average (vsgl_wgpu/frame/temporal.py) and
without it (--temporal-frames 1). Writes docs/flicker.md and docs/flicker.png.

    .venv/bin/python tools/flicker.py              # 160×120, 24 steps
    .venv/bin/python tools/flicker.py --quick      # 64×48, 8 steps

Per method and setting: the light first stands still for a frame, which fills the average (a
light that starts to move in the demo), then takes --steps steps of --step metres along a
fixed horizontal direction. Figures, silhouettes masked, channels averaged:
- flicker: mean over steps of mean |I_{k+1} − I_k| / mean I (truth/metrics.py flicker_steps);
  the goal is ≤ 0.005;
- p99: the 99th percentile over pixels and steps of |I_{k+1} − I_k| / mean I;
- lag: after the last step, mean |I − J| / mean J against the same method's unaveraged image J
  of that light (what the average trails behind; it also holds the flicker it removed);
- direct: the direct image's change per step, for scale: its sharp shadow edges move with the
  light; the true indirect image, which is smooth, moves by ~1e-4 per step (the issue's
  reference).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

from bench_shadows import atrium  # noqa: E402
from sweep import Progress, exposure_for, machine_line, tonemap  # noqa: E402
from visibility import METHODS, _moved  # noqa: E402

from vsgl_wgpu.apps import budget  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer  # noqa: E402
from vsgl_wgpu.frame.temporal import TemporalSettings  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth.metrics import flicker_steps, silhouette_mask  # noqa: E402

DOCS = ROOT / "docs"
WAY = np.array([1.0, 0.0, 0.3]) / np.linalg.norm([1.0, 0.0, 0.3])


def walk(gpu, scene, size, method, kw, temporal: TemporalSettings, steps: int, step: float):
    """(indirect frames, direct frames, silhouette mask) of one walk."""
    settings = dataclasses.replace(budget.render_settings(method, kw), temporal=temporal)
    r = Renderer(gpu, scene, *size, method, settings)
    light = scene.lights[0]
    r.frame()
    r.frame()  # a light that stood still for a frame: a full history (frame/temporal.py)
    img = r.images()
    frames, direct = [img.indirect.copy()], [img.direct.copy()]
    for k in range(1, steps + 1):
        r.set_light(_moved(light, (k * step * WAY).astype(np.float32)))
        r.frame()
        img = r.images()
        frames.append(img.indirect.copy())
        direct.append(img.direct.copy())
    mask = silhouette_mask(r.graph.read_texture(r.gbuffer.position),
                           r.graph.read_texture(r.gbuffer.normal))
    return frames, direct, mask


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", default=None, help="WxH (160x120; quick 64x48)")
    ap.add_argument("--steps", type=int, default=None, help="light steps (24; quick 8)")
    ap.add_argument("--step", type=float, default=0.01, help="metres per step")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=DOCS)
    a = ap.parse_args(argv)
    size = tuple(int(v) for v in (a.size or ("64x48" if a.quick else "160x120")).split("x"))
    steps = a.steps or (8 if a.quick else 24)

    from vsgl_wgpu.core.device import get_gpu

    gpu = get_gpu()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "atrium.json"
        path.write_text(json.dumps(atrium()))
        scene = load_scene(path)
    settings = {"averaged": TemporalSettings(), "single frame": TemporalSettings(frames=1)}
    prog = Progress(len(METHODS) * len(settings))
    rows, pictures, direct_step = [], [], None
    for label, (method, kw) in METHODS.items():
        runs = {}
        for name, temporal in settings.items():
            runs[name] = walk(gpu, scene, size, method, kw, temporal, steps, a.step)
            prog.step(f"{label}, {name}")
        raw_last = runs["single frame"][0][-1]
        for name, (frames, direct, mask) in runs.items():
            m = np.asarray(frames, np.float64).mean(-1)
            mean = float(m[:, mask].mean())
            rel = np.abs(np.diff(m, axis=0))[:, mask] / mean
            last = np.asarray(frames[-1], np.float64).mean(-1)[mask]
            raw = np.asarray(raw_last, np.float64).mean(-1)[mask]
            rows.append({"method": label, "setting": name,
                         "flicker": float(flicker_steps(frames, mask).mean()),
                         "p99": float(np.percentile(rel, 99)),
                         "lag": float(np.abs(last - raw).mean() / raw.mean())})
            if direct_step is None:
                direct_step = float(flicker_steps(direct, mask).mean())
            change = np.abs(np.diff(m, axis=0)).mean(0) / mean
            pictures.append((label, name, frames[-1], change, mask))
    print(f"{'method':10s} {'setting':13s} flicker    p99      lag")
    for r in rows:
        print(f"{r['method']:10s} {r['setting']:13s} {r['flicker']:.4f}  {r['p99']:.4f}  {r['lag']:.4f}")
    a.out.mkdir(parents=True, exist_ok=True)
    write_picture(pictures, a.out / "flicker.png")
    write_markdown(rows, direct_step, size, steps, a, machine_line(gpu), a.out / "flicker.md")
    return 0


def write_picture(pictures, path: Path) -> None:
    """Per method a row: the last frame and the mean change per step (×20 of the image's mean
    is white), single frame then averaged."""
    import imageio.v3 as iio

    by = {}
    for label, name, img, change, mask in pictures:
        by.setdefault(label, {})[name] = (img, change, mask)
    rows = []
    for label, runs in by.items():
        img, _, mask = runs["single frame"]
        ex = exposure_for(img, mask)
        cells = []
        for name in ("single frame", "averaged"):
            img, change, _ = runs[name]
            cells += [tonemap(img, ex), np.repeat(np.clip(change * 20, 0, 1)[..., None], 3, -1)]
        rows.append(np.concatenate(cells, 1))
    out = (np.concatenate(rows, 0) * 255).astype(np.uint8)
    k = max(1, 640 // out.shape[1])
    iio.imwrite(path, np.repeat(np.repeat(out, k, 0), k, 1))


def write_markdown(rows, direct_step, size, steps, a, machine, path: Path) -> None:
    L = ["# Flicker under small light steps", "",
         f"Written by `.venv/bin/python tools/flicker.py{' --quick' if a.quick else ''}` ({machine}). "
         f"The issue's case: a spot 14 m up in a 20 m atrium (`tools/bench_shadows.py`), {steps} "
         f"steps of {a.step * 100:g} cm, {size[0]}×{size[1]}, every method at its defaults with "
         "the temporal average (`vsgl_wgpu/frame/temporal.py`) and without it "
         "(`--temporal-frames 1`); figures as defined in the docstring of `tools/flicker.py`. "
         f"For scale: the direct image, whose sharp shadow edges move with the light, changes by "
         f"{direct_step:.4f} of its mean per step; the true indirect image, which is smooth, by "
         "about 1e-4 (the issue's reference). Goal: flicker ≤ 0.005 for every method.", "",
         "| method | setting | flicker | p99 | lag |", "|---|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['method']} | {r['setting']} | {r['flicker']:.4f} | {r['p99']:.4f} | "
                 f"{r['lag']:.4f} |")
    L += ["", "Each row a method (RSM, VSGL, VSGL with visibility, ISM): its last frame and the mean "
          "change per step (white: 5 % of the image's mean), without the average, then with it.", "",
          "![flicker](flicker.png)", ""]
    path.write_text("\n".join(L))


if __name__ == "__main__":
    raise SystemExit(main())
