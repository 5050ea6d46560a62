"""vsgl_wgpu: real-time one-bounce global illumination (RSM, VSGL, ISM) in WGSL via wgpu-py."""

__version__ = "0.1.0"
