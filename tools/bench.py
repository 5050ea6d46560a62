"""Per-pass GPU time of every method's frame and the Python time per frame, for the Cornell box
at 256² and 512², and a roofline per pass: its work (tools/roofline_work.py), the bound of that
work under the machine's measured rates (tools/roofline.py) and time / bound. Prints the tables,
writes docs/bench.md and docs/bench_roofline.png.

    .venv/bin/python tools/bench.py [--methods all] [--sizes 256,512] [--frames 5]
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import os
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from roofline import Rates, Work, measure_rates, rates_table, reason  # noqa: E402
from roofline_work import Frame, pass_work  # noqa: E402
from vsgl_wgpu.core.device import get_gpu  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings  # noqa: E402
from vsgl_wgpu.methods.registry import METHODS  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402

GOAL = 3.0  # issue #17: every pass within 3× of its bound, or the measured reason why not


def variants() -> dict[str, tuple[str, RenderSettings]]:
    """What --methods names: every registered method on its defaults, and VSGL with its ISM
    visibility."""
    out = {m: (m, RenderSettings()) for m in METHODS}
    base = RenderSettings()
    if "vsgl" in out:
        out["vsgl+ism"] = ("vsgl", dataclasses.replace(
            base, vsgl=dataclasses.replace(base.vsgl, visibility="ism")))
    return out


@dataclass
class PassRow:
    name: str
    ms: float  # median over the timed frames
    work: Work
    raster: bool


@dataclass
class Run:
    row: dict[str, float]  # the timing table's column: pass medians, then the Python rows
    passes: list[PassRow]


def bench(gpu, scene, size: int, method: str, settings, frames: int, warmup: int) -> Run:
    r = Renderer(gpu, scene, size, size, method, settings)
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
    r.frame()  # the readbacks below see a finished frame
    frame = Frame(r)
    # without timestamps there are no per-pass times (the frame's host time is one row)
    passes = [PassRow(p.name, row.get(p.name, float("nan")), pass_work(frame, p),
                      getattr(p, "kind", "") == "render") for p in r.graph.passes]
    return Run(row, passes)


_OP_COLUMNS = ("exp", "sin_cos", "atan2", "rsqrt", "alu", "texel_loads", "near_texels",
               "storage_loads", "iterations", "atomics")


def _m(x: float) -> str:
    return "" if x == 0 else f"{x / 1e6:.3g}"


def roofline_rows(runs: dict[int, Run], rates: Rates) -> list[str]:
    head = ("| pass | size | ms | bound ms | limit | time/bound | MB read | MB written | "
            + " | ".join(f"{c} M" for c in _OP_COLUMNS) + " | work counted as | why not within "
            f"{GOAL:g}× |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for size, run in runs.items():
        for p in run.passes:
            w = p.work
            bound, limit = w.bound(rates)
            ratio = p.ms / (bound * 1e3)
            flag = " **>3×**" if ratio > GOAL else ""
            why = reason(w, rates, p.ms / 1e3, p.raster, GOAL) if np.isfinite(p.ms) else ""
            lines.append(
                f"| {p.name} | {size}² | {p.ms:.3f} | {bound * 1e3:.3g} | {limit} | "
                f"{ratio:.3g}{flag} | {w.bytes_read / 1e6:.3g} | {w.bytes_written / 1e6:.3g} | "
                + " | ".join(_m(getattr(w.ops, k)) for k in _OP_COLUMNS)
                + f" | {w.model or 'no op model (bytes only)'} | {why} |")
    return lines


def summary(results: dict[str, dict[int, Run]], rates: Rates) -> list[str]:
    """How many passes meet the goal, and the ones that do not, with their reasons."""
    rows = [(name, size, p) for name, runs in results.items() for size, run in runs.items()
            for p in run.passes if np.isfinite(p.ms)]

    def ratio(p: PassRow) -> float:
        return p.ms / (p.work.bound(rates)[0] * 1e3)

    compute = [r for r in rows if not r[2].raster]
    within = [r for r in compute if ratio(r[2]) <= GOAL]
    below = [r for r in compute if ratio(r[2]) < 1]
    out = [f"- Compute passes: {len(within)} of {len(compute)} (pass × method × size) within "
           f"{GOAL:g}× of their bound; {len(below)} of them below 1× (the model over-counts, or "
           "the rate was measured at a busier moment than the frame).",
           f"- Raster passes: {sum(ratio(r[2]) <= GOAL for r in rows if r[2].raster)} of "
           f"{sum(r[2].raster for r in rows)} within {GOAL:g}×; the others spend their time in "
           "fixed-function rasterisation the model does not count."]
    for name, size, p in compute:
        if ratio(p) > GOAL:
            why = reason(p.work, rates, p.ms / 1e3, p.raster, GOAL)
            out.append(f"- beyond {GOAL:g}×: {name} {p.name} at {size}², {ratio(p):.2g}×: {why}")
    return out


def timing_rows(runs: dict[int, Run]) -> list[str]:
    sizes = list(runs)
    keys = list(dict.fromkeys(k for run in runs.values() for k in run.row))
    lines = ["| ms | " + " | ".join(f"{s}²" for s in sizes) + " |",
             "|---|" + "---|" * len(sizes)]
    for k in keys:
        lines.append(f"| {k} | " + " | ".join(
            f"{runs[s].row[k]:.3f}" if k in runs[s].row else "" for s in sizes) + " |")
    return lines


def rate_notes(rates: Rates) -> list[str]:
    """What the rates say about writing shaders for this adapter, from this run's numbers."""
    fma_ns = 1e9 / rates.fma
    return [
        f"- A float loaded from a storage buffer costs {1e9 / rates.storage_loads:.3g} ns, "
        f"{rates.fma / rates.storage_loads:.0f} FMAs; a texel scattered over an RSM-sized map "
        f"{1e9 / rates.texel_loads:.3g} ns ({rates.fma / rates.texel_loads:.0f} FMAs), one near "
        f"the invocation's own {1e9 / rates.near_texels:.3g} ns. Streaming "
        f"copies run at {rates.buffer_bytes / 1e9:.2g} GB/s (buffers) and "
        f"{rates.texture_bytes / 1e9:.2g} GB/s (textures).",
        f"- A loop iteration costs {1e9 / rates.loop_iterations:.3g} ns by itself "
        f"({rates.fma / rates.loop_iterations:.0f} FMAs); a loop whose condition re-reads a "
        f"storage buffer (`i < params.n`) pays {1e9 / rates.loop_bound_loads:.3g} ns more per "
        "iteration: copy the bound into a `let` first.",
        f"- exp {1e9 / rates.exp / fma_ns:.2g} FMAs, sin or cos {1e9 / rates.sin_cos / fma_ns:.2g},"
        f" atan2 {1e9 / rates.atan2 / fma_ns:.2g}, inverseSqrt {1e9 / rates.rsqrt / fma_ns:.2g}.",
        f"- An atomic costs {1e9 / rates.atomic_min:.3g} ns on its own address, "
        f"{1e9 / rates.atomic_add_contended:.3g} ns when every lane hits one; in workgroup memory "
        f"{1e9 / rates.workgroup_atomic:.3g} ns. A dispatch costs at least "
        f"{rates.dispatch_s * 1e3:.2g} ms.",
    ]


def chart(results: dict[str, dict[int, Run]], rates: Rates, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 6.5))
    markers = {256: "o", 512: "s"}
    seen = []
    for k, (name, runs) in enumerate(results.items()):
        for size, run in runs.items():
            pts = [(p.work.bound(rates)[0] * 1e3, p.ms) for p in run.passes
                   if p.work.model and p.ms > 0]
            if pts:
                seen += pts
                b, t = zip(*pts)
                ax.scatter(b, t, c=f"C{k}", marker=markers.get(size, "^"), s=22, alpha=0.8,
                           label=f"{name} {size}²")
    lo = min(min(p) for p in seen) / 2
    hi = max(max(p) for p in seen) * 2
    xs = np.array([lo, hi])
    ax.plot(xs, xs, "k-", lw=0.8, label="time = bound")
    ax.plot(xs, GOAL * xs, "k--", lw=0.8, label=f"time = {GOAL:g}× bound (the goal)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_xlabel("bound from the measured rates (ms)")
    ax.set_ylabel("measured time (ms)")
    ax.set_title("Every modelled pass: measured time against its roofline bound")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--methods", default="all",
                    help=f"comma-separated, of {', '.join(variants())}; default all")
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--sizes", default="256,512")
    ap.add_argument("--rate-scale", type=float, default=1.0,
                    help="size of the rate microbenchmarks (1: tens of ms each on lavapipe)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "bench.md")
    ap.add_argument("--chart", type=Path, default=ROOT / "docs" / "bench_roofline.png")
    args = ap.parse_args()
    table = variants()
    names = list(table) if args.methods == "all" else args.methods.split(",")
    if unknown := [n for n in names if n not in table]:
        ap.error(f"unknown method(s) {', '.join(unknown)}; choose from {', '.join(table)}")
    load = os.getloadavg()[0]
    gpu = get_gpu()
    scene = load_scene(ROOT / "scenes" / "cornell_box.json")
    sizes = [int(s) for s in args.sizes.split(",")]
    rates = measure_rates(gpu, args.rate_scale)
    results = {n: {s: bench(gpu, scene, s, *table[n], args.frames, args.warmup) for s in sizes}
               for n in names}
    source = "GPU timestamps" if gpu.has_timestamps else "host clock (no timestamp-query)"
    command = "`" + " ".join([".venv/bin/python tools/bench.py", *sys.argv[1:]]) + "`"
    lines = [
        "# Frame benchmark and roofline per pass",
        "",
        f"- adapter: {gpu.description}; limits: {gpu.limits_name}",
        f"- host: {platform.node() or 'unknown'}, {platform.processor() or platform.machine()}, "
        f"Python {platform.python_version()}",
        f"- scene: Cornell box, RSM {RenderSettings().rsm_size}², each method on its defaults "
        f"(vsgl+ism: --vsgl-visibility ism); median of {args.frames} frames after "
        f"{args.warmup} warm-up; pass times from {source} (end-to-end differences, see "
        "vsgl_wgpu/core/graph.py)",
        f"- date: {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC; "
        f"command: {command}",
        f"- load average when the run began: {load:.1f} on {os.cpu_count()} cores (other jobs "
        "slow the rates and the frames alike, but not at the same moments: read ratios near 1 "
        "as 1)",
        "",
        "## Machine rates",
        "",
        f"Measured by the microbenchmarks of `wgsl/bench/` (tools/roofline.py, timed by "
        f"{rates.timer}), in the same run as the frames below.",
        "",
        *rates_table(rates),
        "",
        *rate_notes(rates),
        "",
        "## The roofline",
        "",
        "Work per pass: bytes are each handle the pass binds, once, at its size (what a pass "
        "must move at least); operations are hand counts per unit of the pass's shader "
        "(tools/roofline_work.py), scaled by its dimensions and by what the frame decided on "
        "the GPU (covered pixels, the VSGL cut, the refined pixels). The bound is the slowest "
        "resource's time alone at the measured rate (all others overlapped with it): time / "
        f"bound ≥ 1 is the ideal, ≤ {GOAL:g} the goal (issue #17).",
    ]
    lines += ["", "### Summary", "", *summary(results, rates),
              "", "![time against bound](bench_roofline.png)"]
    for n in names:
        lines += ["", f"### {n}", "", *timing_rows(results[n]), "",
                  *roofline_rows(results[n], rates)]
    if gpu.is_cpu:
        lines += ["", "On lavapipe these are CPU milliseconds on this machine's cores: compare "
                  "ratios and scaling, not absolute GPU times. The submit call includes driver "
                  "work on lavapipe."]
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.parent.mkdir(exist_ok=True)
    args.out.write_text(text)
    chart(results, rates, args.chart)


if __name__ == "__main__":
    main()
