"""Render a scene with one method and save its picture: the API's one call.

    python examples/render_png.py [SCENE] [--method vsgl] [--size 256x256] [--out out/example]
"""

import argparse
from pathlib import Path

import vsgl_wgpu


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("scene", nargs="?", default="cornell_box.json",
                   help="a scene file, or the name of a shipped one (default cornell_box.json)")
    p.add_argument("--method", default="vsgl")
    p.add_argument("--size", default="256x256")
    p.add_argument("--out", type=Path, default=Path("out/example"))
    args = p.parse_args(argv)
    w, h = map(int, args.size.split("x"))

    result = vsgl_wgpu.render(args.scene, method=args.method, size=(w, h), rsm_size=256)
    result.save(args.out, exposure="auto", tonemap="agx")  # .npy floats + tone-mapped .png
    slowest = max(result.timings, key=result.timings.get) if result.timings else "-"
    print(f"{args.method} {w}x{h}: mean radiance {result.total.mean():.4f}, frame "
          f"{result.frame_ms:.1f} ms (slowest pass: {slowest}); wrote {args.out}/total.png")


if __name__ == "__main__":
    main()
