"""A frame loop: one Renderer, the spot swung across the room frame by frame (uniform updates
only, the frame graph is built once), every frame's total picture side by side in one PNG.

    python examples/moving_light.py [--frames 8] [--size 160x120] [--out out/moving_light.png]
"""

import argparse
import dataclasses
import math
from pathlib import Path

import numpy as np

import vsgl_wgpu


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--frames", type=int, default=8)
    p.add_argument("--size", default="160x120")
    p.add_argument("--out", type=Path, default=Path("out/moving_light.png"))
    args = p.parse_args(argv)
    w, h = map(int, args.size.split("x"))

    renderer = vsgl_wgpu.Renderer("cornell_box.json", method="vsgl", size=(w, h), rsm_size=128)
    spot = renderer.scene.lights[0]
    totals, pictures = [], []
    for i in range(args.frames):
        # aim the spot around a circle on the floor, 0.15 m about its original target
        a = 2 * math.pi * i / args.frames
        target = spot.target + 0.15 * np.array([math.cos(a), 0.0, math.sin(a)])
        renderer.set_light(dataclasses.replace(spot, target=target))
        result = renderer.render()
        totals.append(result.total)
        pictures.append(result.png(exposure=2.0, tonemap="aces"))
        print(f"frame {i}: {result.frame_ms:.1f} ms, mean radiance {result.total.mean():.4f}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    import imageio.v3 as iio

    iio.imwrite(args.out, np.concatenate(pictures, axis=1))
    np.save(args.out.with_suffix(".npy"), np.stack(totals))  # the linear frames, for checking
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
