"""The ground-truth one-bounce reference: progressive GPU path sampling of CONVENTIONS.md.

One compute pass (wgsl/truth/reference.wgsl) per `spp_per_pass` samples per pixel; the GPU keeps the
per-pixel running mean and M2 of direct, indirect, indirect_novis and total. Everything is
allocated in the constructor; a pass writes 12 bytes of pass state, dispatches, and reads back
the ray count (plus the indirect statistics when an error estimate is wanted).

Error estimate (`rel_error`): the expected relMSE of the indirect image against its limit, by
CONVENTIONS.md's definition with the unknown difference replaced by the variance of the mean,

    rel_error = sqrt( mean over pixels and channels of  var_of_mean / (mean² + 1e-2) ),

so `target_rel_error = sqrt(1e-3)` stops when the reference itself has relMSE ≈ 1e-3.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
import wgpu

from ..core.device import Gpu
from ..core.shaders import load_shader, struct_layout
from ..scene.gpu_scene import material_table, shader_constants, surface_words
from ..scene.lights import light_power, pack_lights
from ..scene.loader import Scene
from .bvh import GpuBvh

SHADER = "truth/reference.wgsl"
WORKGROUP = 8
IMAGES = ("direct", "indirect", "indirect_novis", "total")  # order of the GPU statistics
REL_EPS = 1e-2  # ε of CONVENTIONS.md's relMSE
RAY_OFFSET_REL = 1e-5  # ray origins lifted off surfaces by this × the scene's coordinate scale


@dataclass(frozen=True)
class ReferenceSettings:
    """Stop at whichever comes first: `spp`, `time_limit_s` or `target_rel_error` (None: unused;
    at least one must be set)."""

    spp: int | None = 64
    time_limit_s: float | None = None
    target_rel_error: float | None = None
    seed: int = 0
    spp_per_pass: int = 4

    def __post_init__(self):
        if self.spp is None and self.time_limit_s is None and self.target_rel_error is None:
            raise ValueError("ReferenceSettings: set spp, time_limit_s or target_rel_error")
        if self.spp is not None and self.spp < 1:
            raise ValueError(f"ReferenceSettings.spp must be >= 1, got {self.spp}")
        if self.spp_per_pass < 1:
            raise ValueError(f"ReferenceSettings.spp_per_pass must be >= 1, got {self.spp_per_pass}")


@dataclass
class ReferenceResult:
    direct: np.ndarray  # float32 (H, W, 3) linear radiance, row 0 top
    indirect: np.ndarray
    indirect_novis: np.ndarray
    total: np.ndarray
    variance: dict[str, np.ndarray]  # per image: variance of the mean (inf below 2 spp)
    spp: int
    seconds: float  # wall time of render(), GPU work and readbacks included
    rays: int  # BVH queries: camera, shadow, bounce (one per all-hits query) and light rays
    rel_error: float
    passes: int = 0

    @property
    def rays_per_second(self) -> float:
        return self.rays / self.seconds if self.seconds > 0 else 0.0


def relative_error(mean: np.ndarray, var_of_mean: np.ndarray) -> float:
    return float(math.sqrt(np.mean(var_of_mean / (mean * mean + REL_EPS))))


class ReferenceRenderer:
    def __init__(self, gpu: Gpu, scene: Scene, width: int, height: int, settings: ReferenceSettings):
        self.gpu, self.scene, self.settings = gpu, scene, settings
        self.width, self.height = width, height
        device = gpu.device
        self.device = device
        n = width * height
        self._n = n
        self.bvh = GpuBvh.upload(device, scene.triangles, scene.material_ids)
        # albedo texels, then per triangle its corner shading normals and UVs
        words, self._shading_offset = surface_words(scene)

        self._params = device.create_buffer_with_data(
            label="reference.params",
            data=self._pack_params().tobytes(),
            usage=wgpu.BufferUsage.UNIFORM,
        )
        self._materials = device.create_buffer_with_data(
            label="reference.materials", data=material_table(scene).tobytes(), usage=wgpu.BufferUsage.STORAGE
        )
        self._lights = device.create_buffer_with_data(
            label="reference.lights", data=pack_lights(scene.lights).tobytes(), usage=wgpu.BufferUsage.STORAGE
        )
        self._pass = device.create_buffer_with_data(
            label="reference.pass", data=self._pack_pass_state().tobytes(),
            usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST,
        )
        stat_usage = wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC | wgpu.BufferUsage.COPY_DST
        # one buffer for the running means (first) and M2s: the WebGPU default of 8 storage
        # buffers per stage is used up, and the surface buffer (textures, smooth normals) needed one
        self._stat_bytes = len(IMAGES) * n * 16
        self._stats = device.create_buffer(label="reference.stats", size=2 * self._stat_bytes,
                                           usage=stat_usage)
        self._surface = device.create_buffer_with_data(
            label="reference.surface", data=words.tobytes(), usage=wgpu.BufferUsage.STORAGE)
        self._rays = device.create_buffer(label="reference.rays", size=4, usage=stat_usage)
        # staging: [ray count (256 B slot) | indirect mean | indirect m2]
        self._ind_off = IMAGES.index("indirect") * n * 16
        self._staging = device.create_buffer(
            label="reference.staging",
            size=256 + 2 * n * 16,
            usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST,
        )
        self._pass_data = np.zeros(3, np.uint32)  # the per-pass words of PassState
        self._ind = np.zeros((2, n, 4), np.float32)  # indirect mean, m2 read back per pass

        module = device.create_shader_module(label=SHADER, code=load_shader(SHADER))
        self._pipeline = device.create_compute_pipeline(
            label="reference", layout="auto",
            compute={"module": module, "entry_point": "main", "constants": {
                **shader_constants(scene), "smooth_normals": float(scene.vertex_normals is not None)}}
        )
        self._bind0 = device.create_bind_group(
            label="reference",
            layout=self._pipeline.get_bind_group_layout(0),
            entries=[
                {"binding": 0, "resource": {"buffer": self._params}},
                {"binding": 1, "resource": {"buffer": self._materials}},
                {"binding": 2, "resource": {"buffer": self._pass}},
                {"binding": 3, "resource": {"buffer": self._stats}},
                {"binding": 4, "resource": {"buffer": self._surface}},
                {"binding": 5, "resource": {"buffer": self._rays}},
                {"binding": 6, "resource": {"buffer": self._lights}},
            ],
        )
        self._bind1 = self.bvh.bind_group(device, self._pipeline.get_bind_group_layout(1))
        self._groups = (math.ceil(width / WORKGROUP), math.ceil(height / WORKGROUP))

    def _pack_params(self) -> np.ndarray:
        scene = self.scene
        pts = scene.triangles.reshape(-1, 3)
        lo, hi = scene.bounds
        scale = max(float(np.abs(pts).max()), float(np.max(hi - lo)), float(np.abs(scene.camera.eye).max()))
        right, up, forward = scene.camera.pinhole(self.width, self.height)
        centre, radius = scene.bounding_sphere
        return struct_layout(SHADER, "RefParams").pack(
            {
                "eye": np.array([*scene.camera.eye, RAY_OFFSET_REL * scale]),  # .w: the ray offset
                "cam_right": np.array([*right, 0.0]),
                "cam_up": np.array([*up, 0.0]),
                "cam_forward": np.array([*forward, 0.0]),
                "scene_sphere": np.array([*centre, radius]),
                "width": self.width,
                "height": self.height,
                "seed": self.settings.seed & 0xFFFFFFFF,
                "shading_offset": self._shading_offset,
            }
        )

    def _pack_pass_state(self) -> np.ndarray:
        """`struct PassState` before the first pass: pass 0, the light count, then per light
        (cumulative probability, P_k) with P_k ∝ its power (mean over channels; uniform if every
        light is black). The last light with P_k > 0 gets a cumulative probability of exactly 1."""
        lights = self.scene.lights
        radius = self.scene.bounding_sphere[1]
        power = np.array([float(np.mean(light_power(light, radius))) for light in lights])
        p = power / power.sum() if power.sum() > 0 else np.full(len(lights), 1 / len(lights))
        cdf = np.cumsum(p)
        cdf[np.flatnonzero(p)[-1]:] = 1.0
        out = np.zeros(4 + 2 * len(lights), np.float32)
        out[3:4].view(np.uint32)[0] = len(lights)
        out[4:] = np.column_stack([cdf, p]).reshape(-1)
        return out

    def _run_pass(self, index: int, done: int, samples: int, want_error: bool) -> int:
        """One pass; returns its ray count (and fills self._ind when want_error)."""
        device, n = self.device, self._n
        self._pass_data[:] = (index, done, samples)
        device.queue.write_buffer(self._pass, 0, self._pass_data)
        enc = device.create_command_encoder()
        enc.clear_buffer(self._rays)
        cp = enc.begin_compute_pass()
        cp.set_pipeline(self._pipeline)
        cp.set_bind_group(0, self._bind0)
        cp.set_bind_group(1, self._bind1)
        cp.dispatch_workgroups(*self._groups, 1)
        cp.end()
        enc.copy_buffer_to_buffer(self._rays, 0, self._staging, 0, 4)
        size = 256
        if want_error:
            enc.copy_buffer_to_buffer(self._stats, self._ind_off, self._staging, 256, n * 16)
            enc.copy_buffer_to_buffer(self._stats, self._stat_bytes + self._ind_off, self._staging,
                                      256 + n * 16, n * 16)
            size += 2 * n * 16
        device.queue.submit([enc.finish()])
        self._staging.map_sync(wgpu.MapMode.READ, 0, size)  # also the wait for the GPU
        view = self._staging.read_mapped(0, size, copy=False)
        rays = int(np.frombuffer(view, np.uint32, 1)[0])
        if want_error:
            self._ind.reshape(-1)[:] = np.frombuffer(view, np.float32, 2 * n * 4, 256)
        del view
        self._staging.unmap()
        return rays

    def _indirect_error(self, spp: int) -> float:
        if spp < 2:
            return math.inf
        mean, m2 = self._ind[0, :, :3], self._ind[1, :, :3]
        return relative_error(mean, m2 / (spp * (spp - 1)))

    # --- progressive use (the demo's error view): reset, then step while nothing moves ---------

    def reset(self) -> None:
        """Start a fresh accumulation."""
        enc = self.device.create_command_encoder()
        enc.clear_buffer(self._stats)
        self.device.queue.submit([enc.finish()])
        self.spp_done = self.passes_done = 0

    def step(self, samples: int, want_error: bool = False) -> int:
        """One progressive pass of `samples` spp; returns the rays it traced."""
        rays = self._run_pass(self.passes_done, self.spp_done, samples, want_error)
        self.spp_done += samples
        self.passes_done += 1
        return rays

    @property
    def mean_buffer(self) -> wgpu.GPUBuffer:
        """The running means on the GPU: array<vec4<f32>>, one W×H row-major image per name of
        IMAGES, in that order (see `image_offset`), at the start of the statistics buffer."""
        return self._stats

    def image_offset(self, name: str) -> int:
        """Where image `name` starts in `mean_buffer`, in vec4 elements."""
        return IMAGES.index(name) * self.width * self.height

    def render(self, progress: Callable[[int, int, float], None] | None = None) -> ReferenceResult:
        s = self.settings
        want_error = progress is not None or s.target_rel_error is not None
        self.reset()
        start = time.perf_counter()
        rays, err, pass_time = 0, math.inf, 0.0
        while s.spp is None or self.spp_done < s.spp:
            if s.time_limit_s is not None and self.passes_done > 0:
                if time.perf_counter() - start + pass_time > s.time_limit_s:
                    break  # the next pass would end after the limit
            samples = (s.spp_per_pass if s.spp is None
                       else min(s.spp_per_pass, s.spp - self.spp_done))
            t0 = time.perf_counter()
            rays += self.step(samples, want_error)
            pass_time = time.perf_counter() - t0
            if want_error:
                err = self._indirect_error(self.spp_done)
            if progress is not None:
                progress(self.passes_done, self.spp_done, err)
            if s.target_rel_error is not None and err <= s.target_rel_error:
                break
        seconds = time.perf_counter() - start
        done, passes = self.spp_done, self.passes_done

        mean, m2 = self._read_stats()
        shape = (len(IMAGES), self.height, self.width, 3)
        mean = mean[:, :3].reshape(shape)
        var = (m2[:, :3] / (done * (done - 1)) if done > 1 else np.full_like(m2[:, :3], np.inf)).reshape(shape)
        images = {name: np.ascontiguousarray(mean[i]) for i, name in enumerate(IMAGES)}
        variance = {name: np.ascontiguousarray(var[i]) for i, name in enumerate(IMAGES)}
        rel = relative_error(images["indirect"], variance["indirect"]) if done > 1 else math.inf
        return ReferenceResult(
            direct=images["direct"],
            indirect=images["indirect"],
            indirect_novis=images["indirect_novis"],
            total=images["total"],
            variance=variance,
            spp=done,
            seconds=seconds,
            rays=rays,
            rel_error=rel,
            passes=passes,
        )

    def _read_stats(self) -> tuple[np.ndarray, np.ndarray]:
        q = self.device.queue
        stats = np.frombuffer(q.read_buffer(self._stats), np.float32).reshape(2, -1, 4)
        mean, m2 = stats[0], stats[1]
        return mean.astype(np.float32), m2.astype(np.float32)
