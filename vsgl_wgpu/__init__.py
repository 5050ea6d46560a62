"""vsgl_wgpu: real-time one-bounce global illumination (RSM, VSGL, ISM) in WGSL via wgpu-py.

    import vsgl_wgpu
    result = vsgl_wgpu.render("cornell_box.json", method="vsgl", size=(256, 256))
    result.direct, result.indirect, result.total, result.timings

docs/api.md describes the API (vsgl_wgpu/api.py). The names below are imported on first use, so
`import vsgl_wgpu` stays cheap (no wgpu, trimesh or device until something renders).
"""

__version__ = "0.1.0"

_EXPORTS = {
    "render": "api", "Renderer": "api", "RenderResult": "api", "RenderSettings": "api",
    "make_settings": "api",
    "load_scene": "scene.loader", "Scene": "scene.loader", "Camera": "scene.loader",
    "SpotLight": "scene.loader", "PointLight": "scene.loader",
    "DirectionalLight": "scene.loader", "Material": "scene.loader",
    "get_gpu": "core.device",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        from importlib import import_module

        value = getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value  # once
        return value
    raise AttributeError(f"module 'vsgl_wgpu' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
