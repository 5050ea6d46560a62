"""Throughput of the GPU reference on the Cornell box: rays/s, seconds per spp, time to relMSE.

    python tools/bench_reference.py [--spp 32] [--sizes 128 256] [--no-target] [--out docs/reference_bench.md]

Each size is rendered once to compile the pipeline, then timed. Besides wall time the table gives
process CPU time (lavapipe's worker threads belong to this process), which stays meaningful when
other jobs share the cores. "to relMSE 1e-3" renders until the estimated relMSE of the indirect
image (ReferenceResult.rel_error², see vsgl_wgpu/truth/reference.py) reaches 1e-3.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from vsgl_wgpu.core.device import get_gpu  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings  # noqa: E402

TARGET_REL_MSE = 1e-3


def bench(gpu, scene, size: int, spp: int, spp_per_pass: int, target: bool) -> dict:
    settings = ReferenceSettings(spp=spp, spp_per_pass=spp_per_pass)
    ref = ReferenceRenderer(gpu, scene, size, size, settings)
    ref.render()  # compile + warm caches
    cpu0 = time.process_time()
    res = ref.render()
    cpu = time.process_time() - cpu0
    row = {
        "size": size,
        "spp": res.spp,
        "seconds": res.seconds,
        "cpu_seconds": cpu,
        "rays": res.rays,
        "rays_per_s": res.rays / res.seconds,
        "rays_per_cpu_s": res.rays / cpu,
        "rays_per_sample": res.rays / (size * size * res.spp),
        "s_per_spp": res.seconds / res.spp,
        "rel_mse": res.rel_error**2,
        # variance ∝ 1/spp: the spp at which rel_error² falls to the target
        "spp_to_target_est": res.spp * res.rel_error**2 / TARGET_REL_MSE,
    }
    if target:
        t_settings = ReferenceSettings(
            spp=None, target_rel_error=math.sqrt(TARGET_REL_MSE), spp_per_pass=spp_per_pass
        )
        t_res = ReferenceRenderer(gpu, scene, size, size, t_settings).render()
        row["target_spp"] = t_res.spp
        row["target_seconds"] = t_res.seconds
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "cornell_box.json"))
    ap.add_argument("--sizes", type=int, nargs="+", default=[128, 256])
    ap.add_argument("--spp", type=int, default=32)
    ap.add_argument("--spp-per-pass", type=int, default=4)
    ap.add_argument("--no-target", action="store_true", help="skip the run to relMSE 1e-3 (largest size)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "reference_bench.md"))
    args = ap.parse_args()

    gpu = get_gpu()
    scene = load_scene(args.scene)
    load = os.getloadavg()[0]
    rows = [
        bench(gpu, scene, s, args.spp, args.spp_per_pass, not args.no_target and s == max(args.sizes))
        for s in args.sizes
    ]
    load_after = os.getloadavg()[0]

    lines = [
        "# GPU reference throughput",
        "",
        f"Scene `{Path(args.scene).name}` ({len(scene.triangles)} triangles), "
        f"{args.spp} spp in passes of {args.spp_per_pass}; tool `tools/bench_reference.py`.",
        f"Device: {gpu.description}; host {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores (lavapipe runs the compute shader on the CPU). "
        f"Load average {load:.1f} before, {load_after:.1f} after: other jobs shared the cores, so "
        "wall figures are lower bounds of the throughput and CPU-time figures are the stable ones.",
        "",
        "A ray is one BVH query: camera, shadow (direct, and at every bounce hit), the bounce "
        "ray (one query returns every hit along it), the spot's emission ray and the x–y "
        "visibility ray.",
        "",
        "| size | spp | wall s | s / spp | rays / sample | Mrays/s (wall) | Mrays / CPU-s | "
        "relMSE (est.) | spp to relMSE 1e-3 (est.) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['size']}² | {r['spp']} | {r['seconds']:.2f} | {r['s_per_spp']:.3f} | "
            f"{r['rays_per_sample']:.2f} | {r['rays_per_s'] / 1e6:.2f} | {r['rays_per_cpu_s'] / 1e6:.2f} | "
            f"{r['rel_mse']:.2e} | {r['spp_to_target_est']:.0f} |"
        )
    for r in rows:
        if "target_spp" in r:
            lines += [
                "",
                f"Measured at {r['size']}²: the indirect image reached an estimated relMSE of 1e-3 "
                f"after {r['target_spp']} spp in {r['target_seconds']:.1f} s (wall).",
            ]
    text = "\n".join(lines) + "\n"
    print(text)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
