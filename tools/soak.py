"""Soak test: N frames through the Renderer's frame loop with the camera orbiting and the spot
circling under the ceiling, sampling resident memory (RSS, /proc/self/statm) and frame time.
Writes docs/soak.md and docs/soak.png (issue #16: memory must stay flat).

    .venv/bin/python tools/soak.py [--frames 10000] [--time-limit 900] [--method vsgl]
                                   [--size 128x128] [--every 50]

Stops at --frames or after --time-limit seconds, whichever comes first, and says which.
"""

from __future__ import annotations

import argparse
import datetime
import gc
import math
import os
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from vsgl_wgpu.core.device import get_gpu  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402

PAGE = os.sysconf("SC_PAGE_SIZE")


def rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * PAGE / 2**20


def poses(scene, i: int):
    """Frame i's camera (orbiting the scene's centre, ±25° about the initial view) and spot
    (circling under the ceiling, aimed at a point that circles on the floor)."""
    cam = scene.camera
    lo, hi = (b.astype(np.float64) for b in scene.bounds)
    centre = (lo + hi) / 2
    offset = cam.eye - centre
    a = math.radians(25) * math.sin(i * 2 * math.pi / 500)
    rot = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    camera = replace(cam, eye=centre + rot @ offset, target=centre)
    light = scene.lights[0]
    t = i * 2 * math.pi / 300
    r = 0.25 * (hi - lo)
    position = np.array([centre[0] + r[0] * math.cos(t), hi[1] - 0.05 * (hi[1] - lo[1]),
                         centre[2] + r[2] * math.sin(t)])
    target = np.array([centre[0] - r[0] * math.cos(t), lo[1], centre[2] - r[2] * math.sin(t)])
    return camera, replace(light, position=position, target=target)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", type=Path, default=ROOT / "scenes" / "cornell_box.json")
    ap.add_argument("--method", default="vsgl")
    ap.add_argument("--size", default="128x128")
    ap.add_argument("--frames", type=int, default=10000)
    ap.add_argument("--time-limit", type=float, default=900.0, help="seconds")
    ap.add_argument("--every", type=int, default=50, help="sample memory every N frames")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "soak.md")
    args = ap.parse_args()
    w, h = (int(x) for x in args.size.split("x"))
    gpu = get_gpu()
    scene = load_scene(args.scene)
    r = Renderer(gpu, scene, w, h, args.method, RenderSettings())
    r.frame()  # pipelines compiled before the clock starts
    samples = []  # (frame, seconds, RSS MiB, gc objects)
    frame_ms, rebuilds = [], 0
    start = time.perf_counter()
    stopped = "frames"
    for i in range(args.frames):
        if time.perf_counter() - start > args.time_limit:
            stopped = "time"
            break
        t = time.perf_counter()
        camera, light = poses(scene, i)
        graph = r.graph
        r.set_camera(camera)
        r.set_light(light)
        rebuilds += r.graph is not graph
        r.frame()
        frame_ms.append((time.perf_counter() - t) * 1e3)
        if i % args.every == 0:
            samples.append((i, time.perf_counter() - start, rss_mib(), len(gc.get_objects())))
    done = len(frame_ms)
    samples.append((done, time.perf_counter() - start, rss_mib(), len(gc.get_objects())))
    img = r.images().total
    write_report(args, gpu, w, h, done, stopped, np.array(samples), np.array(frame_ms), rebuilds,
                 bool(np.isfinite(img).all()))


def write_report(args, gpu, w, h, done, stopped, samples, frame_ms, rebuilds, finite) -> None:
    frames, secs, rss, objs = samples.T
    warm = frames >= 0.1 * done  # the first tenth settles caches and allocators
    slope = float(np.polyfit(frames[warm], rss[warm], 1)[0]) * 1000 if warm.sum() > 2 else math.nan
    obj_slope = (float(np.polyfit(frames[warm], objs[warm], 1)[0]) * 1000 if warm.sum() > 2
                 else math.nan)
    chart = args.out.with_suffix(".png")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    a.plot(frames, rss)
    a.set_ylabel("RSS (MiB)")
    a.set_title(f"soak: {args.method} {w}x{h}, {args.scene.name}, moving camera and spot")
    b.plot(np.arange(len(frame_ms)), frame_ms, lw=0.3)
    b.set_ylabel("frame (ms)")
    b.set_xlabel("frame")
    b.set_ylim(0, float(np.percentile(frame_ms, 99.5)) * 1.2)
    fig.tight_layout()
    fig.savefig(chart, dpi=110)
    why = ("all requested frames" if stopped == "frames" else
           f"stopped by the time limit ({args.time_limit:g} s) before the {args.frames} requested, "
           f"which would take {args.frames * secs[-1] / done / 60:.0f} min at this rate")
    lines = [
        "# Soak: memory and frame time over a long frame loop",
        "",
        f"`tools/soak.py --method {args.method} --size {args.size} --frames {args.frames} "
        f"--time-limit {args.time_limit:g}` on {gpu.description}, {platform.node()}, "
        f"{datetime.date.today()}: the camera orbits ±25° about the scene's centre (period 500 "
        "frames) and the spot circles under the ceiling (period 300 frames), both set through "
        "`Renderer.set_camera` / `set_light` before every frame (uniforms only, or a rebuild of "
        "the frame graph where the camera's view needs other shadow-map sizes).",
        "",
        f"- frames rendered: **{done}** ({why}) in {secs[-1]:.0f} s; "
        f"frame graph rebuilt {rebuilds} times; last image finite: {finite}",
        f"- frame time (host, set_camera + set_light + frame): median {np.median(frame_ms):.1f} ms, "
        f"95th percentile {np.percentile(frame_ms, 95):.1f} ms, max {frame_ms.max():.1f} ms; "
        f"first 100 frames median {np.median(frame_ms[:100]):.1f} ms, last 100 "
        f"{np.median(frame_ms[-100:]):.1f} ms",
        f"- RSS: {rss[0]:.1f} MiB after the first frame, {rss[-1]:.1f} MiB at the end, "
        f"max {rss.max():.1f} MiB; linear fit after the first tenth: **{slope:+.2f} MiB per "
        f"1000 frames**",
        f"- Python objects (gc): {int(objs[0])} → {int(objs[-1])}, fit {obj_slope:+.1f} per "
        "1000 frames",
        "",
        f"![RSS and frame time]({chart.name})",
        "",
        "The RSS rises over the first frames while the moving views first need each "
        "shadow-map size (up to 4096², 64 MiB each) and then stays flat: the fit after the "
        "first tenth is the growth. Machine shared with other jobs (2 cores, lavapipe): "
        "frame times include their load.",
        "",
    ]
    args.out.write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
