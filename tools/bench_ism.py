"""ISM benchmark: splat, pull, push and shade times (median GPU timestamps per pass) against the
VPL count, the tile size and the points per VPL, and each configuration's error against the
reference's indirect light with visibility (relMSE, energy; silhouettes masked), on the Cornell
box and the light-leak scene's room B. Writes docs/ism_bench.md.

    .venv/bin/python tools/bench_ism.py [--size 96] [--frames 5] [--spp 256]
"""

from __future__ import annotations

import argparse
import datetime
import platform
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from vsgl_wgpu.core.device import get_gpu  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings  # noqa: E402
from vsgl_wgpu.methods.ism.settings import IsmSettings  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth.metrics import energy_ratio, relmse, silhouette_mask  # noqa: E402
from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings  # noqa: E402

PASSES = ("ism_points", "ism_vpls", "ism_splat", "ism_pull_push", "ism_shade", "ism_blur")
BASE = dict(vpls=256, tile=64, points_per_vpl=8192)
SWEEPS = [("vpls", (64, 256, 1024)), ("tile", (16, 32, 64, 128)),
          ("points_per_vpl", (2048, 8192, 32768)), ("interleave", (1, 4)),
          ("pull_levels", (0, 2)), ("bias", (0.01, 0.02, 0.05))]


def run(gpu, scene, size, frames, rsm, **kw):
    r = Renderer(gpu, scene, *size, "ism", RenderSettings(rsm_size=rsm, ism=IsmSettings(**kw)))
    r.frame()
    runs = [r.frame() for _ in range(frames)]
    names = [p.name for p in runs[0].passes]
    ms = {n: float(np.median([f.passes[i].ms for f in runs])) for i, n in enumerate(names)}
    ms["ism_vpls"] = sum(ms.get(n, 0.0) for n in ("ism_cdf_rows", "ism_cdf_total", "ism_vpls"))
    return r, r.images().indirect, ms


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=96)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--rsm", type=int, default=64)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "ism_bench.md")
    a = ap.parse_args()
    gpu = get_gpu()
    cornell = load_scene(ROOT / "scenes" / "cornell_box.json")
    leak = load_scene(ROOT / "scenes" / "light_leak.json")
    size = (a.size, a.size)
    leak_size = (a.size, a.size * 3 // 5)
    ref = ReferenceRenderer(gpu, cornell, *size, ReferenceSettings(spp=a.spp, seed=11)).render()
    lref = ReferenceRenderer(gpu, leak, *leak_size, ReferenceSettings(spp=a.spp, seed=12)).render()
    rows = []
    for key, values in SWEEPS:
        for v in values:
            kw = {**BASE, key: v}
            r, img, ms = run(gpu, cornell, size, a.frames, a.rsm, **kw)
            m = silhouette_mask(r.graph.read_texture("gbuffer.position"),
                                r.graph.read_texture("gbuffer.normal"))
            lr, limg, _ = run(gpu, leak, leak_size, 1, a.rsm, **kw)
            pos = lr.graph.read_texture("gbuffer.position")
            lm = silhouette_mask(pos, lr.graph.read_texture("gbuffer.normal"))
            b = lm & (pos[..., 0] > 0.05)
            rows.append((key, v, ms, relmse(img, ref.indirect, m),
                         float(energy_ratio(img, ref.indirect, m).mean()),
                         float(limg.mean(-1)[b].mean() / lref.indirect.mean(-1)[b].mean())))
            print(key, v, {k: round(ms.get(k, 0), 2) for k in PASSES}, f"relMSE {rows[-1][3]:.2e}",
                  f"E {rows[-1][4]:.3f} leak {rows[-1][5]:.2f}", flush=True)
    lines = [
        "# ISM benchmark", "",
        f"`tools/bench_ism.py --size {a.size} --frames {a.frames} --spp {a.spp} --rsm {a.rsm}`, "
        f"{datetime.date.today()}, {gpu.description}, {platform.machine()}, Python "
        f"{platform.python_version()}.", "",
        f"Cornell box at {a.size}², RSM {a.rsm}²; base configuration {BASE} (defaults otherwise: "
        "4×4 interleave + blur, 2 pull-push levels); one setting varied per row. Times are "
        f"median GPU timestamps over {a.frames} frames in ms (`vpls` = CDF + selection). Error: "
        f"relMSE and energy ratio against the reference's indirect light with visibility "
        f"({a.spp} spp; silhouettes masked). Leak: light_leak.json room B (x > 0.05) mean "
        "indirect / the reference's (RSM full gather: ~15×).", "",
        "| setting | value | points | vpls | splat | pull-push | shade | blur | "
        "relMSE | energy | leak |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, v, ms, err, e, lk in rows:
        t = " | ".join(f"{ms.get(k, 0.0):.2f}" for k in PASSES)
        lines.append(f"| {key} | {v} | {t} | {err:.2e} | {e:.3f} | {lk:.2f} |")
    a.out.write_text("\n".join(lines) + "\n")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
