#!/usr/bin/env python3
"""The temporal average under a moving camera: per method, how much the indirect image changes
per frame of a pan and how far its last frame is from the reference, with the average following
the camera (--temporal-follow-camera on), shortened by the camera's motion (off) and without an
average (one frame).

    .venv/bin/python tools/camera_motion.py                # Cornell box, 96², ~4 min on lavapipe
    .venv/bin/python tools/camera_motion.py --scene glossy --size 64
    .venv/bin/python tools/camera_motion.py --quick       # one pan, one orbit, 6 frames each

Motions, each from a still start (8 still frames fill the history): pans, the camera turning
about its eye by 0.4, 1 and 2.5 pixels per frame at the image's centre, 12 frames; orbits, the
eye circling the target about the up axis by 0.5° and 2° per frame, 16 frames.

- flicker (pans): the mean over the last 8 frames of mean_px |I_t(x) − I_{t−m}(x + m k)| / mean I,
  over the m frames in which the pan of k pixels per frame covers a whole number of pixels
  (m = 5 at 0.4 px, 1 at 1 px, 2 at 2.5 px), so that no frame is resampled: a frame shifted by a
  fraction of a pixel is interpolated, hence blurred, and the change against it rewards a blurred
  image (measured before: VSGL at 0.4 px per frame 0.0055 one frame, 0.0036 with the camera's
  motion shortening a bilinearly reprojected average). A method whose estimate at a surface point
  does not depend on the pixel grid (VSGL without visibility) shows this metric's own floor.
- relMSE: the last frame against a --spp reference at the last view (vsgl_wgpu.truth.metrics).

Writes docs/camera_motion.md and docs/camera_motion.png (the last frame of the fastest pan:
one frame, following, reference).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sweep import ROOT, Progress, exposure_for, machine_line, tonemap  # noqa: E402

from vsgl_wgpu.core.device import get_gpu  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings  # noqa: E402
from vsgl_wgpu.frame.temporal import TemporalSettings  # noqa: E402
from vsgl_wgpu.scene.loader import Camera, load_scene  # noqa: E402
from vsgl_wgpu.truth.metrics import relmse, silhouette_mask  # noqa: E402
from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings  # noqa: E402

PANS = (0.4, 1.0, 2.5)  # pixels per frame
ORBITS = (0.5, 2.0)  # degrees per frame
PAN_FRAMES, ORBIT_FRAMES, STILL_FRAMES, FLICKER_FRAMES = 12, 16, 8, 8
MODES = ("on", "off", "one frame")


def variants() -> dict[str, tuple[str, RenderSettings]]:
    base = RenderSettings()
    return {"rsm": ("rsm", base), "ism": ("ism", base), "vsgl": ("vsgl", base),
            "vsgl+ism": ("vsgl", dataclasses.replace(
                base, vsgl=dataclasses.replace(base.vsgl, visibility="ism")))}


def panned(cam: Camera, pixels: float, height: int) -> Camera:
    """`cam` turned about its eye to the right by `pixels` pixels at the image's centre."""
    r, _, f = cam.basis()
    a = pixels * math.atan(2 * math.tan(math.radians(cam.fov_y_deg) / 2) / height)
    d = float(np.linalg.norm(cam.target - cam.eye))
    return dataclasses.replace(cam, target=cam.eye + d * (math.cos(a) * f + math.sin(a) * r))


def orbited(cam: Camera, degrees: float) -> Camera:
    """The eye turned about the target around the up axis (Rodrigues)."""
    a, up = math.radians(degrees), cam.up / np.linalg.norm(cam.up)
    v = cam.eye - cam.target
    v = v * math.cos(a) + np.cross(up, v) * math.sin(a) + up * np.dot(up, v) * (1 - math.cos(a))
    return dataclasses.replace(cam, eye=cam.target + v)


def shifted_change(prev: np.ndarray, cur: np.ndarray, mask: np.ndarray, k: float) -> float:
    """mean |cur(x) − prev(x + k)| / mean prev over pixels covered in both."""
    i, fr = int(k), k - int(k)
    n = prev.shape[1] - i - 1
    moved = (1 - fr) * prev[:, i:i + n] + fr * prev[:, i + 1:i + 1 + n]
    both = mask[:, :n] & mask[:, i:i + n] & mask[:, i + 1:i + 1 + n]
    return float(np.abs(cur[:, :n] - moved)[both].mean() / prev[mask].mean())


def whole_pixel_frames(pixels_per_frame: float) -> int:
    """The fewest frames m (≤ 10) in which a pan covers a whole number of pixels."""
    return next((m for m in range(1, 11)
                 if abs(m * pixels_per_frame - round(m * pixels_per_frame)) < 1e-6), 1)


def pan_flicker(images: list[np.ndarray], mask: np.ndarray, pixels_per_frame: float) -> float:
    """The docstring's flicker over the last FLICKER_FRAMES frames of a pan from a still start
    (images[0]): pairs m frames apart, both moving."""
    m = whole_pixel_frames(pixels_per_frame)
    sums = [im.sum(-1) for im in images]
    ends = range(max(m + 1, len(sums) - FLICKER_FRAMES), len(sums))
    return float(np.mean([shifted_change(sums[t - m], sums[t], mask, round(m * pixels_per_frame))
                          for t in ends]))


def run(gpu, scene, size, method, settings, cameras, mode):
    """The indirect images (channels summed) of a walk through `cameras` and the last frame."""
    t = TemporalSettings(frames=1) if mode == "one frame" else TemporalSettings(follow_camera=mode)
    r = Renderer(gpu, scene, *size, method, dataclasses.replace(settings, temporal=t))
    images = []
    for i, cam in enumerate(cameras):
        r.set_camera(cam)
        for _ in range(STILL_FRAMES if i == 0 else 1):
            r.frame()
        images.append(r.images().indirect.copy())
    mask = silhouette_mask(r.graph.read_texture("gbuffer.position"),
                           r.graph.read_texture("gbuffer.normal"))
    return images, mask


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default="cornell_box")
    ap.add_argument("--size", type=int, default=96)
    ap.add_argument("--spp", type=int, default=128, help="reference samples per pixel")
    ap.add_argument("--methods", default=",".join(variants()))
    ap.add_argument("--out", default=str(ROOT / "docs" / "camera_motion.md"))
    ap.add_argument("--quick", action="store_true",
                    help="a pan by 1 px and an orbit by 2° per frame, 6 frames each")
    args = ap.parse_args()
    gpu = get_gpu()
    path = ROOT / "scenes" / (args.scene if args.scene.endswith(".json") else args.scene + ".json")
    scene = load_scene(path)
    size = (args.size, args.size)
    chosen = {k: v for k, v in variants().items() if k in args.methods.split(",")}
    pans, orbits = ((1.0,), (2.0,)) if args.quick else (PANS, ORBITS)
    pan_frames, orbit_frames = (6, 6) if args.quick else (PAN_FRAMES, ORBIT_FRAMES)
    motions = [("pan", k, [panned(scene.camera, i * k, args.size) for i in range(pan_frames)])
               for k in pans]
    motions += [("orbit", d, [orbited(scene.camera, i * d) for i in range(orbit_frames)])
                for d in orbits]
    progress = Progress(len(motions) * (1 + len(chosen) * len(MODES)))
    rows, strip = [], None
    for kind, speed, cameras in motions:
        view = dataclasses.replace(scene, camera=cameras[-1])
        ref = ReferenceRenderer(gpu, view, *size, ReferenceSettings(spp=args.spp, seed=3)).render()
        progress.step(f"reference {kind} {speed}")
        for name, (method, settings) in chosen.items():
            got = {}
            for mode in MODES:
                images, mask = run(gpu, scene, size, method, settings, cameras, mode)
                flicker = float("nan")
                if kind == "pan":
                    flicker = pan_flicker(images, mask, speed)
                got[mode] = (flicker, relmse(images[-1], ref.indirect, mask))
                if kind == "pan" and speed == max(pans) and name == list(chosen)[-1]:
                    strip = strip or {}
                    strip[mode] = images[-1]
                    strip["reference"], strip["mask"] = ref.indirect, mask
                progress.step(f"{name} {kind} {speed} {mode}")
            rows.append((kind, speed, name, got))
    write(args, gpu, rows, strip, list(chosen)[-1], max(pans))


def write(args, gpu, rows, strip, shown: str, pan: float) -> None:
    unit = {"pan": "px/frame", "orbit": "°/frame"}
    lines = ["# The temporal average under a moving camera", "",
             f"Written by `tools/camera_motion.py --scene {args.scene} --size {args.size} "
             f"--spp {args.spp}` ({machine_line(gpu)}). Definitions in the tool's "
             "docstring: flicker is the change of a pan's frame against the frame m earlier, "
             "shifted by the whole pixels it panned since; relMSE is the last frame's against "
             "the reference at its view. "
             "`on`: the average follows the camera (diffuse pixels keep their reprojected "
             "history, clipped to the frame's range); `off`: the camera's motion shortens every "
             "pixel's average; `one frame`: no average. `auto`, the default, is `on` for RSM, "
             "ISM and VSGL with visibility (their estimates depend on the pixel grid) and `off` "
             "for VSGL.", "",
             "| motion | method | flicker on | off | one frame | relMSE on | off | one frame | "
             "on / one frame |", "|---|---|---|---|---|---|---|---|---|"]
    for kind, speed, name, got in rows:
        f = [("—" if math.isnan(got[m][0]) else f"{got[m][0]:.4f}") for m in MODES]
        e = [got[m][1] for m in MODES]
        lines.append(f"| {kind} {speed:g} {unit[kind]} | {name} | " + " | ".join(f) + " | "
                     + " | ".join(f"{x:.5f}" for x in e) + f" | {e[0] / e[2]:.2f} |")
    lines.append("")
    if strip:
        import imageio.v3 as iio

        exposure = exposure_for(strip["reference"], strip["mask"])
        tiles = [tonemap(strip[k], exposure) for k in ("one frame", "on", "reference")]
        png = Path(args.out).with_suffix(".png")
        strip_px = np.kron(np.concatenate(tiles, axis=1), np.ones((3, 3, 1)))  # 3× nearest
        iio.imwrite(png, (strip_px * 255).round().astype(np.uint8))
        lines += [f"![last frame of the {pan:g} px/frame pan]({png.name})", "",
                  f"{shown}, the last frame of the {pan:g}-pixel-per-frame pan: one frame, the "
                  "average following the camera, the reference.", ""]
    Path(args.out).write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
