"""Before/after per-pass table of two checkouts of the project, from one run: every method's frame
(Cornell box, defaults) in one checkout, then in the other, each in its own process (their own
shaders and Python), back to back so that both see the same machine load.

    .venv/bin/python tools/bench_compare.py BEFORE_CHECKOUT [AFTER_CHECKOUT] [--size 256] [--frames 7]

AFTER_CHECKOUT defaults to this one. Each checkout needs its own environment with the package
installed (`<checkout>/.venv`). Prints a markdown table per method: per-pass medians from GPU
timestamps, the frame's total and the Python time per frame. `--measure` is the per-checkout
step (JSON on stdout) that the comparison runs in each.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VARIANTS = ("direct", "rsm", "vsgl", "vsgl+ism", "ism")


def measure(root: Path, size: int, frames: int) -> dict:
    """Per-pass medians of every variant, rendered by the package found at `root`."""
    sys.path.insert(0, str(root))
    import numpy as np

    from vsgl_wgpu.core.device import get_gpu
    from vsgl_wgpu.frame.renderer import Renderer, RenderSettings
    from vsgl_wgpu.scene.loader import load_scene

    gpu = get_gpu()
    scene = load_scene(root / "scenes" / "cornell_box.json")
    base = RenderSettings()
    out = {}
    for label in VARIANTS:
        method, settings = label, base
        if label == "vsgl+ism":  # the settings field exists in both checkouts compared so far
            method = "vsgl"
            settings = dataclasses.replace(base, vsgl=dataclasses.replace(base.vsgl,
                                                                          visibility="ism"))
        r = Renderer(gpu, scene, size, size, method, settings)
        for _ in range(2):
            r.frame()
        runs = [r.frame() for _ in range(frames)]
        names = [p.name for p in runs[0].passes]
        row = {n: float(np.median([f.passes[i].ms for f in runs])) for i, n in enumerate(names)}
        row["gpu total"] = float(np.median([f.gpu_ms for f in runs]))
        row["python"] = float(np.median([f.encode_ms for f in runs]))
        out[label] = row
        del r
    return out


def table(before: dict, after: dict, size: int) -> str:
    lines = []
    for label in VARIANTS:
        b, a = before.get(label, {}), after.get(label, {})
        lines += [f"\n**{label}** ({size}², ms)\n", "| pass | before | after | before/after |",
                  "|---|---|---|---|"]
        for name in dict.fromkeys([*b, *a]):
            x, y = b.get(name), a.get(name)
            ratio = f"{x / y:.2f}×" if x and y else ""
            lines.append(f"| {name} | {'—' if x is None else f'{x:.2f}'} | "
                         f"{'—' if y is None else f'{y:.2f}'} | {ratio} |")
    return "\n".join(lines)


def run_in(checkout: Path, size: int, frames: int) -> dict:
    python = checkout / ".venv" / "bin" / "python"
    if not python.exists():
        sys.exit(f"bench_compare: {checkout} has no .venv (create one with the package installed)")
    done = subprocess.run([str(python), str(Path(__file__).resolve()), "--measure", str(checkout),
                           "--size", str(size), "--frames", str(frames)],
                          cwd=checkout, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        sys.exit(f"bench_compare: measuring {checkout} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path, nargs="?")
    ap.add_argument("after", type=Path, nargs="?", default=ROOT)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--frames", type=int, default=7)
    ap.add_argument("--measure", type=Path, metavar="CHECKOUT", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.measure is not None:
        print(json.dumps(measure(args.measure.resolve(), args.size, args.frames)))
        return
    if args.before is None:
        ap.error("give the checkout to compare against")
    before = run_in(args.before.resolve(), args.size, args.frames)
    print(f"measured {args.before}", file=sys.stderr)
    after = run_in(args.after.resolve(), args.size, args.frames)
    print(table(before, after, args.size))


if __name__ == "__main__":
    main()
