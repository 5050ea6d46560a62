"""The renderer: a scene, a method (which passes) and settings, built once into a frame graph."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, make_dataclass, replace

import numpy as np
import wgpu

from ..core.device import Gpu
from ..core.errors import UserError
from ..core.graph import FrameGraph, FrameTiming
from ..core.settings import setting
from ..methods.registry import METHODS, REGISTRY, FrameInputs
from ..scene.gpu_scene import GpuScene
from ..scene import validate
from ..scene.loader import Scene
from .add import add_pass
from .composite import composite_pass
from .direct import direct_pass
from .gbuffer import gbuffer_pass
from .rsm import rsm_pass
from .shadow import shadow_pass
from .temporal import (
    PARAMS_LAYOUT as TEMPORAL_LAYOUT,
    VIEW_MOTION_STRIDE,
    TemporalSettings,
    blend_weight,
    camera_motion,
    dispatch_args,
    light_motion,
    lit_motion_pass,
    over_lag,
    pack_params,
    temporal_inputs,
    temporal_pass,
)
from .uniforms import (
    FRAME_LAYOUT,
    ShadowSettings,
    camera_values,
    frame_values,
    light_views,
    receiver_samples,
    shadow_sizes,
)


def _render_settings_cls() -> type:
    """The settings of a render: the shared ones, then one field per registered method that has
    settings (named after it, so its flags are --<method>-<field>)."""
    shared = [
        ("rsm_size", int, setting(512, "RSM resolution R, R×R texels (a point light's cube faces: "
                                  "R/2)", 16, 4096)),
        ("exposure", float, setting(1.0, "display: PNG = sRGB(clamp(exposure × radiance))",
                                    1e-6, 1e6)),
        ("kernel_shape", str, setting(
            "auto", "compute kernels written in two shapes (VSGL shading): 'cpu' shades a 4×8 "
            "pixel block per invocation, so that one light load serves 32 pixels (llvmpipe loads "
            "storage buffers lane by lane); 'gpu' one pixel per invocation, an 8×8 workgroup "
            "sharing batches of 64 lights through workgroup memory; 'auto' takes cpu on CPU "
            "adapters (lavapipe/llvmpipe, SwiftShader) and gpu on GPUs",
            choices=("auto", "cpu", "gpu"))),
        ("shadow", ShadowSettings, field(default_factory=ShadowSettings)),
        ("temporal", TemporalSettings, field(default_factory=TemporalSettings)),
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
    """`timing`: per-pass GPU times in each frame's FrameTiming (where the adapter has
    timestamps); without, the frame is timed as a whole and encodes fewer passes (core/graph.py)."""

    def __init__(self, gpu: Gpu, scene: Scene, width: int, height: int, method: str = "direct",
                 settings: RenderSettings = RenderSettings(), *, timing: bool = True):
        if method not in METHODS:
            raise UserError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")
        limit = gpu.device.limits["max-texture-dimension-2d"]
        if not (1 <= width <= limit and 1 <= height <= limit):
            raise UserError(f"image size {width}x{height} outside 1..{limit}")
        # its own copy: set_lights and set_camera move this renderer's lights and camera, not
        # those of the caller's scene or of other renderers made from it (tools/visibility.py's
        # methods after the first rendered with the lights its flicker steps had moved)
        scene = replace(scene, lights=list(scene.lights))
        self.gpu, self.scene, self.method, self.settings = gpu, scene, method, settings
        self.width, self.height, self.timing = width, height, timing
        self.gpu_scene = GpuScene.upload(gpu.device, scene)
        self._receivers = receiver_samples(scene)  # where shadow maps are sized for
        self._rendered = None  # (lights, camera, camera view_proj) of the last frame
        self._temporal_bytes = np.zeros(TEMPORAL_LAYOUT.size, np.uint8)
        self._build()

    def _build(self) -> None:
        """The frame, top to bottom: the G-buffer, then per light view (a spot, each cube face
        of a point light, a directional light) its RSM, its direct light and the method's
        indirect light, the views' contributions summed; then the composite. Pipelines, bind
        groups and textures are made here, once per configuration of lights."""
        device, s = self.gpu.device, self.settings
        size = (self.width, self.height)
        self.views = light_views(self.scene)
        self._layout = _light_layout(self.scene)
        self.frames = [device.create_buffer(
            label=f"frame.view{i}", size=FRAME_LAYOUT.size,
            usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
            for i in range(len(self.views))]
        self._frame_bytes = [np.zeros(FRAME_LAYOUT.size, np.uint8) for _ in self.frames]
        self._pack_uniforms()
        g = self.graph = FrameGraph(self.gpu, self.timing)
        m = REGISTRY[self.method]
        self.gbuffer = gbuffer_pass(g, self.frames[0], self.gpu_scene, size)
        # shadow maps sized for this camera once, when the graph is built (not per frame)
        self.shadow_sizes = shadow_sizes(self.scene, self.views, *size, s.shadow,
                                         self._receivers)
        self.shadows, self.rsms, direct, indirect = [], [], None, None
        averaged = m.needs_rsm and s.temporal.frames > 1
        self._follow_camera = s.temporal.follows(
            m.pixel_grid(getattr(s, m.name) if m.settings else None))
        self._temporal_steady = False  # new buffers: written at the next frame
        self._dispatched_still = None  # which accumulate entry the dispatch buffers run
        if averaged:
            temporal = temporal_inputs(g, len(self.views))
            self._motion_bytes = np.zeros(temporal.motion.size, np.uint8)
        for i, (view, frame, side) in enumerate(zip(self.views, self.frames, self.shadow_sizes)):
            shadow = shadow_pass(g, frame, self.gpu_scene, side)
            self.shadows.append(shadow)
            d = direct_pass(g, frame, self.gbuffer, shadow)
            direct = d if direct is None else add_pass(g, direct, d, "direct")
            if not m.needs_rsm:
                continue
            rsm = rsm_pass(g, frame, self.gpu_scene, view.rsm_size(s.rsm_size))
            self.rsms.append(rsm)
            if averaged:
                lit_motion_pass(g, frame, rsm, temporal, i)
            inputs = FrameInputs(device, frame, self.gpu_scene, self.gbuffer, rsm,
                                 self.gpu.loop_cap, self.gpu.kernel_shape(s.kernel_shape))
            ind = m.build(g, inputs, getattr(s, m.name) if m.settings else None)
            indirect = ind if indirect is None else add_pass(g, indirect, ind, "indirect")
        self.direct = direct
        self.temporal = None
        if averaged:
            self.temporal = temporal_pass(g, self.frames[0], temporal, self.gbuffer, indirect)
            indirect = self.temporal.filtered
        # no indirect light: a texture no pass writes, which reads as zeros
        self.indirect = indirect or g.texture("radiance.indirect", "rgba32float", size)
        self.total, self.display = composite_pass(g, self.frames[0], self.direct, self.indirect)
        g.compile()

    def _pack_uniforms(self, camera: dict | None = None) -> None:
        """Matrices and light constants, recomputed only when the camera or a light changes
        (`camera`: camera_values, if already computed)."""
        camera = camera or camera_values(self.scene, self.width, self.height)
        self._view_proj = camera["view_proj"]
        for view, out in zip(self.views, self._frame_bytes):
            FRAME_LAYOUT.pack(frame_values(camera, view, self.settings.rsm_size,
                                           shadow=self.settings.shadow,
                                           exposure=self.settings.exposure), out=out)
        self._uniforms_dirty = True

    def _write_uniforms(self) -> None:
        """Upload the Frame uniforms if the camera or a light moved since the last frame."""
        if self._uniforms_dirty:
            for buf, data in zip(self.frames, self._frame_bytes):
                self.gpu.device.queue.write_buffer(buf, 0, data)
            self._uniforms_dirty = False
        if self.temporal is not None:
            self._write_temporal()
        self._rendered = (self.scene.lights, self.scene.camera, self._view_proj)

    def _write_temporal(self) -> None:
        """The average's blend weight from how far the lights and the camera moved since the
        last frame (frame/temporal.py)."""
        s = self.settings.temporal
        current = self.scene.lights
        moves = [(0.0, 0.0)] * len(current)  # (δ, θ) per light
        camera, prev_view_proj = 0.0, self._view_proj
        if self._rendered is not None:
            lights, cam, prev_view_proj = self._rendered
            if lights is not current:
                # another number or type of lights rebuilt the graph: its history is empty
                moves = [light_motion(a, b) if type(a) is type(b) else (math.inf, math.inf)
                         for a, b in zip(lights, current)] if len(lights) == len(current) \
                    else [(math.inf, math.inf)] * len(current)
            # the same view matrix is the same view, whatever Camera object holds it
            if cam is not self.scene.camera and not np.array_equal(prev_view_proj, self._view_proj):
                camera = camera_motion(cam, self.scene.camera)
        steady = camera == 0 and not any(map(any, moves))
        if steady and self._temporal_steady:
            return  # the buffers already hold a still frame's parameters
        self._temporal_steady = steady
        records = self._motion_bytes.view(np.float32).reshape(-1, VIEW_MOTION_STRIDE // 4)
        for record, view in zip(records, self.views):
            delta, theta = moves[next(i for i, light in enumerate(current) if light is view.light)]
            record[:2] = over_lag(s, delta), over_lag(s, theta)
        still = camera == 0
        pack_params(s, blend_weight(s, camera), self._view_proj if still else prev_view_proj,
                    self._follow_camera, self._temporal_bytes)
        queue = self.gpu.device.queue
        if still != self._dispatched_still:
            for buf, words in zip((self.temporal.inputs.still_dispatch,
                                   self.temporal.inputs.moving_dispatch),
                                  dispatch_args(self.temporal.filtered.size, still)):
                queue.write_buffer(self.graph.gpu_buffer(buf), 0, words)
            self._dispatched_still = still
        queue.write_buffer(self.temporal.inputs.params, 0, self._temporal_bytes)
        queue.write_buffer(self.graph.gpu_buffer(self.temporal.inputs.motion), 0,
                           self._motion_bytes)

    def set_lights(self, lights) -> None:
        """New lights, taking effect at the next frame: moved lights only update the uniforms;
        another number or type of lights rebuilds the frame graph. Validated as the loader
        validates a scene file's (a SceneError naming the light and field, nothing changed)."""
        fail = validate.api_fail("set_lights")
        if not isinstance(lights, (list, tuple)) or not lights:
            raise fail("lights", f"must be a non-empty list of lights, got {lights!r}")
        self.scene.lights = [validate.light(light, fail, f"lights[{i}]")
                             for i, light in enumerate(lights)]
        if _light_layout(self.scene) == self._layout:
            self.views = light_views(self.scene, self.views)
            self._pack_uniforms()
        else:
            self._build()

    def set_light(self, light) -> None:
        """Replace the first light (e.g. move the spot)."""
        self.set_lights([light, *self.scene.lights[1:]])

    def set_camera(self, camera) -> None:
        """Move the camera: uniforms only, unless its view needs other shadow-map sizes (a power
        of two apart), when the graph is rebuilt from the device's cached pipelines. Validated
        as the loader validates a scene file's camera."""
        self.scene.camera = validate.camera(camera, validate.api_fail("set_camera"))
        camera = camera_values(self.scene, self.width, self.height)
        sizes = shadow_sizes(self.scene, self.views, self.width, self.height,
                             self.settings.shadow, self._receivers, camera["view_proj"])
        if sizes != self.shadow_sizes:
            self._build()
        else:
            self._pack_uniforms(camera)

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


def _light_layout(scene: Scene) -> tuple[type, ...]:
    """What the frame graph's shape depends on: how many lights of which type."""
    return tuple(type(light) for light in scene.lights)
