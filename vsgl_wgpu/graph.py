"""The frame graph: passes declare the textures they read and write; the graph orders them,
allocates the textures with the usages their readers and writers need, encodes a frame into one
command encoder and times every pass.

Timing: with `timestamp-query`, each pass gets begin/end timestamps written by its pass
descriptor, and a pass's time is measured from the previous pass's end to its own end. Lavapipe
records a pass-begin timestamp late once a render pass has run (WGPU_NOTES.md), so begin stamps
are only used for the first pass; back-to-back passes leave no gap to misattribute. Without
timestamps the frame's host time (submit to readback) is reported as a whole.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import wgpu

from .device import Gpu


class Extent(Enum):
    SCREEN = "screen"  # the camera image, W × H
    RSM = "rsm"  # the spot light's map, R × R
    LOW = "low"  # the low-resolution image of screen-space interpolation


@dataclass(frozen=True)
class TextureSpec:
    """A texture the graph owns. A texture no pass writes is read as zeros."""

    name: str
    format: str
    extent: Extent
    readback: bool = False  # can be copied to the host (COPY_SRC)


@dataclass(frozen=True)
class BufferSpec:
    """A storage buffer the graph owns: `stride` bytes per texel of `extent` (× 4/3 with
    `mips`, for a pyramid down to 1×1), plus `extra` bytes; or exactly `extra` bytes."""

    name: str
    stride: int = 0
    extent: Extent | None = None
    mips: bool = False
    extra: int = 0
    indirect: bool = False  # also usable as indirect-dispatch arguments
    readback: bool = True

    def size(self, sizes: dict) -> int:
        n = 0
        if self.extent is not None:
            w, h = sizes[self.extent]
            while True:
                n += w * h
                if not self.mips or (w == 1 and h == 1):
                    break
                w, h = max(w // 2, 1), max(h // 2, 1)
        return max(self.stride * n + self.extra, 4)


Resource = TextureSpec | BufferSpec


class PassKind(Enum):
    RENDER = "render"  # writes are colour/depth attachments
    COMPUTE = "compute"  # writes are storage textures


class Pass:
    """One step of the paper's pipeline. Subclasses set the class attributes and implement
    `build` (pipelines and bind groups, once per configuration) and `encode` (per frame).

    Several passes may write one resource (e.g. interpolation, then refinement of the pixels it
    could not interpolate): they run in the order given, and readers run after the last."""

    name: str
    kind: PassKind
    reads: tuple[Resource, ...]
    writes: tuple[Resource, ...]

    def build(self, graph: "FrameGraph") -> None:
        raise NotImplementedError

    def encode(self, encoder: wgpu.GPUCommandEncoder, timestamp_writes: dict | None) -> None:
        raise NotImplementedError


@dataclass
class PassTiming:
    name: str
    ms: float


@dataclass
class FrameTiming:
    passes: list[PassTiming]
    gpu_ms: float | None  # sum of pass times from timestamps; None without timestamps
    host_ms: float  # uniform write → results on the host, whole frame
    encode_ms: float  # Python time: uniform write and command encoding
    submit_ms: float  # queue.submit (on lavapipe this includes driver work)

    def as_dict(self) -> dict[str, float]:
        return {p.name: p.ms for p in self.passes}


@dataclass
class FrameGraph:
    gpu: Gpu
    passes: list[Pass]
    sizes: dict[Extent, tuple[int, int]]
    textures: dict[str, wgpu.GPUTexture] = field(default_factory=dict)
    views: dict[str, wgpu.GPUTextureView] = field(default_factory=dict)
    buffers: dict[str, wgpu.GPUBuffer] = field(default_factory=dict)
    specs: dict[str, Resource] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.passes = self._ordered(self.passes)
        self._allocate()
        for p in self.passes:
            p.build(self)
        self._init_timing()

    @property
    def device(self) -> wgpu.GPUDevice:
        return self.gpu.device

    def view(self, spec: TextureSpec) -> wgpu.GPUTextureView:
        return self.views[spec.name]

    def buffer(self, spec: BufferSpec) -> wgpu.GPUBuffer:
        return self.buffers[spec.name]

    def binding(self, spec: Resource):
        """What a bind-group entry takes for `spec`."""
        if isinstance(spec, BufferSpec):
            return {"buffer": self.buffers[spec.name]}
        return self.views[spec.name]

    def size(self, extent: Extent) -> tuple[int, int]:
        return self.sizes[extent]

    # --- ordering and allocation ---------------------------------------------------------------

    @staticmethod
    def _ordered(passes: list[Pass]) -> list[Pass]:
        """Topological order (writers in the given order, then readers), stable otherwise."""
        writers: dict[str, list[Pass]] = {}
        for p in passes:
            for t in p.writes:
                writers.setdefault(t.name, []).append(p)
        done: list[Pass] = []
        visiting: set[int] = set()

        def visit(p: Pass) -> None:
            if p in done:
                return
            if id(p) in visiting:
                raise ValueError(f"cycle in the frame graph at {p.name}")
            visiting.add(id(p))
            deps = []
            for t in p.writes:  # an earlier writer of the same resource runs first
                chain = writers[t.name]
                deps += chain[: chain.index(p)]
            for t in p.reads:
                if t.name in writers and p not in writers[t.name]:
                    deps += writers[t.name]
            for d in deps:
                visit(d)
            visiting.discard(id(p))
            done.append(p)

        for p in passes:
            visit(p)
        return done

    def _allocate(self) -> None:
        usage: dict[str, int] = {}
        for spec in (t for p in self.passes for t in p.reads + p.writes):
            if isinstance(spec, BufferSpec) and spec.name not in self.buffers:
                self.specs[spec.name] = spec
                u = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST
                u |= wgpu.BufferUsage.COPY_SRC if spec.readback else 0
                u |= wgpu.BufferUsage.INDIRECT if spec.indirect else 0
                self.buffers[spec.name] = self.device.create_buffer(
                    label=spec.name, size=spec.size(self.sizes), usage=u
                )
        for p in self.passes:
            for t in p.reads:
                if isinstance(t, BufferSpec):
                    continue
                self.specs[t.name] = t
                usage[t.name] = usage.get(t.name, 0) | wgpu.TextureUsage.TEXTURE_BINDING
            for t in p.writes:
                if isinstance(t, BufferSpec):
                    continue
                self.specs[t.name] = t
                u = (
                    wgpu.TextureUsage.RENDER_ATTACHMENT
                    if p.kind is PassKind.RENDER
                    else wgpu.TextureUsage.STORAGE_BINDING
                )
                usage[t.name] = usage.get(t.name, 0) | u
        for name, spec in self.specs.items():
            if isinstance(spec, BufferSpec):
                continue
            u = usage[name] | (wgpu.TextureUsage.COPY_SRC if spec.readback else 0)
            w, h = self.sizes[spec.extent]
            tex = self.device.create_texture(
                label=name, size=(w, h, 1), format=spec.format, usage=u
            )
            self.textures[name] = tex
            self.views[name] = tex.create_view()

    # --- timing ------------------------------------------------------------------------------

    def _init_timing(self) -> None:
        # a 4-byte buffer to wait on when there is nothing else to read back
        self._fence = self.device.create_buffer(size=4, usage=wgpu.BufferUsage.COPY_SRC)
        self._fence_read = self.device.create_buffer(
            size=4, usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST
        )
        self._readback_buffers: dict[str, wgpu.GPUBuffer] = {}
        self.query_set = None
        if not self.gpu.has_timestamps:
            return
        n = 2 * len(self.passes)
        self.query_set = self.device.create_query_set(type="timestamp", count=n)
        self.query_resolve = self.device.create_buffer(
            size=8 * n, usage=wgpu.BufferUsage.QUERY_RESOLVE | wgpu.BufferUsage.COPY_SRC
        )
        self.query_read = self.device.create_buffer(
            size=8 * n, usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST
        )
        self._ts_writes = [
            {
                "query_set": self.query_set,
                "beginning_of_pass_write_index": 2 * i,
                "end_of_pass_write_index": 2 * i + 1,
            }
            for i in range(len(self.passes))
        ]

    def encode_frame(self) -> wgpu.GPUCommandBuffer:
        encoder = self.device.create_command_encoder(label="frame")
        for i, p in enumerate(self.passes):
            p.encode(encoder, self._ts_writes[i] if self.query_set else None)
        if self.query_set:
            n = 2 * len(self.passes)
            encoder.resolve_query_set(self.query_set, 0, n, self.query_resolve, 0)
            encoder.copy_buffer_to_buffer(self.query_resolve, 0, self.query_read, 0, 8 * n)
        else:
            encoder.copy_buffer_to_buffer(self._fence, 0, self._fence_read, 0, 4)
        return encoder.finish()

    def run_frame(self, before_submit=None) -> FrameTiming:
        """Encode, submit and wait for one frame; return its timing.

        `before_submit()` (e.g. uniform writes) counts as Python time of the frame.
        """
        t0 = time.perf_counter()
        if before_submit:
            before_submit()
        cmd = self.encode_frame()
        t1 = time.perf_counter()
        self.device.queue.submit([cmd])
        t_sub = time.perf_counter()
        passes: list[PassTiming] = []
        gpu_ms = None
        if self.query_set:
            self.query_read.map_sync(wgpu.MapMode.READ)
            ticks = np.frombuffer(self.query_read.read_mapped(), np.uint64).astype(np.int64)
            self.query_read.unmap()
            t2 = time.perf_counter()
            prev_end = ticks[0]
            for i, p in enumerate(self.passes):
                end = ticks[2 * i + 1]
                passes.append(PassTiming(p.name, max(end - prev_end, 0) / 1e6))
                prev_end = end
            gpu_ms = (ticks[-1] - ticks[0]) / 1e6
        else:
            self._fence_read.map_sync(wgpu.MapMode.READ)
            self._fence_read.unmap()
            t2 = time.perf_counter()
        return FrameTiming(passes, gpu_ms, host_ms=(t2 - t0) * 1e3, encode_ms=(t1 - t0) * 1e3,
                           submit_ms=(t_sub - t1) * 1e3)

    # --- readback ------------------------------------------------------------------------------

    def read_buffer(self, spec: BufferSpec) -> np.ndarray:
        """The buffer's bytes (a debug and test path: allocates a staging buffer)."""
        return np.frombuffer(self.device.queue.read_buffer(self.buffers[spec.name]), np.uint8)

    def read_texture(self, spec: TextureSpec) -> np.ndarray:
        """The texture's texels as (H, W, C) numpy, row 0 at the top (portable path: a copy into
        a buffer with rows padded to 256 bytes, then map)."""
        if not spec.readback:
            raise ValueError(f"{spec.name} was not declared readback=True")
        dtype, channels = _FORMAT_INFO[spec.format]
        w, h = self.sizes[spec.extent]
        bpp = np.dtype(dtype).itemsize * channels
        row = (w * bpp + 255) // 256 * 256
        buf = self._readback_buffers.get(spec.name)
        if buf is None:
            buf = self.device.create_buffer(
                size=row * h, usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST
            )
            self._readback_buffers[spec.name] = buf
        enc = self.device.create_command_encoder()
        enc.copy_texture_to_buffer(
            {"texture": self.textures[spec.name]},
            {"buffer": buf, "offset": 0, "bytes_per_row": row, "rows_per_image": h},
            (w, h, 1),
        )
        self.device.queue.submit([enc.finish()])
        buf.map_sync(wgpu.MapMode.READ)
        raw = np.frombuffer(buf.read_mapped(), np.uint8).copy()
        buf.unmap()
        img = raw.reshape(h, row)[:, : w * bpp].copy().view(dtype).reshape(h, w, channels)
        return img


_FORMAT_INFO = {
    "rgba32float": (np.float32, 4),
    "rgba16float": (np.float16, 4),
    "rgba8unorm": (np.uint8, 4),
    "r32float": (np.float32, 1),
    "depth32float": (np.float32, 1),
}

