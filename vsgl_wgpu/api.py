"""The Python API: render a scene in one call, or keep a `Renderer` for a frame loop.

    import vsgl_wgpu
    r = vsgl_wgpu.render("cornell_box.json", "vsgl", size=(256, 256), rsm_size=256, vsgl_count=512)
    r.total            # float32 (H, W, 3) linear radiance, row 0 at the top
    r.timings          # {"gbuffer": ms, "shadow": ms, ...} per pass (GPU timestamps where the
                       # adapter has them; else {} and only r.frame_ms, the host's whole frame)
    r.save("out/cornell", tonemap="agx", exposure="auto")

Settings are keywords named like the command-line flags without the dashes (`rsm_size`,
`exposure`, `shadow_pixel_rays`, `vsgl_count`, `rsm_samples`, ...: `vsgl-wgpu render --help` lists
them with ranges), or one method's whole settings object (`vsgl=VsglSettings(...)`, or a dict
of its fields). They are checked against the same ranges as the flags. The scene is a path
(a name that is no file is looked up among the shipped scenes, e.g. "cornell_box.json"), or a
loaded `Scene`, which is not modified.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .core import settings as settings_mod
from .core.data import scene_path
from .core.errors import UserError
from .frame import renderer as _frame
from .scene.loader import Scene, load_scene

RenderSettings = _frame.RenderSettings


@dataclass
class RenderResult:
    direct: np.ndarray  # float32 (H, W, 3) linear radiance, W m⁻² sr⁻¹, row 0 at the top
    indirect: np.ndarray  # zeros for method "direct"
    total: np.ndarray
    method: str
    size: tuple[int, int]  # (width, height)
    device: str
    timings: dict[str, float] = field(default_factory=dict)  # ms per pass (median of the frames)
    frame_ms: float = 0.0  # host time of a whole frame (median), submit to results
    extra: dict[str, np.ndarray] = field(default_factory=dict)  # reference: indirect_novis

    def png(self, exposure: float | str = 1.0, tonemap: str = "clamp",
            image: str = "total") -> np.ndarray:
        """uint8 (H, W, 3) sRGB picture of one image (apps/tonemap.py)."""
        from .apps.tonemap import to_display

        return to_display(getattr(self, image) if image != "indirect_novis"
                          else self.extra[image], exposure, tonemap)

    def save(self, out_dir: str | Path, exposure: float | str = 1.0,
             tonemap: str = "clamp") -> list[Path]:
        """NAME.npy (+ .exr with the `exr` extra) and NAME.png per image, as the CLI writes."""
        from .apps.images import save_radiance

        images = {"direct": self.direct, "indirect": self.indirect, "total": self.total,
                  **self.extra}
        return save_radiance(Path(out_dir), images, None, exposure=exposure, operator=tonemap)


def as_scene(scene: str | Path | Scene, camera: str | None = None) -> Scene:
    """A loaded scene: a copy of a `Scene` (renderers move its camera and lights), or the file
    (`camera`: a glTF camera's name)."""
    if isinstance(scene, Scene):
        return dataclasses.replace(scene, lights=list(scene.lights))
    return load_scene(scene_path(scene), camera=camera)


def make_settings(base: RenderSettings | None = None, **kw) -> RenderSettings:
    """RenderSettings from flag-named keywords (see the module's docstring), range-checked."""
    base = base or RenderSettings()
    nested = {}
    for f in dataclasses.fields(RenderSettings):
        if f.name in kw and dataclasses.is_dataclass(getattr(base, f.name)):
            value = kw.pop(f.name)
            if isinstance(value, dict):
                value = dataclasses.replace(getattr(base, f.name), **value)
            nested[f.name] = value
    flat = _flat_names(RenderSettings)
    if unknown := sorted(set(kw) - set(flat)):
        raise UserError(f"unknown setting(s) {', '.join(unknown)}; settings are "
                        f"{', '.join(sorted(flat))}")
    # the command line's own parser of flags: the same ranges, the same errors
    ns = argparse.Namespace(**{name: None for name in flat})
    for name, value in kw.items():
        setattr(ns, name, value)
    given = settings_mod.from_arguments(ns, RenderSettings)
    out = {}
    for f in dataclasses.fields(RenderSettings):
        if f.name in nested:
            out[f.name] = nested[f.name]
        elif dataclasses.is_dataclass(getattr(base, f.name)):
            sub = {g.name: getattr(getattr(given, f.name), g.name)
                   for g in dataclasses.fields(getattr(base, f.name))
                   if f"{f.name}_{g.name}" in kw}
            out[f.name] = dataclasses.replace(getattr(base, f.name), **sub)
        elif f.name in kw:
            out[f.name] = getattr(given, f.name)
    return dataclasses.replace(base, **out)


def _flat_names(cls, prefix: str = "") -> list[str]:
    names = []
    for f in dataclasses.fields(cls):
        factory = f.default_factory if f.default_factory is not dataclasses.MISSING else None
        if dataclasses.is_dataclass(factory):
            names += _flat_names(factory, prefix + f.name + "_")
        elif "help" in f.metadata:
            names.append(prefix + f.name)
    return names


def _gpu(gpu, adapter: str | None):
    if gpu is not None:
        return gpu
    from .core.device import DeviceSettings, get_gpu

    env = DeviceSettings.from_env()
    return get_gpu(DeviceSettings(adapter=adapter or env.adapter, limits=env.limits))


class Renderer(_frame.Renderer):
    """A scene built once into a method's frame graph, for frame loops: `set_camera(Camera)`,
    `set_lights([...])` / `set_light(light)` between frames (uniforms only, unless the lights'
    number or types change), `render()` for one frame's images and timings. `timing=False`:
    no per-pass times (`timings` is {}, `frame_ms` the whole frame's), and consecutive compute
    passes encode as one (less Python and driver time per frame)."""

    def __init__(self, scene: str | Path | Scene, method: str = "vsgl",
                 size: tuple[int, int] | None = None, *, gpu=None, adapter: str | None = None,
                 settings: RenderSettings | None = None, camera: str | None = None,
                 timing: bool = True, **kw):
        scene = as_scene(scene, camera)
        width, height = size or (scene.width, scene.height)
        super().__init__(_gpu(gpu, adapter), scene, width, height, method,
                         make_settings(settings, **kw), timing=timing)

    def render(self, frames: int = 1) -> RenderResult:
        """Render `frames` frames (timings: the median over them) and read back the last."""
        if frames < 1:
            raise UserError(f"frames must be >= 1, got {frames}")
        timing = [self.frame() for _ in range(frames)]
        images = self.images()
        names = [p.name for p in timing[0].passes]
        return RenderResult(
            direct=images.direct, indirect=images.indirect, total=images.total,
            method=self.method, size=(self.width, self.height), device=self.gpu.description,
            timings={n: float(statistics.median(t.passes[i].ms for t in timing))
                     for i, n in enumerate(names)},
            frame_ms=float(statistics.median(t.host_ms for t in timing)))


def render(scene: str | Path | Scene, method: str = "vsgl", size: tuple[int, int] | None = None,
           *, frames: int = 1, gpu=None, adapter: str | None = None,
           settings: RenderSettings | None = None, spp: int = 64, seed: int = 0,
           camera: str | None = None, **kw) -> RenderResult:
    """Render `scene` with `method` ("direct", "rsm", "vsgl", "ism" or "reference") at `size`
    (width, height; default the scene's). `frames` > 1 renders more frames and reports the
    median pass times; `camera` names a glTF scene's camera. The reference takes `spp` and `seed` and returns indirect_novis in
    `extra`; its timings are {"reference": ms of the whole render}."""
    if method != "reference":
        return Renderer(scene, method, size, gpu=gpu, adapter=adapter, settings=settings,
                        camera=camera, **kw).render(frames)
    from .truth.reference import ReferenceRenderer, ReferenceSettings

    if kw or settings is not None:
        raise UserError("the reference takes spp and seed only, no method settings")
    scene = as_scene(scene, camera)
    width, height = size or (scene.width, scene.height)
    gpu = _gpu(gpu, adapter)
    result = ReferenceRenderer(gpu, scene, width, height,
                               ReferenceSettings(spp=spp, seed=seed)).render()
    return RenderResult(direct=result.direct, indirect=result.indirect, total=result.total,
                        method=method, size=(width, height), device=gpu.description,
                        timings={"reference": result.seconds * 1e3},
                        frame_ms=result.seconds * 1e3,
                        extra={"indirect_novis": result.indirect_novis})
