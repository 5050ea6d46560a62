"""RSM gather: time against sample count N and resolution, error against the reference (with
and without indirect visibility) on the Cornell box and the light-leak scene, the pattern and
interpolation choices, and the energy the VPL clamp removes. Writes docs/rsm_bench.md.

    .venv/bin/python tools/bench_rsm.py [--quick]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from vsgl_wgpu.core.device import get_gpu  # noqa: E402
from vsgl_wgpu.frame.renderer import RenderSettings  # noqa: E402
from vsgl_wgpu.methods.rsm.settings import RsmSettings  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth.evaluate import (  # noqa: E402
    bench_header,
    indirect_errors,
    markdown_row,
    measure,
    reference_images,
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, few frames (a smoke run)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "rsm_bench.md")
    args = ap.parse_args()
    gpu = get_gpu()
    size, spp, frames = ((64, 48), 64, 3) if args.quick else ((160, 120), 512, 7)
    rsm_size = 256
    lines = bench_header("RSM gather benchmark", gpu, frames,
                         f".venv/bin/python tools/bench_rsm.py{' --quick' if args.quick else ''}")
    lines += [
        f"- errors on {size[0]}×{size[1]} against the reference at {spp} spp, silhouettes "
        f"masked; RSM {rsm_size}²; 'indirect ms' = the gather passes only",
        "",
    ]
    if gpu.is_cpu:
        lines += ["On lavapipe the milliseconds are CPU time on this machine's cores: read ratios "
                  "and scaling, not GPU speed.", ""]

    def run(scene, rsm: RsmSettings, sz=size):
        # the full gather (every texel for every pixel) takes seconds a frame: time it once
        n = 1 if rsm.gather == "full" else frames
        return measure(gpu, scene, "rsm", RenderSettings(rsm_size=rsm_size, rsm=rsm), *sz,
                       frames=n, warmup=0 if rsm.gather == "full" else 2)

    for scene_name in ("cornell_box", "light_leak"):
        scene = load_scene(ROOT / "scenes" / f"{scene_name}.json")
        ref = reference_images(gpu, scene, *size, spp)
        lines += [f"## {scene_name}: samples, pattern and interpolation", "",
                  markdown_row(["N", "pattern", "k", "indirect ms", "relMSE (no vis.)", "energy (no vis.)",
                       "relMSE (vis.)", "energy (vis.)"]), "|---" * 8 + "|"]
        base = RsmSettings()
        for n in (16, 64, 256, 1024):
            for pattern in ("fixed", "rotated"):
                for k in (1, 2, 4):
                    print(f"{scene_name}: N={n} {pattern} k={k}", file=sys.stderr)
                    m = run(scene, replace(base, samples=n, pattern=pattern, low_factor=k))
                    e = indirect_errors(m, ref)
                    lines.append(markdown_row([n, pattern, k, f"{m.indirect_ms:.2f}",
                                      f"{e['relmse_novis']:.2e}", f"{e['energy_novis']:.3f}",
                                      f"{e['relmse_vis']:.2e}", f"{e['energy_vis']:.3f}"]))
        m = run(scene, replace(base, gather="full", vpl_clamp=0.0))
        e = indirect_errors(m, ref)
        lines += [markdown_row(["all texels", "full", 1, f"{m.indirect_ms:.2f}", f"{e['relmse_novis']:.2e}",
                       f"{e['energy_novis']:.3f}", f"{e['relmse_vis']:.2e}",
                       f"{e['energy_vis']:.3f}"]), ""]
        # the VPL singularity: energy the clamp removes from the converged (full) gather
        lines += [f"### {scene_name}: VPL clamp (full gather, every texel a VPL)", "",
                  "d² ≥ clamp × the VPL's area: the energy it removes near corners.", "",
                  markdown_row(["clamp (× VPL area)", "energy vs clamp 0", "relMSE (no vis.)"]),
                  "|---|---|---|"]
        free = m.images.indirect
        for clamp in (0.3, 3.0, 30.0):
            mc = run(scene, replace(base, gather="full", vpl_clamp=clamp))
            ratio = float(mc.images.indirect[mc.mask].mean() / free[mc.mask].mean())
            lines.append(markdown_row([clamp, f"{ratio:.4f}",
                              f"{indirect_errors(mc, ref)['relmse_novis']:.2e}"]))
        lines.append("")

    scene = load_scene(ROOT / "scenes" / "cornell_box.json")
    lines += ["## Time against resolution (Cornell box, defaults)", "",
              markdown_row(["size", "indirect ms", "frame ms", "per pixel (µs)"]), "|---|---|---|---|"]
    for s in ((64, 64), (128, 128), (256, 256)) if args.quick else ((128, 128), (256, 256),
                                                                     (512, 512)):
        m = run(scene, RsmSettings(), s)
        lines.append(markdown_row([f"{s[0]}×{s[1]}", f"{m.indirect_ms:.2f}", f"{m.total_ms:.2f}",
                          f"{1e3 * m.indirect_ms / (s[0] * s[1]):.3f}"]))
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.write_text(text)


if __name__ == "__main__":
    main()
