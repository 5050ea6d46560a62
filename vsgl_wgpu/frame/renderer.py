"""The renderer: a scene, a method (which passes) and settings, built once into a frame graph."""

from __future__ import annotations

from dataclasses import dataclass, field, make_dataclass

import numpy as np
import wgpu

from ..core.device import Gpu
from ..core.errors import UserError
from ..core.graph import FrameGraph, FrameTiming
from ..core.settings import setting
from ..methods.registry import METHODS, REGISTRY, FrameInputs
from ..scene.gpu_scene import GpuScene
from ..scene.loader import Scene
from .composite import composite_pass
from .direct import direct_pass
from .gbuffer import gbuffer_pass
from .rsm import rsm_pass
from .uniforms import FRAME_LAYOUT, ShadowSettings, frame_values


def _render_settings_cls() -> type:
    """The settings of a render: the shared ones, then one field per registered method that has
    settings (named after it, so its flags are --<method>-<field>)."""
    shared = [
        ("rsm_size", int, setting(512, "RSM (and shadow map) resolution R, R×R texels", 16, 4096)),
        ("exposure", float, setting(1.0, "display: PNG = sRGB(clamp(exposure × radiance))",
                                    1e-6, 1e6)),
        ("shadow", ShadowSettings, field(default_factory=ShadowSettings)),
    ]
    own = [(m.name, m.settings, field(default_factory=m.settings))
           for m in REGISTRY.values() if m.settings is not None]
    cls = make_dataclass("RenderSettings", shared + own, frozen=True)
    cls.__module__ = __name__
    return cls


RenderSettings = _render_settings_cls()


@dataclass
class Images:
    direct: np.ndarray  # float32 (H, W, 3) linear radiance, row 0 at the top
    indirect: np.ndarray
    total: np.ndarray
    display: np.ndarray  # uint8 (H, W, 3) sRGB


class Renderer:
    def __init__(self, gpu: Gpu, scene: Scene, width: int, height: int, method: str = "direct",
                 settings: RenderSettings = RenderSettings()):
        if method not in METHODS:
            raise UserError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")
        limit = gpu.device.limits["max-texture-dimension-2d"]
        if not (1 <= width <= limit and 1 <= height <= limit):
            raise UserError(f"image size {width}x{height} outside 1..{limit}")
        kinds = [type(light).__name__ for light in scene.lights]
        if kinds != ["SpotLight"]:
            # the raster frame is wired for one spot (its RSM, shadow and Frame uniform); the
            # reference renders any lights
            raise UserError(f"{scene.path}: method {method} renders exactly one spot light so "
                            f"far; this scene has {', '.join(kinds)} (use --method reference)")
        self.gpu, self.scene, self.method, self.settings = gpu, scene, method, settings
        self.width, self.height = width, height
        device = gpu.device
        self.gpu_scene = GpuScene.upload(device, scene)
        self.frame_buffer = device.create_buffer(
            label="frame", size=FRAME_LAYOUT.size,
            usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST,
        )
        self._frame_bytes = np.zeros(FRAME_LAYOUT.size, np.uint8)
        self._pack_uniforms()
        # the frame, top to bottom: G-buffer and RSM (shared), direct light, the method's
        # indirect light, composite
        g = self.graph = FrameGraph(gpu)
        frame = self.frame_buffer
        self.gbuffer = gbuffer_pass(g, frame, self.gpu_scene, (width, height))
        self.rsm = rsm_pass(g, frame, self.gpu_scene, settings.rsm_size)
        self.direct = direct_pass(g, frame, self.gbuffer, self.rsm)
        m = REGISTRY[method]
        inputs = FrameInputs(device, frame, self.gpu_scene, self.gbuffer, self.rsm, gpu.loop_cap)
        indirect = m.build(g, inputs, getattr(settings, m.name) if m.settings else None)
        # no indirect light: a texture no pass writes, which reads as zeros
        self.indirect = indirect or g.texture("radiance.indirect", "rgba32float", (width, height))
        self.total, self.display = composite_pass(g, frame, self.direct, self.indirect)
        g.compile()

    def _pack_uniforms(self) -> None:
        """Matrices and light constants, recomputed only when the camera or light changes."""
        values = frame_values(
            self.scene, self.width, self.height, self.settings.rsm_size,
            shadow=self.settings.shadow, exposure=self.settings.exposure,
        )
        FRAME_LAYOUT.pack(values, out=self._frame_bytes)
        self._uniforms_dirty = True

    def _write_uniforms(self) -> None:
        """Upload the Frame uniform if the camera or light moved since the last frame."""
        if self._uniforms_dirty:
            self.gpu.device.queue.write_buffer(self.frame_buffer, 0, self._frame_bytes)
            self._uniforms_dirty = False

    def set_light(self, light) -> None:
        """Move the spot (a new SpotLight); takes effect at the next frame."""
        self.scene.light = light
        self._pack_uniforms()

    def set_camera(self, camera) -> None:
        self.scene.camera = camera
        self._pack_uniforms()

    def frame(self) -> FrameTiming:
        """Render one frame and wait for it."""
        return self.graph.run_frame(before_submit=self._write_uniforms)

    def images(self) -> Images:
        g = self.graph
        return Images(
            direct=g.read_texture(self.direct)[..., :3],
            indirect=g.read_texture(self.indirect)[..., :3],
            total=g.read_texture(self.total)[..., :3],
            display=g.read_texture(self.display)[..., :3],
        )
