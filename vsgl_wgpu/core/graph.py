"""The frame graph: pass factories take handles and return handles (`rsm = rsm_pass(g, ...)`),
passes bind them to their shaders' variables by name (passes/base.py), and the graph allocates
one texture or buffer per handle with the usages its passes need, encodes a frame into one
command encoder in the order the passes were added, and times every pass.

Encoding: a pass's `encode` runs once, when the first frame is encoded, into a recorder
(core/commands.py); every frame replays the recorded commands through wgpu-native's C calls,
a sixth (compute) to a tenth (render) of wgpu-py's Python per pass (issue #17: ISM's frame
took 0.95 ms to encode through wgpu-py). So a pass varies from frame to frame only through what
its buffers hold.

Timing: with `timestamp-query`, each pass gets begin/end timestamps written by its pass
descriptor, and a pass's time is measured from the previous pass's end to its own end. Lavapipe
records a pass-begin timestamp late once a render pass has run (WGPU_NOTES.md), so begin stamps
are only used for the first pass; back-to-back passes leave no gap to misattribute. Without
timestamps, or with `timing=False` (the demo), the frame's host time (submit to readback) is
reported as a whole, and consecutive compute passes are encoded as one compute pass.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import wgpu

from .commands import Commands, Recorder
from .device import Gpu
from .errors import UserError


@dataclass(eq=False)
class Texture:
    """A texture handle. A pass factory creates it with `FrameGraph.texture` and returns it; the
    graph allocates one GPU texture per handle when it compiles, so a subgraph (a light's RSM, a
    method's passes) built twice gets two of everything. A texture no pass writes reads as
    zeros."""

    name: str
    format: str
    size: tuple[int, int]
    # read before the pass that writes it: what that pass wrote in the previous frame (a
    # temporal history; zeros in the first frame)
    history: bool = False


@dataclass(eq=False)
class Buffer:
    """A storage-buffer handle of `size` bytes (also indirect-dispatch arguments with
    `indirect`)."""

    name: str
    size: int
    indirect: bool = False


Handle = Texture | Buffer


class Pass:
    """One step of the paper's pipeline. Subclasses implement `build` (pipelines and bind groups,
    once per configuration) and `encode` (the frame's commands), and set `reads` and `writes`:
    the handles they bind, sorted by what their shader declares (passes/base.py).

    `encode` runs once per graph (module docstring): the commands it issues are the pass's
    commands in every frame.

    Passes run in the order they were added to the graph, which is the order the frame reads
    top to bottom; several passes may write one handle (interpolation, then refinement of the
    pixels it could not interpolate), and a pass must not read a handle that only a later pass
    writes, unless it is a `history` texture (last frame's)."""

    name: str
    reads: tuple[Handle, ...]
    writes: tuple[Handle, ...]

    def build(self, graph: "FrameGraph") -> None:
        raise NotImplementedError

    def encode(self, encoder: Recorder | wgpu.GPUCommandEncoder,
               timestamp_writes: dict | None) -> None:
        """Issue the pass's commands through wgpu-py's GPUCommandEncoder API (the graph gives a
        Recorder of its commands, tools/export_pass_io.py a real encoder)."""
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
    # encode_ms as this thread's CPU time: what other processes on a shared machine do not
    # stretch
    encode_cpu_ms: float = 0.0

    def as_dict(self) -> dict[str, float]:
        return {p.name: p.ms for p in self.passes}


class FrameGraph:
    """Built in two steps: pass factories create handles and `add` passes (in frame order), then
    `compile` allocates every handle with the usages its passes need, builds the passes'
    pipelines and bind groups once, and prepares the timestamp queries. `timing`: per-pass GPU
    timestamps where the adapter has them (else the frame is timed on the host as a whole)."""

    def __init__(self, gpu: Gpu, timing: bool = True):
        self.gpu = gpu
        self.timing = timing and gpu.has_timestamps
        self.passes: list[Pass] = []
        self.handles: dict[str, Handle] = {}  # by unique name (labels, debugging, readback)
        self.textures: dict[str, wgpu.GPUTexture] = {}
        self.views: dict[str, wgpu.GPUTextureView] = {}
        self.buffers: dict[str, wgpu.GPUBuffer] = {}
        self._usage: dict[str, int] = {}
        self.compiled = False

    @property
    def device(self) -> wgpu.GPUDevice:
        return self.gpu.device

    # --- building ------------------------------------------------------------------------------

    @staticmethod
    def _unique(name: str, taken) -> str:
        """`name`, or `name@k` for the k-th instance (a subgraph built once per light view)."""
        if name not in taken:
            return name
        k = 2
        while f"{name}@{k}" in taken:
            k += 1
        return f"{name}@{k}"

    def texture(self, name: str, format: str, size: tuple[int, int], history: bool = False
                ) -> Texture:
        w, h = (int(v) for v in size)
        limit = self.device.limits["max-texture-dimension-2d"]
        if not (1 <= w <= limit and 1 <= h <= limit):
            raise ValueError(f"texture {name}: size {w}x{h} outside 1..{limit}")
        t = Texture(self._unique(name, self.handles), format, (w, h), history)
        self.handles[t.name] = t
        return t

    def buffer(self, name: str, size: int, indirect: bool = False) -> Buffer:
        """Every graph buffer is bound whole as storage, so it must fit the device's binding
        limit (WebGPU's default 128 MiB): wgpu only says so when the graph compiles, naming
        neither the flag that sized the buffer nor the way out."""
        size = max(int(size), 4)
        limits = self.device.limits
        limit = min(limits["max-buffer-size"], limits["max-storage-buffer-binding-size"])
        if size > limit:
            raise UserError(f"buffer {name}: {size / 2**20:.0f} MiB, past this device's "
                            f"{limit / 2**20:.0f} MiB for a storage buffer; use a smaller "
                            "--rsm-size (or image, or light count), or --adapter-limits where "
                            "the adapter allows more")
        b = Buffer(self._unique(name, self.handles), size, indirect)
        self.handles[b.name] = b
        return b

    def add(self, p: Pass) -> Pass:
        if self.compiled:
            raise RuntimeError(f"{p.name}: the graph is compiled; build a new one to change it")
        for h in (*p.reads, *p.writes):
            if self.handles.get(h.name) is not h:
                raise ValueError(f"{p.name}: {h.name} is not a handle of this graph")
        p.name = self._unique(p.name, {q.name for q in self.passes})  # names time and label it
        self.passes.append(p)
        return p

    def use(self, handle: Handle, usage: int) -> None:
        """Called by passes at construction: the usages the handle's GPU object needs."""
        self._usage[handle.name] = self._usage.get(handle.name, 0) | usage

    def __getitem__(self, name: str) -> Handle:
        return self.handles[name]

    def compile(self) -> "FrameGraph":
        self._check_order()
        self._allocate()
        for p in self.passes:
            p.build(self)
        self._init_timing()
        self.compiled = True
        return self

    def _check_order(self) -> None:
        written_by: dict[str, list[int]] = {}
        for i, p in enumerate(self.passes):
            for h in p.writes:
                written_by.setdefault(h.name, []).append(i)
        for i, p in enumerate(self.passes):
            for h in p.reads:
                if isinstance(h, Texture) and h.history:
                    continue  # last frame's, by design
                writers = written_by.get(h.name, [])
                if writers and min(writers) > i:
                    later = self.passes[min(writers)].name
                    raise ValueError(f"{p.name} reads {h.name} before {later} writes it")

    def _allocate(self) -> None:
        for name, h in self.handles.items():
            if isinstance(h, Buffer):
                u = (wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST
                     | wgpu.BufferUsage.COPY_SRC)
                u |= wgpu.BufferUsage.INDIRECT if h.indirect else 0
                self.buffers[name] = self.device.create_buffer(label=name, size=h.size, usage=u)
            elif name in self._usage:  # a texture no pass binds is never allocated
                tex = self.device.create_texture(
                    label=name, size=(*h.size, 1), format=h.format,
                    usage=self._usage[name] | wgpu.TextureUsage.COPY_SRC)
                self.textures[name] = tex
                self.views[name] = tex.create_view()

    def view(self, t: Texture) -> wgpu.GPUTextureView:
        return self.views[t.name]

    def gpu_buffer(self, b: Buffer) -> wgpu.GPUBuffer:
        return self.buffers[b.name]

    # --- timing ------------------------------------------------------------------------------

    def _init_timing(self) -> None:
        # a 4-byte buffer to wait on when there is nothing else to read back
        self._fence = self.device.create_buffer(size=4, usage=wgpu.BufferUsage.COPY_SRC)
        self._fence_read = self.device.create_buffer(
            size=4, usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST
        )
        self._readback_buffers: dict[str, wgpu.GPUBuffer] = {}
        self._commands: Commands | None = None
        self.query_set = None
        if not self.timing:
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

    @property
    def commands(self) -> Commands:
        """The frame's commands, recorded from the passes' `encode` on first use."""
        if self._commands is None:
            if not self.compiled:
                raise RuntimeError("compile the graph before encoding a frame")
            rec = Recorder(merge=self.query_set is None)
            for i, p in enumerate(self.passes):
                p.encode(rec, self._ts_writes[i] if self.query_set else None)
            if self.query_set:
                n = 2 * len(self.passes)
                rec.resolve_query_set(self.query_set, 0, n, self.query_resolve, 0)
                rec.copy_buffer_to_buffer(self.query_resolve, 0, self.query_read, 0, 8 * n)
            else:
                rec.copy_buffer_to_buffer(self._fence, 0, self._fence_read, 0, 4)
            # not replayed into a throw-away encoder to validate it: a finished command buffer
            # that is never submitted keeps the graph's resources alive in wgpu-native 0.32
            # (~13 MiB per ISM renderer at 64×48, measured); the first frame's `finish` (through
            # wgpu-py) validates and raises instead
            self._commands = rec.commands()
        return self._commands

    def encode_frame(self) -> wgpu.GPUCommandBuffer:
        commands = self.commands
        encoder = self.device.create_command_encoder(label="frame")
        commands.replay(encoder)
        return encoder.finish()

    def run_frame(self, before_submit=None) -> FrameTiming:
        """Encode, submit and wait for one frame; return its timing.

        `before_submit()` (e.g. uniform writes) counts as Python time of the frame.
        """
        t0, c0 = time.perf_counter(), time.thread_time()
        if before_submit:
            before_submit()
        cmd = self.encode_frame()
        t1, c1 = time.perf_counter(), time.thread_time()
        self.device.queue.submit([cmd])
        t_sub = time.perf_counter()
        passes: list[PassTiming] = []
        gpu_ms = None
        if self.query_set:
            self.query_read.map_sync(wgpu.MapMode.READ)
            ticks = np.frombuffer(self.query_read.read_mapped(), np.uint64).astype(np.int64)
            self.query_read.unmap()
            t2 = time.perf_counter()
            ends = ticks[1::2]
            ms = np.maximum(np.diff(ends, prepend=ticks[0]), 0) / 1e6
            passes = [PassTiming(p.name, m) for p, m in zip(self.passes, ms.tolist())]
            gpu_ms = float(ticks[-1] - ticks[0]) / 1e6
        else:
            self._fence_read.map_sync(wgpu.MapMode.READ)
            self._fence_read.unmap()
            t2 = time.perf_counter()
        return FrameTiming(passes, gpu_ms, host_ms=(t2 - t0) * 1e3, encode_ms=(t1 - t0) * 1e3,
                           submit_ms=(t_sub - t1) * 1e3, encode_cpu_ms=(c1 - c0) * 1e3)

    # --- readback ------------------------------------------------------------------------------

    def read_buffer(self, buffer: Buffer | str) -> np.ndarray:
        """The buffer's bytes (a debug and test path: allocates a staging buffer)."""
        name = buffer if isinstance(buffer, str) else buffer.name
        return np.frombuffer(self.device.queue.read_buffer(self.buffers[name]), np.uint8)

    def read_texture(self, texture: Texture | str) -> np.ndarray:
        """The texture's texels as (H, W, C) numpy, row 0 at the top (portable path: a copy into
        a buffer with rows padded to 256 bytes, then map)."""
        spec = self.handles[texture] if isinstance(texture, str) else texture
        dtype, channels = _FORMAT_INFO[spec.format]
        w, h = spec.size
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

