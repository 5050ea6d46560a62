"""Command line: `python -m vsgl_wgpu render SCENE.json --method direct --out DIR`."""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

import numpy as np

from ..core import settings as settings_mod
from ..core.errors import UserError
from .demo import add_demo_parser, cmd_demo
from .scene_arg import add_scene_arguments, load_scene_arg

SIZE = re.compile(r"^(\d+)x(\d+)$")


def _size(text: str) -> tuple[int, int]:
    m = SIZE.match(text)
    if not m:
        raise argparse.ArgumentTypeError(f"size must be WxH (e.g. 256x256), got {text!r}")
    return int(m.group(1)), int(m.group(2))


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line (the usage block is in --help)."""

    def error(self, message: str):
        self.exit(2, f"error: {self.prog}: {message} (see --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from ..core.device import add_device_arguments
    from ..frame.renderer import RenderSettings
    from ..methods.registry import METHODS

    parser = _Parser(
        prog="python -m vsgl_wgpu",
        description="One-bounce global illumination (RSM, VSGL, ISM) with wgpu: offscreen renders.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser(
        "render",
        help="render a scene offscreen to float images and a PNG",
        description="Render SCENE (JSON, see CONVENTIONS.md) and write DIR/{direct,indirect,total}"
        ".npy and .exr (float32 H×W×3 linear radiance, row 0 at the top) and DIR/total.png.",
    )
    r.add_argument("scene", type=Path, help="scene file: JSON (docs/scenes.md) or glTF 2.0 "
                   "(.gltf, .glb), or the name of a shipped scene (e.g. cornell_box.json)")
    r.add_argument("--camera", default=None, metavar="NAME",
                   help="glTF scenes: the camera (or camera node) of this name (default the first)")
    add_scene_arguments(r)
    r.add_argument("--method", default="direct", choices=METHODS + ("reference",),
                   help="lighting method (default direct: no indirect light); 'reference' is the "
                   "progressive one-bounce ground truth, which also writes indirect_novis")
    r.add_argument("--out", type=Path, required=True, help="output directory (created)")
    r.add_argument("--size", type=_size, default=None,
                   help="image size WxH (default: the scene's render size, else 256x256)")
    r.add_argument("--timings", action="store_true",
                   help="render extra frames and print the median GPU time of every pass")
    add_device_arguments(r)
    settings_mod.add_arguments(r, RenderSettings)
    from .tonemap import add_display_arguments
    add_display_arguments(r)
    from .budget import add_budget_arguments
    add_budget_arguments(r)
    ref = r.add_argument_group("reference (--method reference): stops at the first limit reached")
    ref.add_argument("--spp", type=int, default=None,
                     help="samples per pixel (default 256 unless --time-limit/--target-error)")
    ref.add_argument("--time-limit", type=settings_mod.finite_float, default=None, metavar="S",
                     help="stop after S seconds")
    ref.add_argument("--target-error", type=settings_mod.finite_float, default=None, metavar="E",
                     help="stop when the indirect image's estimated relative error is below E "
                     "(sqrt of its expected relMSE)")
    ref.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    add_demo_parser(sub)
    return parser


def cmd_render(args: argparse.Namespace) -> int:
    from ..core.device import gpu_from_arguments
    from ..frame.renderer import Renderer, RenderSettings
    from .images import save_radiance

    check_out(args.out)
    scene = load_scene_arg(args)
    width, height = args.size or (scene.width, scene.height)
    from .tonemap import display_from_arguments
    display = display_from_arguments(args)
    gpu = gpu_from_arguments(args)
    if args.method == "reference":
        args.exposure, args.tonemap = display
        return render_reference(args, gpu, scene, width, height)
    settings = settings_mod.from_arguments(args, RenderSettings)
    from .budget import apply_cli
    args.method, settings = apply_cli(args, scene, gpu, width, height, settings)
    renderer = Renderer(gpu, scene, width, height, args.method, settings)
    renderer.frame()
    images = renderer.images()
    written = save_radiance(
        args.out,
        {"direct": images.direct, "indirect": images.indirect, "total": images.total},
        # the GPU's own picture where it is the one asked for (clamp at a fixed exposure)
        images.display if display == (settings.exposure, "clamp") else None,
        exposure=display[0], operator=display[1],
    )
    print(f"{args.method} {width}x{height} on {gpu.description}: wrote "
          + ", ".join(p.name for p in written) + f" to {args.out}")
    report_refined(renderer, args.out)
    if args.timings:
        frames = [renderer.frame() for _ in range(10)]
        names = [p.name for p in frames[0].passes]
        source = "GPU timestamps" if frames[0].gpu_ms is not None else "host clock, whole frame"
        print(f"median over {len(frames)} frames ({source}):")
        for i, name in enumerate(names):
            print(f"  {name:<12} {np.median([f.passes[i].ms for f in frames]):8.3f} ms")
        if frames[0].gpu_ms is not None:
            print(f"  {'gpu total':<12} {np.median([f.gpu_ms for f in frames]):8.3f} ms")
        print(f"  {'host frame':<12} {np.median([f.host_ms for f in frames]):8.3f} ms")
        print(f"  {'python':<12} {np.median([f.encode_ms for f in frames]):8.3f} ms (uniforms + encode)")
        print(f"  {'submit':<12} {np.median([f.submit_ms for f in frames]):8.3f} ms")
    return 0


def check_out(out: Path) -> None:
    """Refuse an --out that cannot become a writable folder before rendering, not after (the
    nearest existing folder above it must be writable; nothing is created yet)."""
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a directory")
    above = out
    while not above.exists():
        above = above.parent
    if not above.is_dir():
        raise UserError(f"--out {out}: {above} is not a directory")
    if not os.access(above, os.W_OK | os.X_OK):
        raise UserError(f"--out {out}: {above} is not writable")


def report_refined(renderer, out: Path) -> None:
    """RSM with screen-space interpolation: the pixels evaluated fully (the paper's figure 5)
    as DIR/rsm_refined.png, and their fraction."""
    from .images import write_png

    if "rsm_gather.refined" not in renderer.graph.handles:
        return
    refined = renderer.graph.read_texture("rsm_gather.refined")[..., 0] > 0
    covered = renderer.graph.read_texture(renderer.gbuffer.position)[..., 3] > 0
    picture = np.where(refined[..., None], [255, 64, 0], np.where(covered[..., None], 48, 0))
    write_png(out / "rsm_refined.png", picture.astype(np.uint8))
    print(f"rsm interpolation: {refined.sum() / max(covered.sum(), 1):.1%} of the covered pixels "
          "refined (orange in rsm_refined.png)")


def render_reference(args, gpu, scene, width: int, height: int) -> int:
    import time

    from ..truth.reference import ReferenceRenderer, ReferenceSettings
    from .images import save_radiance

    spp = args.spp
    if spp is None and args.time_limit is None and args.target_error is None:
        spp = 256
    for name, value in (("--spp", spp), ("--time-limit", args.time_limit),
                        ("--target-error", args.target_error)):
        if value is not None and not value > 0:  # NaN too (the flags refuse it already)
            raise UserError(f"{name} must be > 0, got {value}")
    settings = ReferenceSettings(spp=spp, time_limit_s=args.time_limit,
                                 target_rel_error=args.target_error, seed=args.seed)
    ref = ReferenceRenderer(gpu, scene, width, height, settings)
    start = time.perf_counter()
    tty = sys.stderr.isatty()

    def progress(passes: int, done: int, err: float) -> None:
        goal = f"/{spp}" if spp else ""
        bar = ""
        if spp:
            filled = int(30 * done / spp)
            bar = "[" + "#" * filled + "." * (30 - filled) + "] "
        line = (f"reference {bar}{done}{goal} spp, {passes} passes, est. error "
                f"{err:.4f}, {time.perf_counter() - start:.1f} s")
        print(("\r" if tty else "") + line, end="" if tty else "\n", file=sys.stderr, flush=True)

    result = ref.render(progress=progress)
    if tty:
        print(file=sys.stderr)
    images = {"direct": result.direct, "indirect": result.indirect,
              "indirect_novis": result.indirect_novis, "total": result.total}
    written = save_radiance(args.out, images, None, exposure=args.exposure, operator=args.tonemap)
    print(f"reference {width}x{height}, {result.spp} spp in {result.seconds:.1f} s "
          f"({result.rays_per_second / 1e6:.2f} Mrays/s, est. error {result.rel_error:.4f}) on "
          f"{gpu.description}: wrote " + ", ".join(p.name for p in written) + f" to {args.out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("XDG_RUNTIME_DIR", f"/tmp/runtime-{os.getuid()}")
    Path(os.environ["XDG_RUNTIME_DIR"]).mkdir(mode=0o700, exist_ok=True)
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "render":
            return cmd_render(args)
        if args.command == "demo":
            return cmd_demo(args)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 1
