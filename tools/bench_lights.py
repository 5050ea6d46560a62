"""Frame time against the number of lights, per method: the Cornell box lit by 1, 2, 4 and 8
spots (its own spot and spots spread under the ceiling, each aimed at another point of the
floor, all with its intensity and cone), by one point light (six cube-face views, each RSM half
the side) and by one directional light (one orthographic view). Prints the tables, writes
docs/lights_bench.md and docs/lights_bench.png.

    .venv/bin/python tools/bench_lights.py [--size 128] [--rsm 256] [--frames 15] [--warmup 3]

A method's configurations are all built first and then timed in rounds of one frame each, so
that the load of a shared machine falls on every light count alike and the ratios between them
hold where the milliseconds drift.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from sweep import Progress, machine_line  # noqa: E402

from vsgl_wgpu.core.device import get_gpu  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings  # noqa: E402
from vsgl_wgpu.methods.registry import METHODS  # noqa: E402
from vsgl_wgpu.scene.loader import DirectionalLight, PointLight, load_scene  # noqa: E402
from vsgl_wgpu.truth.evaluate import bench_header, markdown_row, median_timing  # noqa: E402

SPOTS = (1, 2, 4, 8)
FIXED = ("gbuffer", "composite")  # once per frame, whatever the lights
# a method's rows: one per spot count, then the point light, then the directional light
POINT, SUN, EIGHT = len(SPOTS), len(SPOTS) + 1, SPOTS.index(8)
GOLDEN = math.pi * (3 - math.sqrt(5))


@dataclasses.dataclass
class Row:
    views: int
    passes: dict[str, float]  # median ms per pass
    total: float  # median sum of pass times
    host: float  # median host frame time

    def part(self, kind: str) -> float:
        """ms of the passes that run once per frame ('fixed'), that sum the views' images
        ('sums', frame/add.wgsl) or that run per light view ('views': RSM, direct, method)."""
        def kind_of(name):
            base = name.split("@")[0]
            return "fixed" if base in FIXED else "sums" if base.endswith("_sum") else "views"
        return sum(ms for n, ms in self.passes.items() if kind_of(n) == kind)

    @property
    def lit(self) -> float:
        """ms that depend on the lights: the frame less its fixed part."""
        return self.total - self.part("fixed")


def spots(scene, n):
    """The scene's own spot and n − 1 more under the ceiling, on a ring about the room's vertical
    axis at golden-angle steps (so that every prefix is spread round the ring), each aimed at the
    floor point across the axis from it: the beams light different parts of the room."""
    own = scene.light
    lo, hi = scene.bounds
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    out = [own]
    for k in range(1, n):
        d = np.array([math.cos(k * GOLDEN), 0.0, math.sin(k * GOLDEN)])
        pos = np.array([centre[0], own.position[1], centre[2]]) + 0.6 * half * d
        target = np.array([centre[0], lo[1], centre[2]]) - 0.5 * half * d
        out.append(dataclasses.replace(own, position=pos.astype(own.position.dtype),
                                       target=target.astype(own.target.dtype)))
    return out


def configurations(scene):
    own = scene.light
    # into the box through its open front and down onto the floor and back wall (from above it
    # would light only the outside of the ceiling); the frame time does not depend on the
    # irradiance, so it takes the spot's intensity figures
    sun = np.array([0.0, -0.5, 1.0]) / math.sqrt(1.25)
    return ([(f"{n} spot" + "s" * (n > 1), spots(scene, n)) for n in SPOTS]
            + [("point", [PointLight(own.position, own.intensity)]),
               ("directional", [DirectionalLight(sun.astype(own.position.dtype), own.intensity)])])


def time_method(gpu, scene, method, configs, settings, size, frames, warmup, prog):
    prog.note(f"{method}: building {len(configs)} frame graphs")
    renderers = [Renderer(gpu, dataclasses.replace(scene, lights=lights), size, size, method,
                          settings) for _, lights in configs]
    runs = [[] for _ in renderers]
    for i in range(warmup + frames):
        for r, out in zip(renderers, runs):
            t = r.frame()
            if i >= warmup:
                out.append(t)
        prog.step(f"{method}: round {i + 1}/{warmup + frames}")
    return [Row(len(r.views), *median_timing(out)) for r, out in zip(renderers, runs)]


def fit(rows):
    """Least squares t = intercept + slope·n over the spot counts, and the largest residual
    over t(8): relative to the range the line spans, since at one spot a few ms of noise would
    read as a large fraction of the frame."""
    t = np.array([r.total for r in rows[:POINT]])
    slope, intercept = np.polyfit(SPOTS, t, 1)
    residual = np.abs(t - (intercept + slope * np.array(SPOTS)))
    return slope, intercept, float(residual.max() / t[EIGHT])


def chart(results, path, machine):
    fig, (ax, rel) = plt.subplots(1, 2, figsize=(11, 5.4))
    n = np.array(SPOTS)
    for (method, rows), colour in zip(results.items(), plt.cm.tab10.colors):
        t = np.array([r.total for r in rows[:POINT]])
        slope, intercept, _ = fit(rows)
        ax.plot(n, t, "o-", color=colour, label=f"{method}: {slope:.1f} ms per spot")
        ax.plot(n, intercept + slope * n, "--", color=colour, lw=0.8)
        # point and directional drawn at one light, nudged apart so that they do not hide the spot
        ax.plot(1.12, rows[POINT].total, "^", color=colour, ms=8)
        ax.plot(0.89, rows[SUN].total, "s", color=colour, ms=7)
        rel.plot(n, t / t[0], "o-", color=colour, label=method)
    views = next(iter(results.values()))  # the same for every method
    ax.plot([], [], "^", color="0.4", label=f"1 point light ({views[POINT].views} views)")
    ax.plot([], [], "s", color="0.4", label=f"1 directional light ({views[SUN].views} view)")
    ax.plot([], [], "--", color="0.4", lw=0.8, label="least-squares line")
    ax.set(xscale="log", yscale="log", xlabel="lights", ylabel="frame: sum of pass times (ms)",
           title="frame time against lights")
    rel.plot(n, n, ":", color="k", label="proportional (t ∝ n)")
    rel.set(xscale="log", yscale="log", xlabel="spot lights", ylabel="t(n) / t(1)",
            title="growth relative to one spot")
    rel.set_yticks(n, [str(k) for k in n])
    rel.yaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    for a in (ax, rel):
        a.set_xticks(n, [str(k) for k in n])
        a.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        a.grid(alpha=0.3, which="both")
    # below the axes: inside, any corner hides a line or a marker at one of the light counts
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    rel.legend(fontsize=8)
    fig.text(0.5, 0.01, machine, ha="center", fontsize=8, color="0.3")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(results, labels, args, gpu, machine, command):
    lines = bench_header("Frame time against the number of lights", gpu, args.frames, command)
    lines += [
        f"- machine: {machine}",
        f"- Cornell box at {args.size}×{args.size}, RSM {args.rsm}² per spot and per directional "
        f"light, {args.rsm // 2}² per cube face of the point light; each method's default "
        "settings. Spots: the scene's own and up to 7 more under the ceiling on a ring, each "
        "aimed at another floor point, all of its intensity and cone. Point light: at the "
        "spot's position. Directional light: into the open front of the box, down onto the "
        "floor and back wall.",
        f"- a method's configurations are timed in rounds of one frame each ({args.warmup} "
        f"warm-up rounds, then {args.frames}), so that the machine's load falls on all alike; "
        "frame = sum of the passes' times, host = uniform write to results on the host",
        "",
    ]
    if gpu.is_cpu:
        lines += ["On lavapipe the milliseconds are CPU time on this machine's shared cores and "
                  "vary between runs: read ratios and slopes, not GPU speed.", ""]
    head = markdown_row(["method", *(f"{lb} ({r.views} view{'s' * (r.views > 1)})"
                                     for lb, r in zip(labels, next(iter(results.values()))))])
    for title, key in (("Frame time (sum of pass times, ms)", "total"),
                       ("Host frame time (ms)", "host")):
        lines += [f"## {title}", "", head, "|---|" + "---|" * len(labels)]
        lines += [markdown_row([m, *(f"{getattr(r, key):.1f}" for r in rows)])
                  for m, rows in results.items()]
        lines.append("")
    lines += ["## Growth over 1, 2, 4, 8 spots", "",
              "Least squares t = intercept + slope·n on the frame times; 'ideal' is t(8)/t(1) if "
              "the fixed part (G-buffer + composite, at 1 spot) stayed and all the rest grew 8×.",
              "",
              markdown_row(["method", "ms per spot", "intercept (ms)", "fixed part (ms)",
                            *(f"ms per added spot, {a}→{b}" for a, b in zip(SPOTS, SPOTS[1:])),
                            "largest residual (% of t(8))", "t(8)/t(1)", "ideal",
                            "host t(8)/t(1)"]), "|---|" + "---|" * (6 + len(SPOTS))]
    for m, rows in results.items():
        slope, intercept, dev = fit(rows)
        one, eight = rows[0], rows[EIGHT]
        fixed = one.part("fixed")
        steps = [(rows[i + 1].total - rows[i].total) / (b - a)
                 for i, (a, b) in enumerate(zip(SPOTS, SPOTS[1:]))]
        lines.append(markdown_row([m, f"{slope:.2f}", f"{intercept:.2f}", f"{fixed:.2f}",
                                   *(f"{x:.2f}" for x in steps),
                                   f"{100 * dev:.1f} %", f"{eight.total / one.total:.2f}",
                                   f"{(fixed + 8 * (one.total - fixed)) / one.total:.2f}",
                                   f"{eight.host / one.host:.2f}"]))
    lines += ["", "## Point and directional lights against one spot", "",
              "Frame time over one spot's, and the light-dependent part (frame less G-buffer and "
              "composite) over one spot's; per view: that part over the number of views.", "",
              markdown_row(["method", "point: frame", "point: light part", "point: per view",
                            "directional: frame", "directional: light part"]),
              "|---|---|---|---|---|---|"]
    for m, rows in results.items():
        one, point, sun = rows[0], rows[POINT], rows[SUN]
        lines.append(markdown_row([
            m, f"{point.total / one.total:.2f}", f"{point.lit / one.lit:.2f}",
            f"{point.lit / point.views / one.lit:.2f}", f"{sun.total / one.total:.2f}",
            f"{sun.lit / one.lit:.2f}"]))
    lines += ["", "## What is fixed and what grows, at 1 and 8 spots (ms)", "",
              "Fixed: G-buffer and composite, once per frame. Views: each view's RSM, direct "
              "light and the method's indirect passes. Sums: frame/add.wgsl adding a view's "
              "direct and indirect images to the others' (none with one view). Medians per "
              "pass, which need not add up to the median frame.", "",
              markdown_row(["method", "fixed, 1", "fixed, 8", "views, 1", "views, 8",
                            "sums, 8", "fixed share of the 1-spot frame"]),
              "|---|---|---|---|---|---|---|"]
    for m, rows in results.items():
        one, eight = rows[0], rows[EIGHT]
        lines.append(markdown_row([m, *(f"{r.part(k):.2f}" for k, r in (
            ("fixed", one), ("fixed", eight), ("views", one), ("views", eight),
            ("sums", eight))), f"{100 * one.part('fixed') / one.total:.1f} %"]))
    lines += ["", "## Reading", "", reading(results), "",
              "![frame time against lights](lights_bench.png)", ""]
    return "\n".join(lines)


def reading(results) -> str:
    """The tables' verdict in words, from the figures of this run."""
    def span(values, fmt):
        return f"{fmt.format(min(values))}–{fmt.format(max(values))}"

    devs = {m: fit(rows)[2] for m, rows in results.items()}
    worst = max(devs, key=devs.get)
    ratios = [rows[EIGHT].total / rows[0].total for rows in results.values()]
    # under 5 %: no more than the scatter of medians between runs on this shared machine
    verdict = ("within the timing noise: the frame grows linearly with the spots"
               if devs[worst] < 0.05 else "more than the timing noise: the growth is not linear")
    first = next(iter(results.values()))
    fixed = [rows[0].part("fixed") for rows in results.values()]
    share = [100 * rows[0].part("fixed") / rows[0].total for rows in results.values()]
    return (
        f"No spot count lies further from its method's least-squares line than "
        f"{100 * devs[worst]:.1f} % of that method's t(8) ({worst}), {verdict}; t(8)/t(1) = {span(ratios, '{:.2f}')}. Only the "
        f"G-buffer and the composite are fixed per frame ({span(fixed, '{:.1f}')} ms, "
        f"{span(share, '{:.1f}')} % of a one-spot frame); each view's RSM, direct light and "
        "indirect passes, and the sums that add its images to the others', come again per view. "
        f"A point light is {first[POINT].views} views and costs "
        f"{span([r[POINT].total / r[0].total for r in results.values()], '{:.1f}')}× a spot; "
        f"a directional light is {first[SUN].views} view and costs "
        f"{span([r[SUN].total / r[0].total for r in results.values()], '{:.2f}')}× a spot.")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=128, help="image side")
    ap.add_argument("--rsm", type=int, default=256, help="RSM side per spot")
    ap.add_argument("--frames", type=int, default=15, help="timed rounds")
    ap.add_argument("--warmup", type=int, default=3, help="rounds before timing")
    ap.add_argument("--methods", default=",".join(METHODS))
    args = ap.parse_args()
    gpu = get_gpu()
    scene = load_scene(ROOT / "scenes" / "cornell_box.json")
    configs = configurations(scene)
    methods = args.methods.split(",")
    machine = machine_line(gpu)  # before the run, so that its load figure is the others'
    prog = Progress(len(methods) * (args.warmup + args.frames))
    results = {m: time_method(gpu, scene, m, configs, RenderSettings(rsm_size=args.rsm),
                              args.size, args.frames, args.warmup, prog) for m in methods}
    command = " ".join([".venv/bin/python tools/bench_lights.py", *sys.argv[1:]])
    text = markdown(results, [lb for lb, _ in configs], args, gpu, machine, command)
    print(text)
    out = ROOT / "docs" / "lights_bench.md"
    out.write_text(text)
    chart(results, out.with_suffix(".png"), machine)


if __name__ == "__main__":
    main()
