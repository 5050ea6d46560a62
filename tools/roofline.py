"""A roofline for the frame's passes: the machine's rates from small compute microbenchmarks
(wgsl/bench/, one file per rate), a pass's work (`Work`: bytes, transcendentals, arithmetic,
loop loads, atomics) and its bound under those rates, the time of its slowest resource.

    .venv/bin/python tools/roofline.py [--scale 1]      # measure and print the rates

Each microbenchmark runs alone in its own command buffer, timed by the compute pass's own
timestamps when the adapter has `timestamp-query` (one pass per submit, so lavapipe's late
pass-begin stamps, WGPU_NOTES.md, do not apply) and by the host clock around submit and readback
otherwise; after warm-up runs, the median of repeats. Loop counts stay under lavapipe's 65 535
iterations per invocation (Gpu.loop_cap) and are read from a storage buffer, because lavapipe
bakes uniform loop counts into the shader and a constant loop can be folded.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import wgpu

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from vsgl_wgpu.core.device import Gpu, get_gpu  # noqa: E402
from vsgl_wgpu.core.shaders import load_shader  # noqa: E402


@dataclass(frozen=True)
class Rates:
    """Per second, on the adapter that measured them."""

    buffer_bytes: float  # storage-buffer copy, bytes read + written
    texture_bytes: float  # texture load + storage-texture store, bytes read + written
    texel_loads: float  # scattered rgba32float textureLoad inside a loop (a gather), texels
    near_texels: float  # coherent textureLoad (copy_texture's load and store per rgba32float)
    storage_loads: float  # floats loaded from one storage array by every lane alike (a light loop)
    exp: float
    sin_cos: float
    atan2: float
    rsqrt: float
    fma: float
    loop_iterations: float  # invocation-iterations of a loop that does nothing else
    loop_bound_loads: float  # a loop bound re-read from a storage buffer each iteration, extra
    atomic_add: float  # storage buffer, one counter per invocation (64-byte stride)
    atomic_add_contended: float  # every invocation on one counter
    atomic_min: float
    atomic_min_contended: float
    workgroup_atomic: float  # workgroup memory, one counter per invocation
    workgroup_atomic_contended: float  # the whole workgroup on one counter
    dispatch_s: float  # seconds of the smallest dispatch (one workgroup, one iteration)
    timer: str  # "timestamps" or "host clock"


@dataclass(frozen=True)
class Ops:
    """What a pass (or one unit of it: a pixel, a pixel-light pair) computes and fetches beyond
    its compulsory bytes. Transcendentals: `exp` counts exp, exp2, log, log2 (pow is one of
    each), `sin_cos` sin and cos, `atan2` atan2 and acos, `rsqrt` sqrt, inverseSqrt, normalize,
    length and divisions; `alu` is the other arithmetic in FMA-equivalent operations."""

    exp: float = 0.0
    sin_cos: float = 0.0
    atan2: float = 0.0
    rsqrt: float = 0.0
    alu: float = 0.0
    texel_loads: float = 0.0  # texels fetched at scattered places (a gather over the RSM)
    near_texels: float = 0.0  # texels fetched around the invocation's own (a blur's taps)
    storage_loads: float = 0.0  # floats loaded from storage buffers (each lane its own load)
    iterations: float = 0.0  # loop iterations, summed over invocations
    bound_loads: float = 0.0  # of them, those whose condition re-reads a storage buffer
    atomics: float = 0.0

    def __mul__(self, k: float) -> "Ops":
        return Ops(*(getattr(self, f.name) * k for f in fields(self)))

    __rmul__ = __mul__

    def __add__(self, o: "Ops") -> "Ops":
        return Ops(*(getattr(self, f.name) + getattr(o, f.name) for f in fields(self)))


# The rate each Ops field costs at (the roofline's ceilings); atomics by the pass's kind.
OP_RATES = {"exp": "exp", "sin_cos": "sin_cos", "atan2": "atan2", "rsqrt": "rsqrt", "alu": "fma",
            "texel_loads": "texel_loads", "near_texels": "near_texels",
            "storage_loads": "storage_loads",
            "iterations": "loop_iterations", "bound_loads": "loop_bound_loads"}
ATOMIC_RATES = {"global": "atomic_min", "global_contended": "atomic_add_contended",
                "workgroup": "workgroup_atomic",
                "workgroup_contended": "workgroup_atomic_contended"}


@dataclass(frozen=True)
class Work:
    """What one pass does in one frame: compulsory bytes (each byte of a bound resource once)
    and its operations."""

    bytes_read: float
    bytes_written: float
    texture_bytes: float = 0.0  # of bytes_read + bytes_written, those of textures
    ops: Ops = Ops()
    atomic_kind: str = "global"  # a key of ATOMIC_RATES
    model: str = ""  # how ops were counted; "" = bytes only (no op model)

    def seconds(self, rates: Rates) -> dict[str, float]:
        """Each resource's time alone."""
        buffer_bytes = self.bytes_read + self.bytes_written - self.texture_bytes
        out = {"buffer bytes": buffer_bytes / rates.buffer_bytes,
               "texture bytes": self.texture_bytes / rates.texture_bytes}
        out.update({f: getattr(self.ops, f) / getattr(rates, r) for f, r in OP_RATES.items()})
        out["atomics"] = self.ops.atomics / getattr(rates, ATOMIC_RATES[self.atomic_kind])
        out["dispatch"] = rates.dispatch_s  # every pass at least one
        return out

    def bound(self, rates: Rates) -> tuple[float, str]:
        """(seconds, limiting resource): the slowest resource, all others overlapped with it."""
        t = self.seconds(rates)
        worst = max(t, key=t.get)
        return t[worst], worst


# --- microbenchmarks -----------------------------------------------------------------------


class _Bench:
    """One compute pipeline and its bindings, timed as its own submit."""

    def __init__(self, gpu: Gpu, shader: str, entry: str, resources: list, workgroups,
                 constants: dict | None = None):
        dev = self.device = gpu.device
        module = dev.create_shader_module(label=shader, code=load_shader(shader))
        self.pipeline = dev.create_compute_pipeline(
            label=f"{shader}:{entry}", layout=wgpu.AutoLayoutMode.auto,
            compute={"module": module, "entry_point": entry, "constants": constants or {}})
        self.group = dev.create_bind_group(
            layout=self.pipeline.get_bind_group_layout(0),
            entries=[{"binding": i, "resource": r} for i, r in enumerate(resources)])
        self.workgroups = workgroups
        self.query = None
        if gpu.has_timestamps:
            self.query = dev.create_query_set(type="timestamp", count=4)
            self.resolve = dev.create_buffer(
                size=32, usage=wgpu.BufferUsage.QUERY_RESOLVE | wgpu.BufferUsage.COPY_SRC)
        self.read = dev.create_buffer(size=32, usage=wgpu.BufferUsage.MAP_READ
                                      | wgpu.BufferUsage.COPY_DST)
        self.fence = dev.create_buffer(size=32, usage=wgpu.BufferUsage.COPY_SRC)
        self.host_s = 0.0  # the last run's host time, submit to readback

    def run(self) -> float:
        enc = self.device.create_command_encoder()
        if self.query:
            # timed from an empty pass's end to the real pass's end, as graph.py times passes:
            # lavapipe can record a pass-begin stamp late (WGPU_NOTES.md; measured here after
            # a storage-texture pass: begin stamps 1000× late), end stamps are on time
            enc.begin_compute_pass(**self._stamps(2, 0)).end()
        cp = enc.begin_compute_pass(**self._stamps(3, 1))
        cp.set_pipeline(self.pipeline)
        cp.set_bind_group(0, self.group)
        cp.dispatch_workgroups(*self.workgroups)
        cp.end()
        if self.query:
            enc.resolve_query_set(self.query, 0, 4, self.resolve, 0)
            enc.copy_buffer_to_buffer(self.resolve, 0, self.read, 0, 32)
        else:
            enc.copy_buffer_to_buffer(self.fence, 0, self.read, 0, 32)
        t0 = time.perf_counter()
        self.device.queue.submit([enc.finish()])
        self.read.map_sync(wgpu.MapMode.READ)
        ticks = np.frombuffer(self.read.read_mapped(), np.uint64).copy()
        self.read.unmap()
        self.host_s = time.perf_counter() - t0
        return (int(ticks[1]) - int(ticks[0])) * 1e-9 if self.query else self.host_s

    def _stamps(self, begin: int, end: int) -> dict:
        if not self.query:
            return {}
        return {"timestamp_writes": {"query_set": self.query, "beginning_of_pass_write_index":
                                     begin, "end_of_pass_write_index": end}}

    def median(self, warmup: int, repeats: int) -> float:
        for _ in range(warmup):
            self.run()
        return float(np.median([self.run() for _ in range(repeats)]))


def _storage(dev, data: np.ndarray | None = None, size: int = 0, rw: bool = False):
    usage = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST
    if data is not None:
        return dev.create_buffer_with_data(data=data.tobytes(), usage=usage)
    return dev.create_buffer(size=max(size, 16), usage=usage)


def _loop(dev, iterations: int, slots: int = 1, stride: int = 1):
    return _storage(dev, np.array([iterations, slots, stride, 0], np.uint32))


def _texture(dev, side: int, usage: int):
    tex = dev.create_texture(size=(side, side, 1), format="rgba32float",
                             usage=usage | wgpu.TextureUsage.COPY_DST)
    texels = np.random.default_rng(1).random((side, side, 4), np.float32)
    dev.queue.write_texture({"texture": tex}, texels.tobytes(),
                            {"bytes_per_row": side * 16, "rows_per_image": side}, (side, side, 1))
    return tex.create_view()


def measure_rates(gpu: Gpu, scale: float = 1.0, warmup: int = 2, repeats: int = 7) -> Rates:
    """The machine's rates; `scale` shrinks every microbenchmark (1: tens of ms each on
    lavapipe; a test uses 0.01)."""
    dev = gpu.device
    cap = gpu.loop_cap or 1 << 20

    def iters(n: int) -> int:
        return int(min(max(n * scale, 4), cap))

    def time_of(shader, entry, resources, workgroups, constants=None):
        bench = _Bench(gpu, shader, entry, resources, workgroups, constants)
        return bench.median(warmup, repeats)

    groups = 256  # 16 384 invocations: every core's SIMD lanes busy many times over
    n = groups * 64
    out = {"buffer": _storage(dev, size=4 * n)}  # the arithmetic's results (never read)

    # bandwidth
    vec4s = max(int((1 << 20) * scale), 4096)
    src = _storage(dev, np.zeros(4 * vec4s, np.float32))
    dst = _storage(dev, size=16 * vec4s)
    r = {"buffer_bytes": 32 * vec4s / time_of("bench/copy_buffer.wgsl", "main",
                                              [{"buffer": src}, {"buffer": dst}],
                                              (-(-vec4s // 64), 1, 1))}
    side = max(int(1024 * math.sqrt(scale)) // 8 * 8, 64)
    tsrc = _texture(dev, side, wgpu.TextureUsage.TEXTURE_BINDING)
    tdst = dev.create_texture(size=(side, side, 1), format="rgba32float",
                              usage=wgpu.TextureUsage.STORAGE_BINDING).create_view()
    r["texture_bytes"] = 32 * side * side / time_of("bench/copy_texture.wgsl", "main",
                                                    [tsrc, tdst], (side // 8, side // 8, 1))
    r["near_texels"] = r["texture_bytes"] / 32  # a texel loaded, and one stored, per invocation
    k = iters(512)
    # an RSM's size at the default --rsm-size 512 (4 MiB per rgba32float map): a gather's
    # working set, beyond the first- and second-level caches of a CPU
    rsm = _texture(dev, max(int(512 * math.sqrt(scale)), 64), wgpu.TextureUsage.TEXTURE_BINDING)
    r["texel_loads"] = n * k / time_of("bench/texture_load.wgsl", "main",
                                       [{"buffer": _loop(dev, k)}, rsm, out], (groups, 1, 1))
    k = iters(1024)
    lights = _storage(dev, np.ones(4 * k, np.float32))  # ≤ 16 KiB: in the first-level cache
    r["storage_loads"] = 4 * n * k / time_of("bench/storage_load.wgsl", "main",
                                          [{"buffer": _loop(dev, k)}, {"buffer": lights}, out],
                                          (groups, 1, 1))
    # arithmetic (bench/arithmetic.wgsl): 16 values per invocation advanced each iteration by
    # 1 exp, a sin and a cos, 1 atan2, 1 inverseSqrt or 4 FMAs
    for op, (name, per, base) in enumerate((("exp", 16, 128), ("sin_cos", 32, 64),
                                            ("atan2", 16, 32), ("rsqrt", 16, 256),
                                            ("fma", 64, 512))):
        k = iters(base)
        r[name] = per * n * k / time_of("bench/arithmetic.wgsl", "main",
                                        [{"buffer": _loop(dev, k)}, out], (groups, 1, 1),
                                        {"OP": op})
    k = iters(2048)
    plain, reloaded = (time_of(f"bench/{name}.wgsl", "main", [{"buffer": _loop(dev, k)}, out],
                               (groups, 1, 1)) for name in ("loop_overhead", "loop_bound_load"))
    r["loop_iterations"] = n * k / plain
    r["loop_bound_loads"] = n * k / max(reloaded - plain, 1e-3 * plain)  # ≈ free: 1000× faster
    # atomics
    counters = _storage(dev, size=4 * 16 * n)
    for op in ("add", "min"):
        k = iters(64)
        r[f"atomic_{op}"] = n * k / time_of(
            "bench/atomics_global.wgsl", f"atomic_{op}",
            [{"buffer": _loop(dev, k, n, 16)}, {"buffer": counters}], (groups, 1, 1))
        k = iters(16)
        r[f"atomic_{op}_contended"] = n * k / time_of(
            "bench/atomics_global.wgsl", f"atomic_{op}",
            [{"buffer": _loop(dev, k, 1, 1)}, {"buffer": counters}], (groups, 1, 1))
    k = iters(256)
    for key, slots in (("workgroup_atomic", 64), ("workgroup_atomic_contended", 1)):
        r[key] = n * k / time_of("bench/atomics_workgroup.wgsl", "main",
                                 [{"buffer": _loop(dev, k, slots)}, out], (groups, 1, 1))
    r["dispatch_s"] = time_of("bench/loop_overhead.wgsl", "main",
                              [{"buffer": _loop(dev, 1)}, out], (1, 1, 1))
    return Rates(**r, timer="timestamps" if gpu.has_timestamps else "host clock")


def reason(work: Work, rates: Rates, seconds: float, raster: bool, goal: float) -> str:
    """Why a pass is more than `goal`× its bound (or below it), from the measured rates alone."""
    t = work.seconds(rates)
    bound = max(t.values())
    ratio = seconds / bound
    if not work.model:
        return "no op model: the bound counts bytes only"
    if ratio < 1:
        return "below its bound: the model over-counts (or the rate under-measures) its work"
    if ratio <= goal:
        return ""
    if raster:
        return ("raster: rasterisation, depth test and attachment writes are fixed-function "
                "work the model does not count")
    if max(t, key=t.get) == "dispatch":
        return (f"a dispatch-sized pass: launch cost (an empty dispatch: "
                f"{rates.dispatch_s * 1e3:.2g} ms) and scheduling noise")
    total = sum(t.values())
    top = sorted(t, key=t.get, reverse=True)[:3]
    parts = ", ".join(f"{k} {t[k] * 1e3:.3g}" for k in top)
    if seconds <= total:
        return f"its resources do not overlap: time ≤ their sum ({parts} ms)"
    return (f"time is {seconds / total:.2g}× even the sum of its resources ({parts} ms): work the "
            "model does not count")


RATE_UNITS = {"buffer_bytes": ("GB/s", "byte"), "texture_bytes": ("GB/s", "byte"),
              "texel_loads": ("G texels/s", "texel"), "near_texels": ("G texels/s", "texel"),
              "storage_loads": ("G floats/s", "float"),
              "loop_iterations": ("G iterations/s", "iteration"),
              "loop_bound_loads": ("G loads/s", "re-read bound")}


def rates_table(rates: Rates) -> list[str]:
    """Markdown rows: each rate, and its inverse (what one unit costs)."""
    lines = ["| rate | per second | one costs |", "|---|---|---|"]
    for f in fields(Rates):
        v = getattr(rates, f.name)
        if f.name == "timer":
            continue
        if f.name == "dispatch_s":
            lines.append(f"| one dispatch (1 workgroup) | | {v * 1e3:.3g} ms |")
            continue
        unit, one = RATE_UNITS.get(f.name, ("G/s", "op"))
        lines.append(f"| {f.name} | {v / 1e9:.3g} {unit} | {1e9 / v:.3g} ns per {one} |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0)
    args = ap.parse_args()
    gpu = get_gpu()
    rates = measure_rates(gpu, args.scale)
    print(f"{gpu.description}; timed by {rates.timer}")
    print("\n".join(rates_table(rates)))


if __name__ == "__main__":
    main()
