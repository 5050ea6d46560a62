"""VSGL: time and error against the VSGL count and resolution, beside RSM at equal time; the
emission-lobe and foreshortening choices settled against the reference; and the shading
kernel against the bound set by its transcendental operations. Writes docs/vsgl_bench.md.

    .venv/bin/python tools/bench_vsgl.py [--quick] [--shading-only]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import wgpu

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from sweep import exposure_for, machine_line, tonemap  # noqa: E402

from vsgl_wgpu.core.device import get_gpu  # noqa: E402
from vsgl_wgpu.frame.renderer import RenderSettings  # noqa: E402
from vsgl_wgpu.methods.rsm.settings import RsmSettings  # noqa: E402
from vsgl_wgpu.methods.vsgl.settings import VsglSettings  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth.evaluate import (  # noqa: E402
    bench_header,
    indirect_errors,
    markdown_row,
    measure,
    reference_images,
)
from vsgl_wgpu.truth.metrics import mean_flip  # noqa: E402

# Per pixel-VSGL pair, diffuse receiver and cluster (vsgl_shade.wgsl add_diffuse →
# sg_unit_clamped_cosine4: Hill's fit and the series are both evaluated, the series without
# transcendentals; the Cornell box has no glossy flux, so the SG-lobe loop is skipped): exp ×1
# (e^{−λ}), inverseSqrt ×2 (1/d, and x, y = s²/x from 1/sqrt(q)), division ×1 (1/λ).
OPS_PER_PAIR = {"exp": 1, "inverseSqrt": 2, "div": 1}
MICRO = {"exp": "exp(x * -0.5)", "sqrt": "sqrt(x + 1.0)", "inverseSqrt": "inverseSqrt(x + 1.0)",
         "div": "1.0 / (x + 1.0)"}


def op_throughput(device, op: str, n: int = 1 << 20, iters: int = 256) -> float:
    """Operations per second of one WGSL builtin: 4 independent chains per invocation."""
    expr = MICRO[op]
    code = f"""
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {{
  var a = f32(gid.x & 7u) * 0.1; var b = a + 0.3; var c = a + 0.6; var d = a + 0.9;
  for (var i = 0u; i < {iters}u; i++) {{
    var x = a; a = {expr}; x = b; b = {expr}; x = c; c = {expr}; x = d; d = {expr};
  }}
  out[gid.x] = a + b + c + d;
}}"""
    module = device.create_shader_module(code=code)
    pipe = device.create_compute_pipeline(layout="auto", compute={"module": module,
                                                                   "entry_point": "main"})
    buf = device.create_buffer(size=4 * n, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    group = device.create_bind_group(layout=pipe.get_bind_group_layout(0),
                                     entries=[{"binding": 0, "resource": {"buffer": buf}}])
    times = []
    for _ in range(4):
        enc = device.create_command_encoder()
        cp = enc.begin_compute_pass()
        cp.set_pipeline(pipe)
        cp.set_bind_group(0, group)
        cp.dispatch_workgroups(n // 64, 1, 1)
        cp.end()
        t = time.perf_counter()
        device.queue.submit([enc.finish()])
        device.queue.read_buffer(buf, 0, 4)
        times.append(time.perf_counter() - t)
    return 4 * n * iters / float(np.median(times[1:]))


# The placements compared (name -> VsglSettings fields); all with cosine lobes, face-on.
PLACEMENTS = {"level": {"placement": "level"}, "cut": {"placement": "cut"},
              "fis": {"placement": "fis"}, "fis box": {"placement": "fis", "fis_filter": "box"},
              "fis-centre": {"placement": "fis-centre"}}


def placement_figure(shots: dict, refs: dict, count: int, path: Path, machine: str) -> None:
    """Per scene: the reference without visibility, then each placement at `count` VSGLs with
    its signed error below (red: too bright), the error scale the reference's 99th percentile."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenes = list(refs)
    fig, axes = plt.subplots(2 * len(scenes), 1 + len(PLACEMENTS),
                             figsize=(3 * (1 + len(PLACEMENTS)), 4.6 * len(scenes)))
    for row, name in enumerate(scenes):
        ref = refs[name]["indirect_novis"]
        mask = shots[name, "level"][2]
        exposure = exposure_for(ref, mask)
        top, bottom = axes[2 * row], axes[2 * row + 1]
        top[0].imshow(tonemap(ref, exposure))
        top[0].set_title(f"{name}: reference", fontsize=9)
        bottom[0].axis("off")
        for col, placement in enumerate(PLACEMENTS, 1):
            img, e, _, lights = shots[name, placement]
            top[col].imshow(tonemap(img, exposure))
            top[col].set_title(f"{placement}: {lights} lights\nrelMSE {e['relmse_novis']:.1e}, "
                               f"energy {e['energy_novis']:.2f}", fontsize=9)
            diff = (img - ref).mean(-1) * mask
            bottom[col].imshow(diff, cmap="RdBu_r", vmin=-1 / exposure, vmax=1 / exposure)
            bottom[col].set_title("signed error", fontsize=8)
        for ax in (*top, *bottom):
            ax.set_xticks([])
            ax.set_yticks([])
    fig.suptitle(f"VSGL placements at --vsgl-count {count}: indirect light against the reference "
                 "(no indirect visibility)", fontsize=11)
    fig.text(0.5, 0.005, machine, ha="center", fontsize=8, color="0.3")
    fig.tight_layout(rect=(0, 0.015, 1, 0.97))
    fig.savefig(path, dpi=100)
    plt.close(fig)


def equal_time_table(curve: dict) -> list[str]:
    """Per time budget (each one-level configuration's time), the least error each placement
    reaches within it: which placement to use at equal time."""
    lines = [markdown_row(["indirect ms ≤", *(f"{p}: relMSE (count)" for p in PLACEMENTS)]),
             "|---" * (1 + len(PLACEMENTS)) + "|"]
    for budget in sorted(ms for ms, *_ in curve["level"]):
        cells = []
        for p in PLACEMENTS:
            fit = [c for c in curve[p] if c[0] <= budget]
            best = min(fit, key=lambda c: c[1]) if fit else None
            cells.append(f"{best[1]:.2e} ({best[2]})" if best else "none as fast")
        lines.append(markdown_row([f"{budget:.1f}", *cells]))
    return lines


def time_error_chart(curves: dict, path: Path, machine: str) -> None:
    """relMSE against indirect time per placement, one panel per scene (log-log)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(curves), figsize=(6.5 * len(curves), 4.8))
    for ax, (name, curve) in zip(axes, curves.items()):
        for p in PLACEMENTS:
            pts = sorted(curve[p])
            ax.plot([c[0] for c in pts], [c[1] for c in pts], "o-", label=p)
            for ms, err, count in pts:
                ax.annotate(str(count), (ms, err), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylim(top=1.0)  # plain FIS at small counts is far above (see the table)
        ax.set_xlabel("indirect ms (VSGL build + shading)")
        ax.set_ylabel("indirect relMSE (no visibility)")
        ax.set_title(f"{name}: labels are --vsgl-count", fontsize=10)
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=8)
    fig.suptitle("VSGL placements: error against time", fontsize=11)
    fig.text(0.5, 0.005, machine, ha="center", fontsize=8, color="0.3")
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, few frames (a smoke run)")
    ap.add_argument("--shading-only", action="store_true",
                    help="only the shading time and the transcendental bound, printed (written "
                         "only with --out)")
    ap.add_argument("--out", type=Path, default=None,
                    help="Markdown output (default docs/vsgl_bench.md; none with --shading-only)")
    args = ap.parse_args()
    if args.out is None and not args.shading_only:
        args.out = ROOT / "docs" / "vsgl_bench.md"
    gpu = get_gpu()
    size, spp, frames = ((64, 48), 64, 3) if args.quick else ((160, 120), 512, 7)
    rsm_size = 256
    counts = (16, 64, 256, 1024, 4096)
    flags = " --quick" * args.quick + " --shading-only" * args.shading_only
    lines = bench_header("VSGL benchmark", gpu, frames, f".venv/bin/python tools/bench_vsgl.py{flags}")
    lines += [
        f"- errors on {size[0]}×{size[1]} against the reference at {spp} spp without indirect "
        f"visibility (what VSGL models), silhouettes masked; RSM {rsm_size}²; FLIP: mean HDR-ꟻLIP "
        "(perceived error: catches the bright dots of clusters across an edge that relMSE "
        "averages away, but also sees the reference's noise, the same for every row)",
    ] * (not args.shading_only) + [""]

    def vsgl(scene, sz=size, **kw):
        settings = RenderSettings(rsm_size=rsm_size, vsgl=VsglSettings(**kw))
        m = measure(gpu, scene, "vsgl", settings, *sz, frames=frames)
        m.lights = int(np.frombuffer(m.renderer.graph.read_buffer("vsgl.cut")[:4].tobytes(),
                                     np.uint32)[0])
        return m

    def rsm(scene, sz=size, **kw):
        return measure(gpu, scene, "rsm", RenderSettings(rsm_size=rsm_size, rsm=RsmSettings(**kw)),
                       *sz, frames=frames)

    shots, refs, curves, shot_count = {}, {}, {}, 256
    for name in () if args.shading_only else ("cornell_box", "glossy"):
        scene = load_scene(ROOT / "scenes" / f"{name}.json")
        ref = refs[name] = reference_images(gpu, scene, *size, spp)
        rsm_runs = []
        for n in (16, 64, 256, 1024):
            for k in (1, 2, 4):
                print(f"{name}: rsm N={n} k={k}", file=sys.stderr)
                m = rsm(scene, samples=n, low_factor=k)
                rsm_runs.append((m.indirect_ms, n, k, indirect_errors(m, ref)["relmse_novis"]))
        lines += [f"## {name}: VSGL count, emission lobes, foreshortening; RSM at equal time", "",
                  markdown_row(["count", "placement", "lights", "lobes", "1/|ω·n|", "indirect ms",
                       "relMSE", "energy", "FLIP", "RSM at ≤ equal time: N, k, ms, relMSE"]),
                  "|---" * 10 + "|"]
        variants = [(p, kw, "cosine", "none") for p, kw in PLACEMENTS.items()]
        variants += [("level", PLACEMENTS["level"], "sg", "none"),
                     ("level", PLACEMENTS["level"], "cosine", "cos")]
        curve = curves[name] = {p: [] for p in PLACEMENTS}
        for count in counts:
            for placement, kw, lobes, fs in variants:
                if fs == "cos" and count != 256:
                    continue
                print(f"{name}: vsgl {count} {placement} {lobes} {fs}", file=sys.stderr)
                m = vsgl(scene, count=count, lobes=lobes, foreshortening=fs, **kw)
                e = indirect_errors(m, ref)
                if (lobes, fs) == ("cosine", "none"):
                    curve[placement].append((m.indirect_ms, e["relmse_novis"], count))
                    if count == shot_count:
                        shots[name, placement] = (m.images.indirect, e, m.mask, m.lights)
                fit = [r for r in rsm_runs if r[0] <= m.indirect_ms]
                best = min(fit, key=lambda r: r[3]) if fit else None
                eq = f"{best[1]}, {best[2]}, {best[0]:.2f}, {best[3]:.2e}" if best else "none as fast"
                flip = mean_flip(m.images.indirect, ref["indirect_novis"], m.mask)
                lines.append(markdown_row([count, placement, m.lights, lobes, fs, f"{m.indirect_ms:.2f}",
                                  f"{e['relmse_novis']:.2e}", f"{e['energy_novis']:.3f}",
                                  f"{flip:.3f}", eq]))
        lines += ["", f"### {name}: placements at equal time", "", *equal_time_table(curves[name]),
                  ""]

    if curves:
        figure = args.out.with_name("vsgl_placements.png")
        placement_figure(shots, refs, shot_count, figure, machine_line(gpu))
        chart = args.out.with_name("vsgl_placement_time.png")
        time_error_chart(curves, chart, machine_line(gpu))
        lines += [f"![placements at {shot_count} VSGLs]({figure.name})", "",
                  f"![error against time per placement]({chart.name})", ""]

    scene = load_scene(ROOT / "scenes" / "cornell_box.json")
    lines += ["## Shading time against resolution and count (Cornell box)", "",
              "Per pair: the kernel's time over pixels × VSGLs; per added pair: the time that 768 "
              "more VSGLs add, over pixels × 768 (the light loop alone: without the G-buffer reads "
              "and stores, paid once per pixel). Median of 15 frames.", "",
              markdown_row(["size", "VSGLs", "vsgl_shade ms", "ns per pair", "ns per added pair"]),
              "|---|---|---|---|---|"]
    pair_ns, added_ns = [], []
    sizes = ((64, 64), (128, 128)) if args.quick else ((128, 128), (256, 256))
    for sz in sizes:
        pixels, ms = sz[0] * sz[1], {}
        for count in (256, 1024):
            m = measure(gpu, scene, "vsgl", RenderSettings(rsm_size=rsm_size, vsgl=VsglSettings(
                count=count, placement="level")), *sz, frames=15)
            ms[count] = m.passes["vsgl_shade"]
            pair_ns.append(1e6 * ms[count] / (pixels * count))
            added = ""
            if count == 1024:
                added_ns.append(1e6 * (ms[1024] - ms[256]) / (pixels * 768))
                added = f"{added_ns[-1]:.2f}"
            lines.append(markdown_row([f"{sz[0]}×{sz[1]}", count, f"{ms[count]:.2f}",
                                       f"{pair_ns[-1]:.2f}", added]))
    rates = {op: op_throughput(gpu.device, op) for op in OPS_PER_PAIR}
    bound = sum(1e9 * k / rates[op] for op, k in OPS_PER_PAIR.items())
    lines += ["", "## The transcendental bound", "",
              "Throughput of each builtin measured by a compute kernel of four independent "
              "chains per invocation (1M invocations × 256):", "",
              markdown_row(["op", "G ops/s", "per pair"]), "|---|---|---|"]
    lines += [markdown_row([op, f"{rates[op] / 1e9:.2f}", OPS_PER_PAIR[op]]) for op in OPS_PER_PAIR]

    def span(ns):
        return (f"{min(ns):.2f}–{max(ns):.2f} ns, i.e. {min(ns) / bound:.1f}–"
                f"{max(ns) / bound:.1f}× the bound")

    lines += ["", f"Bound: {bound:.2f} ns per pair; measured per pair {span(pair_ns)}; per added "
              f"pair {span(added_ns)}."]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out is not None:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
