"""Measuring a method: median pass times after warm-up, and errors against a cached reference.
Shared by the benchmark tools (tools/bench_*.py)."""

from __future__ import annotations

import datetime
import hashlib
from dataclasses import dataclass

import numpy as np

from ..core.data import cache_dir
from ..core.device import Gpu
from ..core.graph import FrameTiming
from ..frame.renderer import Images, Renderer, RenderSettings
from ..scene.loader import Scene
from .metrics import energy_ratio, relmse, silhouette_mask
from .reference import ReferenceRenderer, ReferenceSettings


def reference_images(gpu: Gpu, scene: Scene, width: int, height: int, spp: int,
                     seed: int = 0) -> dict[str, np.ndarray]:
    """The reference's images and variances, cached on disk by scene content, size and spp."""
    key = hashlib.sha1(scene.triangles.tobytes() + repr(
        (scene.camera, scene.lights, [m.__dict__ for m in scene.materials], width, height, spp,
         seed)).encode()).hexdigest()[:16]
    path = cache_dir("reference") / f"{scene.path.stem}-{width}x{height}-{spp}spp-{key}.npz"
    if path.exists():
        return dict(np.load(path))
    r = ReferenceRenderer(gpu, scene, width, height, ReferenceSettings(spp=spp, seed=seed)).render()
    out = {"direct": r.direct, "indirect": r.indirect, "indirect_novis": r.indirect_novis,
           "total": r.total, "seconds": np.array(r.seconds)}
    out.update({f"var_{k}": v for k, v in r.variance.items()})
    np.savez_compressed(path, **out)
    return out


@dataclass
class Measurement:
    passes: dict[str, float]  # median ms per pass
    total_ms: float  # median GPU time of the frame (host time without timestamps)
    indirect_ms: float  # median time of the passes after direct light, before composite
    images: Images
    mask: np.ndarray  # silhouette mask
    renderer: Renderer  # for method-specific read-backs


FOUNDATION = ("gbuffer", "rsm", "direct", "composite")


def median_timing(runs: list[FrameTiming]) -> tuple[dict[str, float], float, float]:
    """Medians over frames of one configuration: ms per pass, the frame's GPU time (the host's
    without timestamps) and the host frame time."""
    names = [p.name for p in runs[0].passes]
    passes = {n: float(np.median([f.passes[i].ms for f in runs])) for i, n in enumerate(names)}
    total = float(np.median([f.gpu_ms if f.gpu_ms is not None else f.host_ms for f in runs]))
    return passes, total, float(np.median([f.host_ms for f in runs]))


def measure(gpu: Gpu, scene: Scene, method: str, settings: RenderSettings, width: int,
            height: int, frames: int = 7, warmup: int = 2) -> Measurement:
    r = Renderer(gpu, scene, width, height, method, settings)
    for _ in range(warmup):
        r.frame()
    passes, total, _ = median_timing([r.frame() for _ in range(frames)])
    indirect = sum(ms for n, ms in passes.items() if n not in FOUNDATION)
    mask = silhouette_mask(r.graph.read_texture("gbuffer.position"),
                           r.graph.read_texture("gbuffer.normal"))
    return Measurement(passes, total, indirect, r.images(), mask, r)


def indirect_errors(m: Measurement, ref: dict[str, np.ndarray], mask=None) -> dict[str, float]:
    """relMSE and mean energy ratio of the indirect image against the reference with and
    without y→x visibility."""
    mask = m.mask if mask is None else mask
    ind = m.images.indirect
    return {
        "relmse_novis": relmse(ind, ref["indirect_novis"], mask),
        "energy_novis": float(energy_ratio(ind, ref["indirect_novis"], mask).mean()),
        "relmse_vis": relmse(ind, ref["indirect"], mask),
        "energy_vis": float(energy_ratio(ind, ref["indirect"], mask).mean()),
    }


def markdown_row(cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def bench_header(title: str, gpu: Gpu, frames: int, command: str) -> list[str]:
    """The opening lines of a benchmark's Markdown: adapter, timing source, date, command."""
    source = "GPU timestamps" if gpu.has_timestamps else "host clock"
    return [f"# {title}", "",
            f"- adapter: {gpu.description}; {source}; median of {frames} frames after warm-up",
            f"- date: {datetime.date.today().isoformat()}; command: `{command}`"]
