"""The scene argument of the commands: `--allow-external-meshes`, and loading that prints the
loader's warnings before anything else (also when the load then fails, which lost them)."""

from __future__ import annotations

import argparse
import sys
import warnings


def add_scene_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--allow-external-meshes", action="store_true",
                        help="let the scene read mesh files outside its own folder (absolute "
                        "paths, ../): off, so a scene file cannot read any file on the machine")


def load_scene_arg(args: argparse.Namespace):
    from ..core.data import scene_path
    from ..scene.loader import load_scene

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            return load_scene(scene_path(args.scene), camera=getattr(args, "camera", None),
                              allow_external_meshes=args.allow_external_meshes)
        finally:
            for w in caught:
                print(f"warning: {w.message}", file=sys.stderr)
