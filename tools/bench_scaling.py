"""Cost against work: frame time (GPU timestamps, median) of every method against pixels, lights,
VSGL count and triangles, with the log-log slope of each series and of each of its passes;
writes docs/scaling.md, docs/scaling.json and docs/scaling.png.

    .venv/bin/python tools/bench_scaling.py [--quick] [--frames 3] [--warmup 1]

Series (Cornell box, default RenderSettings, 128² where pixels are not the axis):
  pixels     64² … 512², one spot
  lights     1, 2, 4, 8 spots (its own and more on a ring under the ceiling)
  VSGL count 64 … 4096 (vsgl and vsgl+ism; the latter only while its visibility atlas fits
             WebGPU's 128 MiB binding)
  triangles  an icosphere of 20·4^s triangles, s = 3 … 8 (1.3 k … 1.3 M), in the box
A series' configurations are all built first and then timed in rounds of one frame each
(bench_common.time_frames), so that a shared machine's load falls on every point alike.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# run as a script, tools/ is on the path; bench_common puts the repository root there too
from bench_common import (  # noqa: E402
    ROOT,
    Variant,
    cornell_doc,
    load_doc,
    ring_spots,
    sphere_mesh,
    time_frames,
    variants,
)
from sweep import machine_line  # noqa: E402

from vsgl_wgpu.core.device import get_gpu  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer  # noqa: E402
from vsgl_wgpu.scene.loader import Scene  # noqa: E402
from vsgl_wgpu.truth.evaluate import bench_header, markdown_row  # noqa: E402

SIDE = 128
# a pass scales with the axis if its own slope is at least this; below it, its cost is (mostly)
# fixed in that axis
SCALING = 0.5
# passes under this share of the frame at every point are too small to fit on lavapipe's clock
NEGLIGIBLE = 0.02
SPHERE = {"centre": [0.2, 0.40, 0.15], "radius": 0.07}  # above the short block, clear of both


@dataclasses.dataclass(frozen=True)
class Axis:
    name: str
    unit: str  # the x value's meaning, for the tables and plots
    values: tuple[int, ...]
    methods: tuple[str, ...] | None = None  # variant labels; None: every method


def axes(quick: bool) -> list[Axis]:
    if quick:
        return [Axis("pixels", "pixels", tuple(s * s for s in (32, 64, 128))),
                Axis("lights", "spots", (1, 2, 4)),
                Axis("vsgl count", "--vsgl-count", (64, 256), ("vsgl", "vsgl+ism")),
                Axis("triangles", "triangles", (3, 4, 5))]
    return [Axis("pixels", "pixels", tuple(s * s for s in (64, 128, 256, 512))),
            Axis("lights", "spots", (1, 2, 4, 8)),
            Axis("vsgl count", "--vsgl-count", (64, 256, 1024, 4096), ("vsgl", "vsgl+ism")),
            Axis("triangles", "triangles", (3, 4, 5, 6, 7, 8))]


@dataclasses.dataclass
class Point:
    """One point of an axis: its work measure x and what it changes."""

    x: int
    scene: Scene
    side: int = SIDE
    vsgl_count: int | None = None

    def renderer(self, v: Variant) -> Renderer:
        settings = v.settings
        if self.vsgl_count is not None:
            settings = dataclasses.replace(settings, vsgl=dataclasses.replace(
                settings.vsgl, count=self.vsgl_count))
        return Renderer(get_gpu(), self.scene, self.side, self.side, v.method, settings)


def points(axis: Axis, tmp: Path) -> list[Point]:
    """The axis' points, its scenes loaded once for all methods (a million-triangle sphere takes
    seconds to write and read)."""
    base = cornell_doc()
    box = load_doc(base, tmp, "cornell")
    out = []
    for value in axis.values:
        if axis.name == "pixels":
            out.append(Point(value, box, side=math.isqrt(value)))
        elif axis.name == "lights":
            doc = {**base, "lights": base["lights"] + ring_spots(base, value - 1)}
            out.append(Point(value, load_doc(doc, tmp, f"spots{value}")))
        elif axis.name == "vsgl count":
            out.append(Point(value, box, vsgl_count=value))
        else:
            doc = {**base, "meshes": [*base["meshes"], sphere_mesh(tmp, value, **SPHERE)]}
            scene = load_doc(doc, tmp, f"sphere{value}")
            out.append(Point(len(scene.triangles), scene))
    return out


def measure_series(axis: Axis, pts: list[Point], v: Variant, frames: int, warmup: int) -> dict:
    xs, renderers, errors = [], [], {}
    for p in pts:
        try:
            renderers.append(p.renderer(v))
            xs.append(p.x)
        except Exception as exc:  # e.g. a visibility atlas beyond the binding limit
            errors[str(p.x)] = f"{type(exc).__name__}: {exc}"
    timings = time_frames(renderers, frames, warmup) if renderers else []
    return {"axis": axis.name, "unit": axis.unit, "variant": v.label, "x": xs,
            "timings": [t.as_dict() for t in timings], "errors": errors}


# --- analysis ------------------------------------------------------------------------------------

def loglog_slope(x, t) -> float | None:
    """Least-squares slope of log t against log x over the points with t > 0 (None below 2)."""
    x, t = np.asarray(x, float), np.asarray(t, float)
    keep = t > 0
    if keep.sum() < 2:
        return None
    return float(np.polyfit(np.log(x[keep]), np.log(t[keep]), 1)[0])


def summarise(series: dict) -> dict:
    """The frame's slope; each pass's slope and share of the frame at the first and last point;
    the passes that scale (slope ≥ SCALING) summed and fitted; the rest listed."""
    xs, rows = series["x"], series["timings"]
    frame = [r["gpu_ms"] for r in rows]
    # frame order, from the point with the most passes (the lights axis adds the views' sums)
    widest = max(rows, key=lambda r: len(r["grouped"]))["grouped"]
    names = list(dict.fromkeys([*widest, *(n for r in rows for n in r["grouped"])]))
    passes = {}
    for n in names:
        t = [r["grouped"].get(n, 0.0) for r in rows]
        share = [ti / f if f > 0 else 0.0 for ti, f in zip(t, frame)]
        passes[n] = {"slope": loglog_slope(xs, t), "first": share[0], "last": share[-1],
                     "negligible": max(share) < NEGLIGIBLE}
    scaling = [n for n, p in passes.items()
               if not p["negligible"] and p["slope"] is not None and p["slope"] >= SCALING]
    fixed = [n for n, p in passes.items() if not p["negligible"] and n not in scaling]
    part = [sum(r["grouped"].get(n, 0.0) for n in scaling) for r in rows]
    return {"frame_slope": loglog_slope(xs, frame), "passes": passes, "scaling": scaling,
            "fixed": fixed, "scaling_slope": loglog_slope(xs, part),
            "scaling_share": (part[0] / frame[0], part[-1] / frame[-1])}


# --- outputs -------------------------------------------------------------------------------------

def fmt_slope(s: float | None) -> str:
    return "—" if s is None else f"{s:.2f}"


def fmt_x(axis: str, x: int) -> str:
    if axis == "pixels":
        return f"{math.isqrt(x)}²"
    return f"{x / 1e6:.2f} M" if x >= 1e6 else f"{x / 1e3:.1f} k" if x >= 1e4 else str(x)


def span(values: list[float]) -> str:
    return f"{min(values):.2f}–{max(values):.2f}" if values else "—"


def reading(series: list[dict]) -> list[str]:
    """Per axis, in one line: the range of the scaling parts' and of the frames' slopes, and the
    fixed passes that weigh most at the first point (what flattens the frames)."""
    out = []
    for axis in dict.fromkeys(s["axis"] for s in series):
        sums = [summarise(s) for s in series if s["axis"] == axis]
        part = [a["scaling_slope"] for a in sums if a["scaling_slope"] is not None]
        frame = [a["frame_slope"] for a in sums if a["frame_slope"] is not None]
        heavy: dict[str, float] = {}
        for a in sums:
            for n in a["fixed"]:
                heavy[n] = max(heavy.get(n, 0.0), a["passes"][n]["first"])
        top = sorted(heavy, key=heavy.get, reverse=True)[:3]
        fixed = ", ".join(f"{n} (up to {heavy[n] * 100:.0f} %)" for n in top)
        out.append(f"- **{axis}**: the scaling parts' slopes {span(part)}, the frames' "
                   f"{span(frame)}"
                   + (f"; fixed in this axis and heaviest at the first point: {fixed}" if top
                      else ""))
    return out


def markdown(data: dict, gpu, command: str) -> str:
    lines = bench_header("Cost against work: frame time against pixels, lights, VSGL count and "
                         "triangles", gpu, data["frames"], command)
    lines += [f"- machine: {data['machine']}",
              f"- Cornell box, default RenderSettings, {SIDE}² where pixels are not the axis; "
              "frame = the GPU timestamps' frame time; passes repeated per light view summed",
              ""]
    if gpu.is_cpu:
        lines += [f"**These are lavapipe CPU times on {os.cpu_count()} shared cores** (other "
                  "jobs ran beside "
                  "this one): read ratios and slopes, not milliseconds. Lavapipe records a "
                  "pass-begin timestamp late once a render pass has run (WGPU_NOTES.md), so a "
                  "pass's time can land in its neighbour's: read per-pass slopes of adjacent "
                  "passes together.", ""]
    lines += [
        "## Slopes", "",
        f"Log-log least squares, t ∝ x^slope. A pass **scales** with the axis if its own slope "
        f"is ≥ {SCALING} (the *scaling part* is the sum of those, fitted again, with its share "
        "of the frame at the first → last point); the other passes are (mostly) fixed cost in "
        f"that axis, listed with their slope and their share at the first point. Passes under "
        f"{NEGLIGIBLE * 100:g} % of the frame everywhere are left out.", ""]
    done = [s for s in data["series"] if s["timings"]]
    lines += reading(done) + ["", "| axis | method | frame slope | scaling part: slope | its share "
                              "| passes that do not scale (slope, share at first point) |",
                              "|---|---|---|---|---|---|"]
    for s in done:
        a = summarise(s)
        fixed = ", ".join(f"{n} {fmt_slope(a['passes'][n]['slope'])} "
                          f"({a['passes'][n]['first'] * 100:.0f} %)" for n in a["fixed"])
        lines.append(markdown_row([
            s["axis"], s["variant"], fmt_slope(a["frame_slope"]), fmt_slope(a["scaling_slope"]),
            f"{a['scaling_share'][0] * 100:.0f} → {a['scaling_share'][1] * 100:.0f} %",
            fixed or "none"]))
    for axis in dict.fromkeys(s["axis"] for s in data["series"]):
        group = [s for s in data["series"] if s["axis"] == axis]
        xs = list(dict.fromkeys(x for s in group for x in s["x"]))
        lines += ["", f"## {axis} ({group[0]['unit']})", "",
                  "Frame ms:", "",
                  "| method | " + " | ".join(fmt_x(axis, x) for x in xs) + " |",
                  "|---|" + "---|" * len(xs)]
        for s in group:
            t = dict(zip(s["x"], s["timings"]))
            lines.append(markdown_row([s["variant"]] + [f"{t[x]['gpu_ms']:.2f}" if x in t else "—"
                                                        for x in xs]))
        lines += ["", "Slope per pass (share of the frame at the last point):", "",
                  "| pass | " + " | ".join(s["variant"] for s in group) + " |",
                  "|---|" + "---|" * len(group)]
        summaries = [summarise(s) if s["timings"] else None for s in group]
        names = list(dict.fromkeys(n for a in summaries if a for n in a["passes"]))
        for n in names:
            cells = []
            for a in summaries:
                p = a and a["passes"].get(n)
                cells.append("—" if not p else "negligible" if p["negligible"] else
                             f"{fmt_slope(p['slope'])} ({p['last'] * 100:.0f} %)")
            lines.append(markdown_row([n] + cells))
        for s in group:
            for x, err in s["errors"].items():
                lines.append(f"\n{s['variant']} at {fmt_x(axis, int(x))}: not built ({err})")
    return "\n".join(lines) + "\n"


def plot(data: dict, path: Path, note: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import ticker

    names = list(dict.fromkeys(s["axis"] for s in data["series"]))
    labels = list(dict.fromkeys(s["variant"] for s in data["series"]))
    colour = {lb: f"C{i}" for i, lb in enumerate(labels)}  # one colour per method throughout
    fig, axs = plt.subplots(2, (len(names) + 1) // 2, figsize=(10, 8), squeeze=False)
    for ax, name in zip(axs.flat, names):
        group = [s for s in data["series"] if s["axis"] == name and s["timings"]]
        for s in group:
            t = [r["gpu_ms"] for r in s["timings"]]
            ax.loglog(s["x"], t, "o-", ms=3, color=colour[s["variant"]],
                      label=f"{s['variant']} (slope {fmt_slope(loglog_slope(s['x'], t))})")
        if group:  # a slope-1 guide from the cheapest series' first point
            first = min(group, key=lambda s: s["timings"][0]["gpu_ms"])
            x = np.array([first["x"][0], first["x"][-1]], float)
            ax.loglog(x, first["timings"][0]["gpu_ms"] * x / x[0], "k:", lw=1, label="slope 1")
            ax.set_xticks(first["x"], [fmt_x(name, x) for x in first["x"]])
        ax.xaxis.set_minor_formatter(ticker.NullFormatter())
        ax.set_xlabel(group[0]["unit"] if group else name)
        ax.set_ylabel("frame ms (median)")
        ax.set_title(name)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    for ax in axs.flat[len(names):]:
        ax.set_visible(False)
    fig.suptitle(note, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer, smaller points and 2 frames")
    ap.add_argument("--frames", type=int, default=3, help="timed rounds")
    ap.add_argument("--warmup", type=int, default=1, help="rounds before timing")
    ap.add_argument("--out", type=Path, default=ROOT / "docs",
                    help="folder for scaling.md, scaling.json and scaling.png")
    a = ap.parse_args(argv)
    frames, warmup = (2, 1) if a.quick else (a.frames, a.warmup)
    gpu = get_gpu()
    machine = machine_line(gpu)  # before the run: its load figure is the other jobs'
    t0 = time.perf_counter()
    series = []
    with tempfile.TemporaryDirectory(prefix="bench_scaling-") as tmp:
        for axis in axes(a.quick):
            pts = points(axis, Path(tmp))
            for v in variants():
                if axis.methods is not None and v.label not in axis.methods:
                    continue
                s = measure_series(axis, pts, v, frames, warmup)
                series.append(s)
                times = ", ".join(f"{r['gpu_ms']:.1f}" for r in s["timings"])
                print(f"[{time.perf_counter() - t0:6.1f} s] {axis.name}, {v.label}: {times} ms"
                      + (f" ({len(s['errors'])} not built)" if s["errors"] else ""), flush=True)
    command = " ".join([".venv/bin/python tools/bench_scaling.py", *(argv or sys.argv[1:])])
    data = {"machine": machine, "frames": frames, "warmup": warmup, "series": series,
            "seconds": time.perf_counter() - t0}
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "scaling.json").write_text(json.dumps(data, indent=1) + "\n")
    (a.out / "scaling.md").write_text(markdown(data, gpu, command))
    plot(data, a.out / "scaling.png", machine + (" · lavapipe CPU time: ratios and slopes only"
                                                   if gpu.is_cpu else ""))
    print(f"wrote {a.out / 'scaling.md'}, .json, .png in {data['seconds']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
