"""Per-pass GPU time of the foundation frame (G-buffer, RSM, direct, composite) and the Python
time per frame, for the Cornell box at 256² and 512². Prints a table, writes docs/bench.md.

    .venv/bin/python tools/bench.py [--frames 30] [--warmup 5] [--method direct]
"""

from __future__ import annotations

import argparse
import datetime
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from vsgl_wgpu.core.device import get_gpu  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402


def bench(gpu, scene, size, method, frames, warmup):
    r = Renderer(gpu, scene, size, size, method, RenderSettings())
    for _ in range(warmup):
        r.frame()
    runs = [r.frame() for _ in range(frames)]
    names = [p.name for p in runs[0].passes]
    row = {n: float(np.median([f.passes[i].ms for f in runs])) for i, n in enumerate(names)}
    if runs[0].gpu_ms is not None:
        row["gpu total"] = float(np.median([f.gpu_ms for f in runs]))
    row["host frame"] = float(np.median([f.host_ms for f in runs]))
    row["python (uniforms + encode)"] = float(np.median([f.encode_ms for f in runs]))
    row["submit call"] = float(np.median([f.submit_ms for f in runs]))
    # the same encoding back to back, without waiting on the GPU in between: what Python and
    # wgpu-py cost; the difference to the row above is wgpu-native retiring the previous frame
    # on the first call after the wait
    t = time.perf_counter()
    for _ in range(frames):
        r.graph.encode_frame()
    row["encode, back to back"] = (time.perf_counter() - t) * 1e3 / frames
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--method", default="direct")
    ap.add_argument("--sizes", default="256,512")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "bench.md")
    args = ap.parse_args()
    gpu = get_gpu()
    scene = load_scene(ROOT / "scenes" / "cornell_box.json")
    sizes = [int(s) for s in args.sizes.split(",")]
    rows = {s: bench(gpu, scene, s, args.method, args.frames, args.warmup) for s in sizes}
    keys = list(rows[sizes[0]])
    source = "GPU timestamps" if gpu.has_timestamps else "host clock (no timestamp-query)"
    lines = [
        f"# Foundation frame benchmark ({args.method})",
        "",
        f"- adapter: {gpu.description}; limits: {gpu.limits_name}",
        f"- host: {platform.node() or 'unknown'}, {platform.processor() or platform.machine()}, "
        f"Python {platform.python_version()}",
        f"- scene: Cornell box, RSM 512²; median of {args.frames} frames after {args.warmup} "
        f"warm-up; pass times from {source} (end-to-end differences, see vsgl_wgpu/core/graph.py)",
        f"- date: {datetime.date.today().isoformat()}; command: `.venv/bin/python tools/bench.py`",
        "",
        "| ms | " + " | ".join(f"{s}²" for s in sizes) + " |",
        "|---|" + "---|" * len(sizes),
    ]
    for k in keys:
        lines.append(f"| {k} | " + " | ".join(f"{rows[s][k]:.3f}" for s in sizes) + " |")
    if gpu.is_cpu:
        lines += ["", "On lavapipe these are CPU milliseconds on this machine's cores: compare "
                  "ratios and scaling, not absolute GPU times. The submit call includes driver "
                  "work on lavapipe."]
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.parent.mkdir(exist_ok=True)
    args.out.write_text(text)


if __name__ == "__main__":
    main()
