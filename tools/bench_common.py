"""What the benchmark tools share: the methods as benchmark variants (a method and its
RenderSettings), the Cornell box as a scene document that code can extend (more lights, a
tessellated sphere), and per-pass medians of a renderer's frames.

Used by tools/bench_gpu.py and tools/bench_scaling.py; written so that tools/bench.py could
take `time_frames` and `Timing` in place of its own loop.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from vsgl_wgpu.frame.renderer import Renderer, RenderSettings  # noqa: E402
from vsgl_wgpu.methods.registry import METHODS  # noqa: E402
from vsgl_wgpu.scene.loader import Scene, load_scene  # noqa: E402
from vsgl_wgpu.truth.evaluate import median_timing  # noqa: E402

CORNELL = ROOT / "scenes" / "cornell_box.json"


# --- methods -------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Variant:
    """A row of a benchmark: a registered method with its settings."""

    label: str
    method: str
    settings: RenderSettings


def variants(base: RenderSettings = RenderSettings()) -> list[Variant]:
    """Every registered method at `base`, and VSGL with its ISM visibility after plain VSGL."""
    out = []
    for m in METHODS:
        out.append(Variant(m, m, base))
        if m == "vsgl":
            out.append(Variant("vsgl+ism", "vsgl", dataclasses.replace(
                base, vsgl=dataclasses.replace(base.vsgl, visibility="ism"))))
    return out


# --- scenes --------------------------------------------------------------------------------------

def cornell_doc() -> dict:
    """scenes/cornell_box.json as a document, its mesh files as absolute paths (so that the
    document can be written anywhere and loaded with `load_doc`), its one light as "lights"."""
    doc = json.loads(CORNELL.read_text())
    for mesh in doc["meshes"]:
        if "file" in mesh:
            mesh["file"] = str((CORNELL.parent / mesh["file"]).resolve())
    doc["lights"] = [doc.pop("light")]
    return doc


GOLDEN = math.pi * (3 - math.sqrt(5))


def ring_spots(doc: dict, n: int) -> list[dict]:
    """n more spots like the document's first light, at its height on a ring about the room's
    vertical axis at golden-angle steps (every prefix spread round the ring), each aimed at the
    floor across the axis from it, so that the beams light different parts of the room."""
    own = doc["lights"][0]
    pts = np.concatenate([_mesh_points(m) for m in doc["meshes"]])
    lo, hi = pts.min(0), pts.max(0)
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    out = []
    for k in range(1, n + 1):
        d = np.array([math.cos(k * GOLDEN), 0.0, math.sin(k * GOLDEN)])
        pos = [centre[0], own["position"][1], centre[2]] + 0.6 * half * d
        target = [centre[0], lo[1], centre[2]] - 0.5 * half * d
        out.append({**own, "position": pos.tolist(), "target": target.tolist()})
    return out


def _mesh_points(mesh: dict) -> np.ndarray:
    """Corner points of a quad or box entry; a file mesh's bounds are not needed for the ring."""
    if "quad" in mesh:
        return np.array(mesh["quad"]["corners"], float)
    if "box" in mesh:
        return np.array([mesh["box"]["min"], mesh["box"]["max"]], float)
    return np.zeros((0, 3))


def sphere_mesh(folder: Path, subdivisions: int, centre, radius: float) -> dict:
    """A mesh entry for an icosphere of 20·4^subdivisions triangles, written to `folder` as
    binary PLY (fast to write and read at a million triangles)."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    sphere.apply_translation(centre)
    path = Path(folder) / f"icosphere{subdivisions}.ply"
    sphere.export(path)
    return {"name": f"icosphere{subdivisions}", "file": str(path),
            "albedo": [0.6, 0.6, 0.6], "roughness": None}


def load_doc(doc: dict, folder: Path, name: str = "scene") -> Scene:
    """A scene document written to `folder` and loaded as a scene file (its mesh files are
    absolute paths, hence allowed outside the folder)."""
    path = Path(folder) / f"{name}.json"
    path.write_text(json.dumps(doc))
    return load_scene(path, allow_external_meshes=True)


# --- timing --------------------------------------------------------------------------------------

@dataclasses.dataclass
class Timing:
    """Medians over a configuration's timed frames."""

    passes: dict[str, float]  # ms per pass, by the graph's pass names (a view's: "rsm@2")
    gpu_ms: float  # the frame from timestamps (the host clock without timestamp-query)
    host_ms: float  # uniform write → results on the host
    python_ms: float  # uniform write and command encoding
    submit_ms: float  # queue.submit (on lavapipe: driver work too)
    frames: int

    def grouped(self) -> dict[str, float]:
        """ms per pass kind, the light views' instances summed ("rsm" + "rsm@2" + ...)."""
        out: dict[str, float] = {}
        for name, ms in self.passes.items():
            base = name.split("@")[0]
            out[base] = out.get(base, 0.0) + ms
        return out

    def as_dict(self) -> dict:
        return {**dataclasses.asdict(self), "grouped": self.grouped()}


def time_frames(renderers: list[Renderer], frames: int, warmup: int,
                deadline: float | None = None) -> list[Timing]:
    """Warm-up, then `frames` rounds of one frame per renderer, so that the load of a shared
    machine falls on every configuration alike. Stops early at `deadline` (time.perf_counter)
    once every renderer has a timed frame."""
    runs: list[list] = [[] for _ in renderers]
    for i in range(warmup + frames):
        for r, out in zip(renderers, runs):
            t = r.frame()
            if i >= warmup:
                out.append(t)
        if deadline is not None and runs[0] and time.perf_counter() > deadline:
            break
    out = []
    for run in runs:
        passes, total, host = median_timing(run)
        out.append(Timing(passes, total, host,
                          python_ms=float(np.median([f.encode_ms for f in run])),
                          submit_ms=float(np.median([f.submit_ms for f in run])),
                          frames=len(run)))
    return out


def sources_hash() -> str:
    """A hash of what a renderer's images depend on: the render path's Python (device, frame
    graph, passes, methods, scene loading) and every shader."""
    import hashlib

    h = hashlib.sha1()
    pkg = ROOT / "vsgl_wgpu"
    python = [f for d in ("core", "frame", "methods", "scene") for f in (pkg / d).rglob("*.py")]
    files = sorted([*python, *(ROOT / "wgsl").rglob("*.wgsl")])
    for f in files:
        h.update(str(f.relative_to(ROOT)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:12]
