#!/usr/bin/env python3
"""Error at contacts and corners (issue #14): relMSE of the indirect image in the band within k
pixels of a crease (truth/metrics.py contact_band), less the reference's own noise there, for
ISM, VSGL with ISM visibility (against the reference WITH y→x visibility) and the paper's VSGL
(against the reference without it); the same outside the band for scale. Optionally writes
crops of the problem area next to the reference's.

    .venv/bin/python tools/contacts.py --size 96 --spp 256
    .venv/bin/python tools/contacts.py --size 256 --spp 64 --png docs/contacts/after.png
    .venv/bin/python tools/contacts.py --size 256 --spp 64 --ism-near none --vsgl-near none

`--foot` measures instead the light along the foot of the short block's front face, row by row,
in a close-up (FOOT_CAMERA, ~0.45 mm a pixel at 192 × 128; truth/metrics.py foot_profile): its
mean over the reference's and its ripple along the base, the dots a viewer sees there.

    .venv/bin/python tools/contacts.py --foot --spp 64 --vsgl-near patches --png docs/contacts/foot.png
    .venv/bin/python tools/contacts.py --foot --spp 64 --vsgl-count 16
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from vsgl_wgpu.core.device import get_gpu  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings  # noqa: E402
from vsgl_wgpu.methods.ism.settings import IsmSettings  # noqa: E402
from vsgl_wgpu.methods.vsgl.settings import VsglSettings  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth.metrics import (  # noqa: E402
    CONTACT_HEIGHTS, contact_band, foot_profile, light_by_height, noise_relmse, relmse,
    silhouette_mask)
from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings  # noqa: E402

# label, method, settings, which reference image it is measured against
CASES = (("ism", "ism", {"ism": IsmSettings()}, "indirect"),
         ("vsgl+ism", "vsgl", {"vsgl": VsglSettings(visibility="ism")}, "indirect"),
         ("vsgl", "vsgl", {"vsgl": VsglSettings()}, "indirect_novis"))
NEAR = VsglSettings().near  # VSGL's near field by default


def _rendered(gpu, scene, width: int, height: int, method: str, extra: dict, rsm_size: int,
              near: str, ism_near: str | None = None):
    """One frame of a CASES entry's method and settings, VSGL's near field `near` (and ISM's
    `ism_near` if given): its indirect image and G-buffer positions and normals."""
    if "vsgl" in extra:
        extra = {"vsgl": dataclasses.replace(extra["vsgl"], near=near)}
    if "ism" in extra and ism_near is not None:
        extra = {"ism": dataclasses.replace(extra["ism"], near=ism_near)}
    r = Renderer(gpu, scene, width, height, method, RenderSettings(rsm_size=rsm_size, **extra))
    r.frame()
    return (r.images().indirect, r.graph.read_texture("gbuffer.position"),
            r.graph.read_texture("gbuffer.normal"))


def measure(gpu, scene, size: int, spp: int, k: int, rsm_size: int = 256, near: str = NEAR,
            ism_near: str = "gather", cases=CASES):
    """{label: (band excess relMSE, outside excess relMSE)}, the band, the images, and
    {label: its light over the reference's on upright faces by height above the floor}
    (metrics.light_by_height, bands CONTACT_HEIGHTS). `near`: VSGL's near field, `ism_near`
    ISM's; `cases`: some of CASES."""
    ref = ReferenceRenderer(gpu, scene, size, size, ReferenceSettings(spp=spp, seed=5)).render()
    out, images, heights = {}, {"reference": ref.indirect}, {}
    band = None
    for label, method, extra, against in cases:
        img, pos, nrm = _rendered(gpu, scene, size, size, method, extra, rsm_size, near, ism_near)
        band = contact_band(pos, nrm, scene.camera.eye, scene.camera.fov_y_deg, k)
        rest = silhouette_mask(pos, nrm) & ~band
        target, var = getattr(ref, against), ref.variance[against]
        out[label] = tuple(relmse(img, target, m) - noise_relmse(var, target, m)
                           for m in (band, rest))
        heights[label] = light_by_height(img, target, pos, nrm, silhouette_mask(pos, nrm))
        images[label] = img
    return out, band, images, heights


# 15 cm from the Cornell short block's front face, looking down at its base from 3.5 cm up
FOOT_CAMERA = {"eye": (0.20, 0.035, -0.06), "target": (0.21, 0.012, 0.09), "fov_y_deg": 22.0}
FOOT_ROWS = (1, 2, 3, 4, 5)


def measure_foot(gpu, scene, width: int = 192, height: int = 128, spp: int = 64,
                 cases=CASES, rsm_size: int = 512, near: str = NEAR):
    """{label: (means, ripples)} of metrics.foot_profile at rows FOOT_ROWS in the FOOT_CAMERA
    close-up (each method against the reference its CASES entry names), and the images; the
    RSM at the renderer's default size, VSGL's near field `near`."""
    cam = dataclasses.replace(scene.camera, eye=np.array(FOOT_CAMERA["eye"]),
                              target=np.array(FOOT_CAMERA["target"]),
                              fov_y_deg=FOOT_CAMERA["fov_y_deg"])
    scene = dataclasses.replace(scene, camera=cam)
    ref = ReferenceRenderer(gpu, scene, width, height, ReferenceSettings(spp=spp, seed=5)).render()
    out, images = {}, {"reference": ref.indirect, "reference_novis": ref.indirect_novis}
    for label, method, extra, against in cases:
        img, pos, nrm = _rendered(gpu, scene, width, height, method, extra, rsm_size, near)
        out[label] = foot_profile(img, getattr(ref, against), pos, nrm, FOOT_ROWS)
        images[label] = img
    return out, images


def _tone(img: np.ndarray, scale: float) -> np.ndarray:
    return (np.clip(img[..., :3] / scale, 0, 1) ** (1 / 2.2) * 255).astype(np.uint8)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "cornell_box.json"))
    ap.add_argument("--size", type=int, default=96)
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--k", type=int, default=4, help="band half-width in pixels")
    ap.add_argument("--png", help="write reference | ism | vsgl+ism | vsgl, lower half, here")
    ap.add_argument("--vsgl-near", choices=("deep", "refine", "patches", "none"), default=NEAR,
                    help="the VSGL near field (VsglSettings.near)")
    ap.add_argument("--ism-near", choices=("gather", "none"), default="gather",
                    help="the ISM near field (IsmSettings.near)")
    ap.add_argument("--foot", action="store_true",
                    help="the foot of the short block's face in a close-up instead (192 × 128)")
    ap.add_argument("--vsgl-count", type=int, help="VSGL's --vsgl-count (default: its default)")
    ap.add_argument("--rsm-size", type=int, help="RSM size (default: 256; --foot: 512)")
    args = ap.parse_args()
    scene = load_scene(Path(args.scene))
    if args.foot:
        foot(scene, args)
        return
    out, band, images, heights = measure(get_gpu(), scene, args.size, args.spp, args.k,
                                        args.rsm_size or 256, near=args.vsgl_near,
                                        ism_near=args.ism_near, cases=_cases(args))
    print(f"band: {band.mean():.1%} of the pixels (k = {args.k})")
    for label, (b, o) in out.items():
        print(f"{label:9s} relMSE − noise: band {b:.4f}  outside {o:.4f}")
    cm = [f"{lo * 100:g}-{hi * 100:g}" for lo, hi in zip(CONTACT_HEIGHTS[:-1], CONTACT_HEIGHTS[1:])]
    print("light over the reference's on upright faces, by height above the floor (cm):",
          " | ".join(cm))
    for label, ratios in heights.items():
        print(f"{label:9s} " + " | ".join(f"{v:.3f}" for v in ratios))
    if args.png:
        from PIL import Image

        scale = np.percentile(images["reference"], 99)
        half = args.size // 2
        row = np.concatenate([_tone(images[n][half:], scale)
                              for n in ("reference", "ism", "vsgl+ism", "vsgl")], 1)
        Path(args.png).parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(row).save(args.png)


def _cases(args):
    """CASES with the VSGL cases at --vsgl-count, if given."""
    if args.vsgl_count is None:
        return CASES
    return tuple((label, method, {"vsgl": dataclasses.replace(extra["vsgl"], count=args.vsgl_count)}
                  if "vsgl" in extra else extra, against)
                 for label, method, extra, against in CASES)


def foot(scene, args) -> None:
    out, images = measure_foot(get_gpu(), scene, spp=args.spp, cases=_cases(args),
                               rsm_size=args.rsm_size or 512, near=args.vsgl_near)
    print("the foot of the short block's front face, rows up from the floor (~0.45 mm each):",
          " | ".join(str(k) for k in FOOT_ROWS))
    for label, (means, ripples) in out.items():
        print(f"{label:9s} mean " + " | ".join(f"{v:.3f}" for v in means)
              + "   ripple " + " | ".join(f"{v:.3f}" for v in ripples))
    if args.png:
        from PIL import Image

        scale = np.percentile(images["reference_novis"], 99) * 1.2
        rows = [np.repeat(np.repeat(_tone(images[n][64:], scale), 2, 0), 2, 1)
                for n in ("reference", "ism", "vsgl+ism", "vsgl")]
        Path(args.png).parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(np.concatenate(rows, 0)).save(args.png)


if __name__ == "__main__":
    main()
