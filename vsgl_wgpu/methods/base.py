"""What a method is: a name, a settings dataclass and a `build` that takes the frame's shared
handles and returns the handle of its indirect light (None: none). Methods register in
`registry.py`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import wgpu

from ..core.graph import FrameGraph, Texture
from ..frame.gbuffer import GBuffer
from ..frame.rsm import Rsm


@dataclass(frozen=True)
class FrameInputs:
    """What every method gets: the frame's uniform, the scene and the shared passes' outputs."""

    device: wgpu.GPUDevice
    frame: wgpu.GPUBuffer  # struct Frame (wgsl/common/frame.wgsl)
    scene: object  # GpuScene
    gbuffer: GBuffer
    rsm: Rsm
    loop_cap: int | None = None  # Gpu.loop_cap: lavapipe's loop iterations per invocation
    kernel_shape: str = "gpu"  # Gpu.kernel_shape: "cpu" or "gpu", for kernels written both ways


@dataclass(frozen=True)
class Method:
    name: str
    summary: str  # one line, for --help and the docs
    build: Callable[[FrameGraph, FrameInputs, object], Texture | None]
    settings: type | None = None  # its settings dataclass (CLI flags --<name>-<field>)
    # configurations for tools/sweep.py (quick and full) and tools/temporal.py: dicts of
    # RenderSettings fields (rsm_size) and fields of `settings`
    sweep: tuple[dict, ...] = ({"rsm_size": 256},)
    sweep_quick: tuple[dict, ...] = ({"rsm_size": 256},)
    temporal: tuple[dict, ...] = ()
    colour: str = "#7f7f7f"  # in charts
    needs_rsm: bool = True  # False: no RSM is rendered, and `build` is not called
    # whether its estimate at a surface point depends on where the pixel grid lies (patterns
    # rotated per pixel, interleaved classes, a low-resolution pass), given its settings: then
    # a moving camera moves that pattern over the surfaces, and the temporal average follows the
    # camera (frame/temporal.py)
    pixel_grid: Callable[[object], bool] = lambda settings: False


def storage(device: wgpu.GPUDevice, label: str, data) -> wgpu.GPUBuffer:
    """A constant input of a method's passes (settings, patterns), uploaded once."""
    return device.create_buffer_with_data(label=label, data=data.tobytes(),
                                          usage=wgpu.BufferUsage.STORAGE)
