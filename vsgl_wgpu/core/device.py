"""Adapter and device selection.

The device is requested with the WebGPU default limits (the ones a browser grants) unless the
caller lifts them: wgpu-py would otherwise grant the adapter's maxima and hide portability bugs
(WGPU_NOTES.md). Optional features are requested when the adapter has them and checked after the
request, because wgpu-native drops unsupported ones silently.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import wgpu

from .errors import UserError

# The WebGPU specification's default limits ("Limits" table, WebGPU W3C CR), which every browser
# grants without asking.
WEBGPU_DEFAULT_LIMITS: dict[str, int] = {
    "max-texture-dimension-1d": 8192,
    "max-texture-dimension-2d": 8192,
    "max-texture-dimension-3d": 2048,
    "max-texture-array-layers": 256,
    "max-bind-groups": 4,
    "max-bindings-per-bind-group": 1000,
    "max-dynamic-uniform-buffers-per-pipeline-layout": 8,
    "max-dynamic-storage-buffers-per-pipeline-layout": 4,
    "max-sampled-textures-per-shader-stage": 16,
    "max-samplers-per-shader-stage": 16,
    "max-storage-buffers-per-shader-stage": 8,
    "max-storage-textures-per-shader-stage": 4,
    "max-uniform-buffers-per-shader-stage": 12,
    "max-uniform-buffer-binding-size": 65536,
    "max-storage-buffer-binding-size": 134217728,
    "min-uniform-buffer-offset-alignment": 256,
    "min-storage-buffer-offset-alignment": 256,
    "max-vertex-buffers": 8,
    "max-buffer-size": 268435456,
    "max-vertex-attributes": 16,
    "max-vertex-buffer-array-stride": 2048,
    "max-inter-stage-shader-variables": 16,
    "max-color-attachments": 8,
    "max-color-attachment-bytes-per-sample": 32,
    "max-compute-workgroup-storage-size": 16384,
    "max-compute-invocations-per-workgroup": 256,
    "max-compute-workgroup-size-x": 256,
    "max-compute-workgroup-size-y": 256,
    "max-compute-workgroup-size-z": 64,
    "max-compute-workgroups-per-dimension": 65535,
}

OPTIONAL_FEATURES = ("timestamp-query",)

ADAPTER_ENV = "VSGL_ADAPTER"  # "auto" (default), "gpu" or "cpu" (lavapipe / llvmpipe)
LIMITS_ENV = "VSGL_LIMITS"  # "webgpu" (default) or "adapter"

_NO_ADAPTER_FIX = (
    "no Vulkan adapter found: install a driver (on Debian/Ubuntu: "
    "`apt-get install mesa-vulkan-drivers` for lavapipe) or check VK_ICD_FILENAMES"
)

_timestamp_normalisation_set = False


def _enable_timestamp_normalisation() -> None:
    """Ask wgpu-native to report timestamps in nanoseconds.

    The tick period is not exposed by wgpu-py; wgpu-native can normalise ticks to ns itself, but
    only if told before the first adapter request.
    """
    global _timestamp_normalisation_set
    if _timestamp_normalisation_set:
        return
    try:
        from wgpu.backends.wgpu_native.extras import set_instance_extras

        set_instance_extras(backends=["Vulkan"], flags=["AutomaticTimestampNormalization"])
    except Exception:  # pragma: no cover - instance already created by the caller
        pass
    _timestamp_normalisation_set = True


@dataclass(frozen=True)
class DeviceSettings:
    adapter: str = "auto"  # auto | gpu | cpu
    limits: str = "webgpu"  # webgpu | adapter

    @classmethod
    def from_env(cls) -> "DeviceSettings":
        return cls(
            adapter=os.environ.get(ADAPTER_ENV, "auto").lower(),
            limits=os.environ.get(LIMITS_ENV, "webgpu").lower(),
        )


@dataclass
class Gpu:
    """The adapter and device, with what the device really granted."""

    adapter: wgpu.GPUAdapter
    device: wgpu.GPUDevice
    features: frozenset[str]
    limits_name: str
    description: str = field(default="")
    # built pipelines and their layouts, by what determines them (core/passes.py): a frame graph
    # rebuilt for new lights or shadow-map sizes reuses them instead of recompiling
    pipelines: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def has_timestamps(self) -> bool:
        return "timestamp-query" in self.features

    @property
    def is_cpu(self) -> bool:
        return self.adapter.info.get("adapter_type", "") == "CPU"

    def kernel_shape(self, preference: str = "auto") -> str:
        """The shape of the kernels written both ways (VSGL shading), "cpu" or "gpu": CPU
        adapters (lavapipe/llvmpipe, SwiftShader) run a workgroup as SIMD lanes of one thread
        and gain from several pixels per invocation sharing each light load; GPUs from many
        threads sharing lights through workgroup memory. `preference` "cpu" or "gpu" forces one
        (RenderSettings.kernel_shape)."""
        if preference not in ("auto", "cpu", "gpu"):
            raise UserError(f"kernel shape must be auto, cpu or gpu, not {preference!r}")
        if preference == "auto":
            return "cpu" if self.is_cpu else "gpu"
        return preference

    @property
    def loop_cap(self) -> int | None:
        """The loop iterations one invocation may run, all loops together, or None if unbounded.
        llvmpipe (lavapipe) ends every loop of an invocation once 65535 iterations have run in
        total (gallivm's LP_MAX_TGSI_LOOP_ITERATIONS, outer loops' iterations included): past it
        a shader silently drops work. Measured: one loop of 70 000 runs 65 535 times; 256 × 256
        nested, 65 026 inner iterations."""
        return 65535 if "llvmpipe" in self.adapter.summary.lower() else None


def check_loop_iterations(gpu_loop_cap: int | None, iterations: int, what: str, fix: str) -> None:
    """A clear error instead of lavapipe's silently shortened loops (Gpu.loop_cap)."""
    if gpu_loop_cap is not None and iterations > gpu_loop_cap:
        raise UserError(f"{what} runs {iterations} loop iterations per invocation, and lavapipe "
                        f"stops every loop of an invocation after {gpu_loop_cap} in total "
                        f"(dropping the rest without an error): {fix}")


def _vulkan_adapters() -> list[wgpu.GPUAdapter]:
    try:
        adapters = wgpu.gpu.enumerate_adapters_sync()
    except Exception as exc:  # wgpu-native not loadable, no Vulkan loader...
        raise UserError(f"{_NO_ADAPTER_FIX} ({exc})") from None
    return [a for a in adapters if a.info.get("backend_type") == "Vulkan"]


def choose_adapter(preference: str = "auto") -> wgpu.GPUAdapter:
    """Native GPU first, the CPU (lavapipe) adapter as fallback; `preference` forces one."""
    if preference not in ("auto", "gpu", "cpu"):
        raise UserError(f"adapter must be auto, gpu or cpu, not {preference!r} (${ADAPTER_ENV})")
    adapters = _vulkan_adapters()
    if not adapters:
        raise UserError(_NO_ADAPTER_FIX)
    rank = {"DiscreteGPU": 0, "IntegratedGPU": 1, "VirtualGPU": 2, "CPU": 3}
    adapters.sort(key=lambda a: rank.get(a.info.get("adapter_type", ""), 4))
    if preference == "gpu":
        gpus = [a for a in adapters if a.info.get("adapter_type") != "CPU"]
        if not gpus:
            raise UserError(f"no GPU adapter found (only: {adapters[0].summary}); use --adapter cpu")
        return gpus[0]
    if preference == "cpu":
        cpus = [a for a in adapters if a.info.get("adapter_type") == "CPU"]
        if not cpus:
            raise UserError(_NO_ADAPTER_FIX)
        return cpus[0]
    return adapters[0]


def create_gpu(settings: DeviceSettings | None = None) -> Gpu:
    settings = settings or DeviceSettings.from_env()
    if settings.limits not in ("webgpu", "adapter"):
        raise UserError(f"limits must be webgpu or adapter, not {settings.limits!r} (${LIMITS_ENV})")
    _enable_timestamp_normalisation()
    adapter = choose_adapter(settings.adapter)
    wanted = [f for f in OPTIONAL_FEATURES if f in adapter.features]
    if settings.limits == "webgpu":
        limits = dict(WEBGPU_DEFAULT_LIMITS)
    else:
        limits = {k: v for k, v in adapter.limits.items()}
    device = adapter.request_device_sync(
        label="vsgl_wgpu", required_features=wanted, required_limits=limits
    )
    granted = frozenset(str(f) for f in device.features)
    missing = [f for f in wanted if f not in granted]
    if missing:  # wgpu-native drops features silently; say so instead of timing nothing
        import warnings

        warnings.warn(f"adapter advertised but did not grant: {', '.join(missing)}")
    return Gpu(
        adapter=adapter,
        device=device,
        features=granted & frozenset(OPTIONAL_FEATURES),
        limits_name=settings.limits,
        description=adapter.summary,
    )


def add_device_arguments(parser) -> None:
    """The command line's adapter and limits flags (render and demo)."""
    parser.add_argument("--adapter", choices=("auto", "gpu", "cpu"), default=None,
                        help=f"auto: native GPU first, lavapipe as fallback (default; env {ADAPTER_ENV})")
    parser.add_argument("--adapter-limits", action="store_true",
                        help="request the adapter's maximum limits instead of the WebGPU defaults")


def gpu_from_arguments(args) -> "Gpu":
    env = DeviceSettings.from_env()
    return get_gpu(DeviceSettings(adapter=args.adapter or env.adapter,
                                  limits="adapter" if args.adapter_limits else env.limits))


_cached: dict[DeviceSettings, Gpu] = {}


def get_gpu(settings: DeviceSettings | None = None) -> Gpu:
    """One device per process and settings (creating devices is slow on lavapipe)."""
    settings = settings or DeviceSettings.from_env()
    if settings not in _cached:
        _cached[settings] = create_gpu(settings)
    return _cached[settings]
