"""Shadows that converge: the direct image of the raster frame against the reference's (exact
shadow rays), silhouettes masked, for every light type and for rooms of other scales, at the
default shadow-map sizing and at fixed sizes; and what the shadow maps cost.

    .venv/bin/python tools/bench_shadows.py            # writes docs/shadows.md
    .venv/bin/python tools/bench_shadows.py --quick    # smaller, fewer settings

Large scenes are generated here (boxes only, metres): an atrium 20 m square and 14 m high under a
spot at its top, and a conference room of 8 × 6 × 3 m with a table, chairs and a point light.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

from sweep import Progress, machine_line  # noqa: E402

from vsgl_wgpu.core.device import get_gpu  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings  # noqa: E402
from vsgl_wgpu.frame.uniforms import ShadowSettings  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth.evaluate import markdown_row, reference_images  # noqa: E402
from vsgl_wgpu.truth.metrics import relmse, silhouette_mask  # noqa: E402

GREY, WARM = [0.7, 0.7, 0.7], [0.75, 0.6, 0.45]


def _box(lo, hi, albedo=GREY):
    return {"box": {"min": lo, "max": hi}, "albedo": albedo, "roughness": None}


def atrium() -> dict:
    """20 × 20 × 14 m, open to nothing (closed box of 0.3 m walls), 16 pillars, a spot at the top
    aimed at the floor: long shadows over large distances."""
    walls = [_box([-10.3, -0.3, -10.3], [10.3, 0.0, 10.3]), _box([-10.3, 14.0, -10.3], [10.3, 14.3, 10.3]),
             _box([-10.3, 0, -10.3], [-10.0, 14, 10.3]), _box([10.0, 0, -10.3], [10.3, 14, 10.3]),
             _box([-10.0, 0, 10.0], [10.0, 14, 10.3]), _box([-10.0, 0, -10.3], [10.0, 14, -10.0])]
    pillars = [_box([x - 0.4, 0, z - 0.4], [x + 0.4, 9.0, z + 0.4], WARM)
               for x in (-6, -2, 2, 6) for z in (-6, -2, 2, 6)]
    return {"camera": {"eye": [-8.5, 1.7, -8.5], "target": [2.0, 3.0, 2.0], "up": [0, 1, 0],
                       "fov_y_deg": 60},
            "lights": [{"type": "spot", "position": [1.0, 13.9, 0.5], "target": [0.0, 0.0, 0.0],
                        "intensity": [400.0, 390.0, 370.0], "cutoff_deg": 60,
                        "beam_width_deg": 45}],
            "meshes": walls + pillars}


def conference() -> dict:
    """8 × 6 × 3 m with a 4 × 1.2 m table, ten chairs (seat and back) and a point light over
    the table: many small occluders near the receivers."""
    walls = [_box([-4.1, -0.1, -3.1], [4.1, 0.0, 3.1]), _box([-4.1, 3.0, -3.1], [4.1, 3.1, 3.1]),
             _box([-4.1, 0, -3.1], [-4.0, 3, 3.1]), _box([4.0, 0, -3.1], [4.1, 3, 3.1]),
             _box([-4.0, 0, 3.0], [4.0, 3, 3.1]), _box([-4.0, 0, -3.1], [4.0, 3, -3.0])]
    table = [_box([-2.0, 0.72, -0.6], [2.0, 0.76, 0.6], WARM)] + [
        _box([x - 0.05, 0, z - 0.05], [x + 0.05, 0.72, z + 0.05], WARM)
        for x in (-1.9, 1.9) for z in (-0.5, 0.5)]
    chairs = []
    for x in (-1.6, -0.8, 0.0, 0.8, 1.6):
        for side in (-1, 1):
            z = side * 1.0
            chairs += [_box([x - 0.22, 0.42, z - 0.22], [x + 0.22, 0.46, z + 0.22]),
                       _box([x - 0.22, 0.46, z + side * 0.2 - 0.02], [x + 0.22, 0.95, z + side * 0.2 + 0.02])]
    return {"camera": {"eye": [-3.6, 1.6, -2.6], "target": [0.5, 0.6, 0.3], "up": [0, 1, 0],
                       "fov_y_deg": 55},
            "lights": [{"type": "point", "position": [0.3, 2.4, 0.2], "intensity": [6.0, 5.8, 5.4]}],
            "meshes": walls + table + chairs}


GENERATED = {"atrium": atrium, "conference": conference}
SHIPPED = ("cornell_box", "two_lights", "sun")


def scene_path(name: str, tmp: Path) -> Path:
    if name in GENERATED:
        path = tmp / f"{name}.json"
        path.write_text(json.dumps(GENERATED[name]()))
        return path
    return ROOT / "scenes" / f"{name}.json"


def measure(gpu, scene, w, h, shadow: ShadowSettings, ref, frames: int):
    r = Renderer(gpu, scene, w, h, "direct", RenderSettings(rsm_size=64, shadow=shadow))
    times = []
    for i in range(frames + 1):
        t = r.frame()
        if i:  # the first frame warms up
            times.append(sum(p.ms for p in t.passes if p.name.startswith("shadow"))
                         if t.passes else t.host_ms)
    img = r.images().direct
    mask = silhouette_mask(r.graph.read_texture(r.gbuffer.position),
                           r.graph.read_texture(r.gbuffer.normal))
    m3 = np.broadcast_to(mask[..., None], img.shape)
    return {"relmse": relmse(img, ref["direct"], mask),
            "noise": float((ref["var_direct"] / (ref["direct"] ** 2 + 1e-2))[m3].mean()),
            "energy": float(img[m3].mean() / ref["direct"][m3].mean()),
            "sizes": r.shadow_sizes, "shadow_ms": float(np.median(times))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer settings, 96-pixel images")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "shadows.md")
    a = ap.parse_args(argv)
    gpu = get_gpu()
    h = 96 if a.quick else 128
    spp = 64 if a.quick else 256
    frames = 3 if a.quick else 5
    fixed = (256, 1024) if a.quick else (256, 512, 1024, 2048)
    factors = (1.0, 2.0) if a.quick else (0.5, 1.0, 2.0, 4.0)
    names = [*SHIPPED, *GENERATED]
    settings = ([("auto", f, ShadowSettings(texels_per_pixel=f)) for f in factors]
                + [("fixed", s, ShadowSettings(size=s)) for s in fixed])
    prog = Progress(len(names) * (1 + len(settings)))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            scene = load_scene(scene_path(name, Path(tmp)))
            w = round(h * 4 / 3) if name in GENERATED else h
            ref = reference_images(gpu, scene, w, h, spp, seed=3)
            prog.step(f"{name}: reference {w}x{h}, {spp} spp")
            for kind, value, s in settings:
                m = measure(gpu, scene, w, h, s, ref, frames)
                rows.append({"scene": name, "size": f"{w}x{h}", "kind": kind, "value": value, **m})
                prog.step(f"{name}: {kind} {value}: relMSE {m['relmse']:.2e}")
    machine = machine_line(gpu)
    lines = ["# Shadows that converge", "",
             "<!-- generated by tools/bench_shadows.py; do not edit by hand -->", "",
             f"Machine: {machine}. Direct image of the raster frame (`--method direct`) against the "
             f"reference's (exact shadow rays, {spp} spp), silhouette pixels masked; `noise` is the "
             "part of relMSE the reference's own noise explains. `auto` sizes each light view's "
             "map from its receivers' footprint on screen (`--shadow-texels-per-pixel`), `fixed` "
             "gives every map the same side (`--shadow-size`). Shadow ms: the shadow passes' "
             "median time (lavapipe: CPU time, read as ratios).", "",
             markdown_row(["scene", "image", "sizing", "value", "shadow map sides", "relMSE",
                           "noise", "energy", "shadow ms"]),
             markdown_row(["---"] * 9)]
    for r in rows:
        sides = sorted(set(r["sizes"]))
        lines.append(markdown_row([
            r["scene"], r["size"], r["kind"],
            f"{r['value']} texels/pixel" if r["kind"] == "auto" else f"{r['value']}²",
            ", ".join(map(str, sides)), f"{r['relmse']:.2e}", f"{r['noise']:.1e}",
            f"{r['energy']:.4f}", f"{r['shadow_ms']:.1f}"]))
    lines.append("")
    a.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
