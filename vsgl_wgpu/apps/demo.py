"""The windowed real-time demo: `python -m vsgl_wgpu demo [SCENE]`.

A rendercanvas window (glfw; Qt where it is imported; the Jupyter backend in a notebook) that
renders continuously: orbit camera, lights to add, select, move and delete, method switching
(generic over `renderer.METHODS`), views total / direct / indirect / error against a progressive
reference, per-pass GPU ms and fps in the title, screenshots with the float images.

Frame loop (`Demo.draw`): acquire the canvas texture (a minimised / occluded window raises
wgpu's DrawCancelled there, and rendercanvas skips the frame), render one frame of the method
(`Renderer.frame`), maybe one pass of the reference, and blit the chosen view into the canvas
texture (`passes/present.py`). Pipelines, bind groups and textures are built when the method,
the window size, the reference or the number or types of lights change, never per frame; camera
and light moves repack the renderer's uniforms once per frame at most. The cached renderers of
other methods catch up on camera and lights (`Renderer.set_lights`) when chosen again, rather
than on every move. A resize rebuilds the renderer at the new size once the size has been
stable for RESIZE_SETTLE_S (the blit scales the old image meanwhile).

Staying interactive (`--target-ms`, default 33; issue #17: VSGL's defaults at 320×240 ran at
0.8–0.9 fps on lavapipe): while the camera or a light moves, the frame renders at the
resolution a feedback controller picks from a fixed ladder for the measured frame time
(apps/pacing.py), upscaled by the present pass, with the settings the budget chooser picks for
the target on this adapter and scene where it has measurements (apps/budget.py; otherwise the
given ones). Once camera and lights are still for REFINE_SETTLE_S (or a screenshot or an
exposure metering asks), one frame renders at full resolution with the given settings
('refining'), then the picture is held: no method frame is rendered until something changes
(the methods are deterministic, so more frames of a still view would add nothing; the error
view's reference keeps accumulating). The renderers of the ladder's sizes and of the refined
state are built when first needed and kept until the window's size changes.

The demo never opens a window without a display: glfw aborts the whole process then, so the
display is checked first and the command exits with status 2 and one line.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import socket
import sys
import time
import traceback
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..core.data import shipped_path
from ..core.device import add_device_arguments
from ..core.errors import UserError
from ..scene.loader import DirectionalLight, PointLight, SpotLight, light_spec
from ..core.settings import finite_float
from .orbit import Orbit, move_light, placed_light
from .tonemap import TONEMAPS
from .scene_arg import add_scene_arguments, load_scene_arg

VIEWS = ("total", "direct", "indirect", "error")
DEFAULT_SCENE = shipped_path("scenes", "cornell_box.json")
RESIZE_SETTLE_S = 0.15  # rebuild the renderer once the window size is stable this long
REFERENCE_SETTLE_S = 0.25  # restart the reference once camera and light are still this long
REFINE_SETTLE_S = 0.25  # with a frame-time target: refine once camera and lights are still this long
DEFAULT_TARGET_MS = 33.0  # 30 fps while the view moves
TITLE_PERIOD_S = 0.5
WARMUP_FRAMES = 3  # left out of the summary's fps (shader compilation, first present)
LIGHT_STEP_REL = 0.02  # a light key moves it by this × the scene's diagonal
LIGHT_TURN_DEG = 5.0  # an arrow key turns a directional light by this
NEW_LIGHT_KEYS = {"c": SpotLight, "p": PointLight, "u": DirectionalLight}  # cone, point, sun
LIGHT_NAMES = {SpotLight: "spot", PointLight: "point", DirectionalLight: "directional"}
EXPOSURE_STEP = 2 ** 0.5

HELP = """\
vsgl_wgpu demo — controls
  left drag            rotate the camera about its pivot
  right / middle drag  pan (the point under the pointer follows it)
  wheel                zoom
  Shift + left drag    move the selected light in the image plane (a spot keeps aiming at its
                       target); turn a directional light (its sky point follows the pointer)
  Shift + right drag   move the selected spot's aim point in the image plane
  arrows, PgUp/PgDn    move the selected light right/left, forward/back, up/down (arrows turn
                       a directional light)
  Shift + arrows/PgUp  move the selected spot's aim point instead
  c / p / u            add a spot / point / directional light where the camera looks (selected)
  Tab, Shift + Tab     select the next / previous light (shown in the title)
  Delete, Backspace    delete the selected light (never the last one)
  1..9 / m, M          choose a method / next, previous method ({methods})
  t d i e / v          view total, direct, indirect, error vs the reference / next view
  + / -                exposure up / down (×√2)
  x                    meter the exposure (log-average luminance of the view to 0.18)
  o                    next tone map (clamp, aces, agx)
  ] / [                error view gain up / down (×2)
  r                    reset camera and lights to the scene's
  s                    save a screenshot, the float images and the view state (--out)
  h, ?, F1             print this help
  q, Escape            quit"""


def _size(text: str) -> tuple[int, int]:
    m = re.match(r"^(\d+)x(\d+)$", text)
    if not m or int(m.group(1)) < 1 or int(m.group(2)) < 1:
        raise argparse.ArgumentTypeError(f"size must be WxH (e.g. 640x480), got {text!r}")
    return int(m.group(1)), int(m.group(2))


# --- command line --------------------------------------------------------------------------------


def add_demo_parser(subparsers) -> argparse.ArgumentParser:
    from ..core import settings as settings_mod
    from ..frame.renderer import METHODS, RenderSettings

    d = subparsers.add_parser(
        "demo",
        help="interactive window: orbit camera, moving light, methods and views side by side",
        description="Open a window that renders SCENE continuously (rendercanvas: glfw, or Qt "
        "where imported). Press h in the window for the controls.",
        epilog=HELP.format(methods=", ".join(METHODS)),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    d.add_argument("scene", type=Path, nargs="?", default=DEFAULT_SCENE,
                   help="scene file, JSON or glTF (default scenes/cornell_box.json)")
    d.add_argument("--camera", default=None, metavar="NAME",
                   help="glTF scenes: the camera (or camera node) of this name (default the first)")
    add_scene_arguments(d)
    d.add_argument("--method", default=METHODS[0], choices=METHODS, help="initial method")
    d.add_argument("--view", default="total", choices=VIEWS, help="initial view")
    d.add_argument("--size", type=_size, default=None,
                   help="window size WxH (default: the scene's render size, else 256x256)")
    d.add_argument("--render-scale", type=finite_float, default=1.0,
                   help="render at this fraction of the window's pixels, blit upscaled (0.1..1)")
    d.add_argument("--target-ms", type=finite_float, default=DEFAULT_TARGET_MS,
                   help="frame-time target while the view moves: a lower resolution and the "
                   "budget chooser's settings while moving, full resolution when still (0: "
                   f"every frame at --render-scale; default {DEFAULT_TARGET_MS:g})")
    d.add_argument("--spin", type=finite_float, default=0.0, metavar="PX",
                   help="turn the camera by a drag of PX pixels every frame (a moving view "
                   "without input: headless frame-rate measurements with --max-frames)")
    d.add_argument("--out", type=Path, default=Path("out/demo"),
                   help="directory for screenshots and float images (key s)")
    d.add_argument("--max-fps", type=finite_float, default=60.0, help="frame rate cap (default 60)")
    d.add_argument("--max-frames", type=int, default=None,
                   help="quit after this many frames and print the frame statistics")
    d.add_argument("--error-gain", type=finite_float, default=4.0,
                   help="error view: |Δ luminance| × exposure × gain (default 4)")
    d.add_argument("--reference-spp", type=int, default=1024,
                   help="error view: the progressive reference stops at this many samples/pixel")
    d.add_argument("--reference-spp-per-pass", type=int, default=1,
                   help="error view: reference samples per pixel added each frame")
    add_device_arguments(d)
    settings_mod.add_arguments(d, RenderSettings)
    from .tonemap import add_display_arguments
    add_display_arguments(d)
    return d


def display_problem() -> str | None:
    """Why no window can open here (None: it can). glfw aborts the process without a display,
    so this runs before rendercanvas.auto is imported."""
    env = os.environ
    forced = env.get("RENDERCANVAS_FORCE_OFFSCREEN", env.get("WGPU_FORCE_OFFSCREEN", "")).lower()
    if forced in ("1", "true", "yes"):
        return None
    backend = env.get("RENDERCANVAS_BACKEND", env.get("WGPU_GUI_BACKEND", "")).strip().lower()
    if backend and backend not in ("auto", "glfw", "qt", "pyside6", "pyqt6", "pyside2", "pyqt5",
                                   "wx"):
        return None  # jupyter, offscreen...: no native window
    if not sys.platform.startswith("linux"):
        return None
    if env.get("WAYLAND_DISPLAY"):
        return None
    display = env.get("DISPLAY", "")
    if not display:
        return ("no display: DISPLAY and WAYLAND_DISPLAY are unset (run it on a desktop, under "
                "`xvfb-run -a`, or use `render` for offscreen images)")
    m = re.match(r"^(?:unix)?:(\d+)(?:\.\d+)?$", display)
    if m:  # a local X server: is anything listening?
        path = f"/tmp/.X11-unix/X{m.group(1)}"
        for addr in (path, "\0" + path):  # file socket, then Linux abstract socket
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            s.settimeout(1.0)
            try:
                s.connect(addr)
                return None
            except OSError:
                pass
            finally:
                s.close()
        return f"no display: no X server answers on DISPLAY={display}"
    return None  # a remote display (ssh -X, host:N): let the toolkit try


def cmd_demo(args: argparse.Namespace) -> int:
    from ..core import settings as settings_mod
    from ..core.device import gpu_from_arguments
    from ..frame.renderer import METHODS, RenderSettings

    problem = display_problem()
    if problem:
        print(f"error: demo: {problem}", file=sys.stderr)
        return 2
    if not 0.1 <= args.render_scale <= 1.0:
        raise UserError(f"--render-scale must be in [0.1, 1], got {args.render_scale}")
    if args.max_frames is not None and args.max_frames < 1:
        raise UserError(f"--max-frames must be >= 1, got {args.max_frames}")
    if args.target_ms < 0:
        raise UserError(f"--target-ms must be >= 0, got {args.target_ms}")
    scene = load_scene_arg(args)
    from .tonemap import display_from_arguments
    exposure, tonemap = display_from_arguments(args)
    settings = settings_mod.from_arguments(args, RenderSettings)
    gpu = gpu_from_arguments(args)
    size = args.size or (scene.width, scene.height)
    moving, level = {}, 0  # per method: the settings to move with; the ladder's first level
    if args.target_ms:
        rendered = tuple(max(1, round(v * args.render_scale)) for v in size)
        for method in METHODS:
            moving[method], start = moving_settings(scene, gpu, method, rendered,
                                                    args.target_ms, settings)
            level = start if method == args.method else level
    try:
        from rendercanvas.auto import RenderCanvas, loop
    except ImportError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "no GUI backend"
        print(f"error: demo: cannot open a window: {first} (pip install glfw)", file=sys.stderr)
        return 2
    canvas = RenderCanvas(size=size, title="vsgl_wgpu demo", update_mode="continuous",
                          max_fps=args.max_fps, vsync=False)
    demo = Demo(gpu, scene, canvas, settings, method=args.method, view=args.view,
                render_scale=args.render_scale, out_dir=args.out, error_gain=args.error_gain,
                reference_spp=args.reference_spp,
                reference_spp_per_pass=args.reference_spp_per_pass,
                max_frames=args.max_frames, call_soon=loop.call_soon, tonemap=tonemap,
                auto_exposure=exposure == "auto", target_ms=args.target_ms or None,
                moving_settings=moving, start_level=level, spin_px=args.spin)
    print(f"demo: {scene.path.name} on {gpu.description}, {type(canvas).__name__}; "
          "press h in the window for help", flush=True)
    if hasattr(canvas, "draw") and type(canvas).__name__ == "OffscreenRenderCanvas":
        # RENDERCANVAS_FORCE_OFFSCREEN (tests): no event loop; draw the frames directly
        for _ in range(args.max_frames or 3):
            if demo.failed or canvas.get_closed():
                break
            canvas.draw()
    else:
        loop.run()
    demo.print_summary()
    return 1 if demo.failed else 0


def settings_label(method: str, settings) -> str:
    """What the title shows of a renderer's settings: the RSM size and the method's settings
    that differ from its defaults (e.g. `R512 count=64 placement=fis`)."""
    import dataclasses

    from .budget import method_settings_field

    parts = [f"R{settings.rsm_size}"]
    name = method_settings_field(method)
    if name is not None:
        own = getattr(settings, name)
        default = type(own)()
        parts += [f"{f.name}={getattr(own, f.name)}" for f in dataclasses.fields(own)
                  if getattr(own, f.name) != getattr(default, f.name)]
    return " ".join(parts)


def moving_settings(scene, gpu, method: str, size: tuple[int, int], target_ms: float, settings):
    """(settings, ladder level) to move the view with: the budget chooser's most accurate
    measured configuration of `method` within `target_ms` at the largest size of the pacing
    ladder where one fits (no calibration: it would render for minutes before the window opens);
    the given settings at full size where this scene has no measurement on this adapter or
    nothing fits."""
    from .budget import choose
    from .pacing import LADDER

    for level, scale in enumerate(LADDER):
        w, h = max(1, round(size[0] * scale)), max(1, round(size[1] * scale))
        c = choose(scene, scene.path, gpu.description, w, h, budget_ms=target_ms,
                   methods=(method,), base=settings, fallback_method=method)
        if c.measured:
            print(f"demo: {method} while moving, from {w}x{h}: {c.message}", flush=True)
            return c.settings, level
    print(f"demo: {method} while moving: the given settings ({c.message})", flush=True)
    return settings, 0


# --- the progressive reference (error view) ------------------------------------------------------


class ProgressiveReference:
    """The ground truth accumulating while camera and light stand still, for the error view:
    `reference.ReferenceRenderer` driven pass by pass (`reset`, `step`), its running means read
    on the GPU by the present pass."""

    def __init__(self, gpu, spp_max: int, spp_per_pass: int):
        self.gpu, self.spp_max, self.spp_per_pass = gpu, max(1, spp_max), max(1, spp_per_pass)
        self.renderer = None
        self.stale = True

    @property
    def spp(self) -> int:
        return self.renderer.spp_done if self.renderer is not None else 0

    def invalidate(self) -> None:
        self.stale = True

    def rebuild(self, scene, width: int, height: int):
        """A fresh accumulation for this camera, light and size; returns its ReferenceBinding."""
        from ..truth.reference import ReferenceRenderer, ReferenceSettings
        from .present import ReferenceBinding

        self.renderer = ReferenceRenderer(
            self.gpu, scene, width, height,
            ReferenceSettings(spp=self.spp_max, spp_per_pass=self.spp_per_pass))
        self.renderer.reset()
        self.stale = False
        return ReferenceBinding(self.renderer.mean_buffer, self.renderer.image_offset("total"),
                                width, height)

    def step(self) -> None:
        if self.renderer is None or self.stale or self.spp >= self.spp_max:
            return
        self.renderer.step(min(self.spp_per_pass, self.spp_max - self.spp))

    def read_total(self) -> np.ndarray | None:
        """The accumulated total (float32 H×W×3), for screenshots."""
        if self.renderer is None:
            return None
        r = self.renderer
        n = r.width * r.height
        raw = np.frombuffer(self.gpu.device.queue.read_buffer(
            r.mean_buffer, r.image_offset("total") * 16, n * 16), np.float32)
        return raw.reshape(r.height, r.width, 4)[..., :3].copy()


# --- the application ---------------------------------------------------------------------------


@dataclass(eq=False)
class _Live:
    """A cached renderer and the scene state (camera, lights versions) it holds and shows."""

    renderer: object
    camera_version: int = 0
    lights_version: int = 0
    rendered: tuple[int, int] | None = None  # the versions its last frame showed


class Demo:
    def __init__(self, gpu, scene, canvas, settings, *, method: str, view: str = "total",
                 render_scale: float = 1.0, out_dir: Path = Path("out/demo"),
                 error_gain: float = 4.0, reference_spp: int = 1024,
                 reference_spp_per_pass: int = 1, max_frames: int | None = None,
                 call_soon=None, tonemap: str = "clamp", auto_exposure: bool = False,
                 target_ms: float | None = None, moving_settings: dict | None = None,
                 start_level: int = 0, spin_px: float = 0.0):
        """`target_ms`: pace the frames (module docstring): while the view moves, render at the
        resolution of the ladder (apps/pacing.py) that keeps a frame within it (from
        `start_level`), with `moving_settings[method]` (default `settings`); once it stands
        still, one frame at full
        resolution with `settings`, then the picture is held. None: every frame at
        `render_scale` with `settings`. `spin_px`: a camera drag of this many pixels before
        every frame."""
        from ..frame.renderer import METHODS
        from .pacing import Pacer
        from .present import Presenter

        self.gpu, self.canvas, self.settings = gpu, canvas, settings
        self.scene0 = scene  # as loaded: the reset state
        self.scene = replace(scene)  # the live copy whose camera and lights we change
        self.selected = 0  # the index in scene.lights that the light controls act on
        self.methods = tuple(METHODS)
        if method not in self.methods:
            raise UserError(f"unknown method {method!r}; choose from {', '.join(self.methods)}")
        self.method, self.view = method, view
        self.exposure = settings.exposure
        self.tonemap = tonemap
        self.meter_requested = auto_exposure  # meter the first frame (--exposure auto)
        self.error_gain = error_gain
        self.render_scale = render_scale
        self.out_dir = Path(out_dir)
        self.max_frames = max_frames
        self.call_soon = call_soon or (lambda f: f())
        lo, hi = scene.bounds
        self.light_step = LIGHT_STEP_REL * float(np.linalg.norm(hi - lo))
        self.orbit = Orbit.from_camera(scene.camera)

        self.context = canvas.get_wgpu_context()
        self.format = self.context.get_preferred_format(gpu.adapter)
        self.context.configure(device=gpu.device, format=self.format)
        self.presenter = Presenter(gpu.device, self.format)
        self.reference = ProgressiveReference(gpu, reference_spp, reference_spp_per_pass)

        self.pacer = Pacer(target_ms, level=start_level) if target_ms else None
        self.spin_px = spin_px
        self.moving_settings = dict(moving_settings or {})
        self.renderer = None
        # per (method, size, refined), for the current window size
        self._renderers: dict[tuple, _Live] = {}
        self._live: _Live | None = None
        self._window_size: tuple[int, int] | None = None
        self.render_size: tuple[int, int] | None = None
        self.refined = True  # the shown renderer: full resolution with the given settings
        self.state = "moving"  # or "refining" (the full-resolution frame), "still" (held)
        # the scene state as versions: a renderer is synced / its image rendered at these
        self._camera_version = self._lights_version = 0
        self.last_change = time.perf_counter()
        self.last_resize = -math.inf
        self.drag = None  # (mode, last x, last y)
        self.screenshot_requested = False
        self.shots = 0
        self.failed = False
        self.frames = 0
        # frame statistics, preallocated: a ring of frame intervals and per-pass ms
        self._ring = 256
        self._dt = np.zeros(self._ring)
        self._pass_ms = np.zeros((self._ring, 16))
        self._pass_names: list[str] = []
        self._pass_count = 0
        self._last_frame_t = None
        self._last_title_t = -math.inf
        self._timing = None
        self._run_dt = [0.0, 0]  # whole run after the warm-up frames: seconds, frames

        canvas.add_event_handler(self.handle_event, "pointer_down", "pointer_move", "pointer_up",
                                 "wheel", "key_down", "resize")
        canvas.request_draw(self.draw)

    # --- building (not per frame) --------------------------------------------------------------

    def _wanted_size(self) -> tuple[int, int]:
        pw, ph = self.canvas.get_physical_size()
        s = self.render_scale
        return max(1, round(pw * s)), max(1, round(ph * s))

    def _select(self, window: tuple[int, int], refined: bool) -> bool:
        """Make the renderer of the current method for this window size and state the shown
        one (built the first time, cached until the window's size changes), synced with the
        camera and lights; whether it was built now."""
        from ..frame.renderer import Renderer

        if window != self._window_size:
            self._renderers.clear()
            self._window_size = window
            self.reference.invalidate()
        scale = 1.0 if refined or self.pacer is None else self.pacer.scale
        size = (max(1, round(window[0] * scale)), max(1, round(window[1] * scale)))
        key = (self.method, size, refined)
        live = self._renderers.get(key)
        built = live is None
        if built:
            settings = (self.settings if refined
                        else self.moving_settings.get(self.method, self.settings))
            # frame timing on the host only: compute passes merged (core/graph.py)
            live = self._renderers[key] = _Live(Renderer(
                self.gpu, self.scene, size[0], size[1], self.method, settings,
                timing=self.pacer is None))
        graph = live.renderer.graph
        if live.camera_version != self._camera_version:
            live.renderer.set_camera(self.scene.camera)
            live.camera_version = self._camera_version
        if live.lights_version != self._lights_version:
            live.renderer.set_lights(self.scene.lights)
            live.lights_version = self._lights_version
        if live is not self._live or live.renderer.graph is not graph:
            self._live, self.renderer = live, live.renderer
            self.render_size, self.refined = size, refined
            self._bind_renderer()
        return built

    def _bind_renderer(self) -> None:
        """The present bind groups for the renderer's images (after a new renderer or graph)."""
        r = self.renderer
        g = r.graph
        self.presenter.bind({"total": g.textures[r.total.name],
                             "direct": g.textures[r.direct.name],
                             "indirect": g.textures[r.indirect.name]},
                            self.presenter.reference if self.presenter.has_reference else None)
        self._pass_names = []

    def set_method(self, method: str) -> None:
        if method != self.method:
            self.method = method
            self.last_change = time.perf_counter()
            print(f"demo: method {method}", flush=True)

    def set_view(self, view: str) -> None:
        self.view = view
        print(f"demo: view {view}", flush=True)

    # --- input ---------------------------------------------------------------------------------

    def _camera_changed(self) -> None:
        self.scene.camera = self.orbit.camera()
        self._camera_version += 1
        self.last_change = time.perf_counter()
        self.reference.invalidate()

    @property
    def selected_light(self):
        return self.scene.lights[self.selected]

    def _set_lights(self, lights) -> None:
        self.scene.lights = list(lights)
        self.selected = min(self.selected, len(self.scene.lights) - 1)
        self._lights_version += 1
        self.last_change = time.perf_counter()
        self.reference.invalidate()

    def _set_light(self, light) -> None:
        """Replace the selected light (a refused move returns the same light: nothing to redo)."""
        if light is not self.selected_light:
            lights = list(self.scene.lights)
            lights[self.selected] = light
            self._set_lights(lights)

    def add_light(self, kind: type) -> None:
        light = placed_light(kind, self.orbit, self.scene.bounds, self.scene0.light)
        self._set_lights([*self.scene.lights, light])
        self.selected = len(self.scene.lights) - 1
        print(f"demo: added {self.light_label()}", flush=True)

    def select_light(self, step: int) -> None:
        self.selected = (self.selected + step) % len(self.scene.lights)
        print(f"demo: selected {self.light_label()}", flush=True)

    def delete_light(self) -> None:
        if len(self.scene.lights) == 1:
            print("demo: the last light cannot be deleted (add another first: c, p, u)", flush=True)
            return
        label = self.light_label()
        self._set_lights(self.scene.lights[:self.selected] + self.scene.lights[self.selected + 1:])
        print(f"demo: deleted {label}", flush=True)

    def _turn_light(self, yaw: float, pitch: float) -> None:
        light = self.selected_light
        self._set_light(replace(light, direction=self.orbit.turn(light.direction, yaw, pitch)))

    def light_label(self) -> str:
        """The selected light for the title: its index, type and position (a directional light:
        its direction)."""
        light = self.selected_light
        kind = LIGHT_NAMES[type(light)]
        where = light.direction if isinstance(light, DirectionalLight) else light.position
        xyz = ", ".join(f"{c:.2f}" for c in where)
        arrow = "→ " if isinstance(light, DirectionalLight) else "at "
        return f"light {self.selected + 1}/{len(self.scene.lights)} {kind} {arrow}({xyz})"

    def handle_event(self, event: dict) -> None:
        t = event["event_type"]
        if t == "pointer_down":
            shift = "Shift" in event.get("modifiers", ())
            b = event.get("button", 0)
            mode = {(1, False): "rotate", (2, False): "pan", (3, False): "pan",
                    (1, True): "light", (2, True): "aim", (3, True): "aim"}.get((b, shift))
            self.drag = (mode, event["x"], event["y"]) if mode else None
        elif t == "pointer_move" and self.drag is not None:
            if not event.get("buttons"):
                self.drag = None
                return
            mode, x0, y0 = self.drag
            dx, dy = event["x"] - x0, event["y"] - y0
            self.drag = (mode, event["x"], event["y"])
            self._apply_drag(mode, dx, dy)
        elif t == "pointer_up":
            if self.drag is not None:
                mode, x0, y0 = self.drag
                self._apply_drag(mode, event["x"] - x0, event["y"] - y0)
            self.drag = None
        elif t == "wheel":
            self.orbit = self.orbit.zoom(event.get("dy", 0.0))
            self._camera_changed()
        elif t == "key_down":
            self.handle_key(event.get("key", ""), event.get("modifiers", ()))
        elif t == "resize":
            self.last_resize = time.perf_counter()

    def _apply_drag(self, mode: str, dx: float, dy: float) -> None:
        if dx == 0 and dy == 0:
            return
        h = max(1.0, self.canvas.get_logical_size()[1])  # pointer events are in logical pixels
        if mode == "rotate":
            self.orbit = self.orbit.rotate(dx, dy)
            self._camera_changed()
        elif mode == "pan":
            self.orbit = self.orbit.pan(dx, dy, h)
            self._camera_changed()
        elif isinstance(self.selected_light, DirectionalLight):  # either light drag turns it
            k = self.orbit.rotate_rad_per_px
            self._turn_light(dx * k, dy * k)
        elif mode == "light":
            light = self.selected_light
            self._set_light(move_light(light, position=self.orbit.drag_point(light.position, dx, dy, h)))
        elif mode == "aim" and isinstance(self.selected_light, SpotLight):  # a point: no aim
            light = self.selected_light
            self._set_light(move_light(light, target=self.orbit.drag_point(light.target, dx, dy, h)))

    def handle_key(self, key: str, modifiers=()) -> None:
        shift = "Shift" in modifiers
        k = key.lower() if len(key) == 1 else key
        if len(key) == 1 and key.isdigit() and key != "0":
            i = int(key) - 1
            if i < len(self.methods):
                self.set_method(self.methods[i])
        elif k == "m":
            step = -1 if (shift or key == "M") else 1
            self.set_method(self.methods[(self.methods.index(self.method) + step) % len(self.methods)])
        elif k in ("t", "d", "i", "e"):
            self.set_view({"t": "total", "d": "direct", "i": "indirect", "e": "error"}[k])
        elif k == "v":
            self.set_view(VIEWS[(VIEWS.index(self.view) + 1) % len(VIEWS)])
        elif key in ("+", "="):
            self.exposure *= EXPOSURE_STEP
        elif key in ("-", "_"):
            self.exposure /= EXPOSURE_STEP
        elif k == "o":
            self.tonemap = TONEMAPS[(TONEMAPS.index(self.tonemap) + 1) % len(TONEMAPS)]
            print(f"demo: tone map {self.tonemap}", flush=True)
        elif k == "x":
            self.meter_requested = True
        elif key == "]":
            self.error_gain *= 2
        elif key == "[":
            self.error_gain /= 2
        elif k == "r":
            self.orbit = Orbit.from_camera(self.scene0.camera)
            self._camera_changed()
            self.selected = 0
            self._set_lights(self.scene0.lights)
        elif k in NEW_LIGHT_KEYS:
            self.add_light(NEW_LIGHT_KEYS[k])
        elif key == "Tab":
            self.select_light(-1 if shift else 1)
        elif key in ("Delete", "Backspace"):
            self.delete_light()
        elif k == "s":
            self.screenshot_requested = True
        elif k in ("h", "?") or key == "F1" or (key == "/" and shift):  # glfw: Shift+/ is "/"
            print(HELP.format(methods=", ".join(self.methods)), flush=True)
        elif k == "q" or key == "Escape":
            self.call_soon(self.canvas.close)
        elif key in ("ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown", "PageUp", "PageDown"):
            light = self.selected_light
            if isinstance(light, DirectionalLight):  # as a drag would: its sky point follows
                a = math.radians(LIGHT_TURN_DEG)
                yaw, pitch = {"ArrowLeft": (-a, 0), "ArrowRight": (a, 0), "ArrowUp": (0, -a),
                              "ArrowDown": (0, a)}.get(key, (0, 0))
                if yaw or pitch:
                    self._turn_light(yaw, pitch)
                return
            right, fwd, up = self.orbit.step_axes()
            d = {"ArrowLeft": -right, "ArrowRight": right, "ArrowUp": fwd, "ArrowDown": -fwd,
                 "PageUp": up, "PageDown": -up}[key] * self.light_step
            if not shift:
                self._set_light(move_light(light, position=light.position + d))
            elif isinstance(light, SpotLight):  # a point light has no aim point
                self._set_light(move_light(light, target=light.target + d))

    # --- the frame -----------------------------------------------------------------------------

    def draw(self) -> None:
        import wgpu

        if self.failed:
            return
        try:
            self._draw()
        except wgpu.DrawCancelled:
            raise  # minimised / occluded: rendercanvas skips this frame
        except Exception as exc:
            # rendercanvas only logs draw errors; make them fatal and visible instead
            self.failed = True
            traceback.print_exc()
            print(f"error: demo: draw failed: {type(exc).__name__}: {exc}", file=sys.stderr)
            self.call_soon(self.canvas.close)

    def _draw(self) -> None:
        if self.spin_px:
            self.orbit = self.orbit.rotate(self.spin_px, 0.0)
            self._camera_changed()
        now = time.perf_counter()
        texture = self.context.get_current_texture()  # DrawCancelled when minimised
        window = self._wanted_size()
        if self._window_size is not None and now - self.last_resize < RESIZE_SETTLE_S:
            window = self._window_size  # resizing: the blit scales the old image meanwhile
        refined = (self.pacer is None or self.screenshot_requested or self.meter_requested
                   or now - self.last_change >= REFINE_SETTLE_S)
        built = self._select(window, refined)
        live = self._live
        version = (self._camera_version, self._lights_version)
        timing = None
        if self.pacer is None or live.rendered != version:
            timing = self.renderer.frame()
            live.rendered = version
        self.state = "moving" if not refined else "refining" if timing else "still"
        if self.meter_requested:
            # one read-back of the shown image, on request only (not per frame)
            from .tonemap import auto_exposure

            self.meter_requested = False
            view = "total" if self.view == "error" else self.view
            self.exposure = auto_exposure(getattr(self.renderer.images(), view))
            print(f"demo: exposure {self.exposure:.4g} (auto)", flush=True)

        mode = 0
        if self.view == "error":
            ref = self.reference
            if ref.stale and now - self.last_change >= REFERENCE_SETTLE_S:
                self.presenter.set_reference(ref.rebuild(replace(self.scene), *self.render_size))
            if self.view == "error" and not ref.stale:
                ref.step()
                mode = 1
        source = "total" if self.view == "error" else self.view
        device = self.gpu.device
        enc = device.create_command_encoder(label="present")
        tw, th = texture.size[0], texture.size[1]
        self.presenter.encode(enc, texture.create_view(), (tw, th), source,
                              exposure=self.exposure, mode=mode, error_gain=self.error_gain,
                              tonemap=self.tonemap)
        device.queue.submit([enc.finish()])

        if self.screenshot_requested:
            self.screenshot_requested = False
            self.save_screenshot((tw, th), source, mode)
        if timing is not None and not refined and not built:
            # the moving state's frames pace it (a first frame builds and compiles: not them)
            self.pacer.record((time.perf_counter() - now) * 1e3)
        self._record(now, timing or self._timing)

    def _record(self, now: float, timing) -> None:
        i = self.frames % self._ring
        if self._last_frame_t is not None:
            self._dt[i] = now - self._last_frame_t
            if self.frames > WARMUP_FRAMES:
                self._run_dt[0] += now - self._last_frame_t
                self._run_dt[1] += 1
        self._last_frame_t = now
        if not self._pass_names:  # a new renderer: its passes
            self._pass_names = [p.name for p in timing.passes][: self._pass_ms.shape[1]]
            self._pass_count = 0
        k = self._pass_count % self._ring
        for j, p in enumerate(timing.passes[: self._pass_ms.shape[1]]):
            self._pass_ms[k, j] = p.ms
        self._pass_count += 1
        self._timing = timing
        self.frames += 1
        if now - self._last_title_t >= TITLE_PERIOD_S:
            self._last_title_t = now
            self.canvas.set_title(self.title())
        if self.max_frames is not None and self.frames >= self.max_frames:
            self.call_soon(self.canvas.close)

    def fps(self) -> float:
        n = min(self.frames - 1, self._ring, 30)
        if n <= 0:
            return 0.0
        idx = [(self.frames - 1 - k) % self._ring for k in range(n)]
        return float(n / max(self._dt[idx].sum(), 1e-9))

    def title(self) -> str:
        parts = [f"vsgl_wgpu · {self.method} · {self.view}", self.light_label(),
                 f"{self.fps():.1f} fps"]
        t = self._timing
        if t is not None:
            passes = " ".join(f"{p.name} {p.ms:.1f}" for p in t.passes)
            gpu = f"gpu {t.gpu_ms:.1f}" if t.gpu_ms is not None else f"frame {t.host_ms:.1f}"
            parts.append(f"{passes} · {gpu} ms" if passes else f"{gpu} ms")
        if self.render_size:
            parts.append(f"{self.render_size[0]}x{self.render_size[1]}")
        if self.renderer is not None and self.pacer is not None:
            parts.append(f"{settings_label(self.method, self.renderer.settings)} · {self.state}")
        if self.view == "error":
            parts.append("ref restarting" if self.reference.stale else f"ref {self.reference.spp} spp")
        return " · ".join(parts)

    # --- screenshots ---------------------------------------------------------------------------

    def save_screenshot(self, size, source: str, mode: int) -> Path:
        from .images import save_radiance, write_png

        out = self.out_dir / f"shot-{self.shots:03d}"
        self.shots += 1
        images = self.renderer.images()
        save_radiance(out, {"direct": images.direct, "indirect": images.indirect,
                            "total": images.total},
                      images.display if self.tonemap == "clamp" else None, self.exposure,
                      self.tonemap)
        shot = self.presenter.render_to_array(size, source, exposure=self.exposure, mode=mode,
                                              error_gain=self.error_gain, tonemap=self.tonemap)
        write_png(out / "screenshot.png", shot)
        if mode == 1:
            ref = self.reference.read_total()
            if ref is not None:
                np.save(out / "reference_total.npy", ref)
        cam = self.scene.camera
        state = {
            "scene": str(self.scene.path), "method": self.method, "view": self.view,
            "exposure": self.exposure, "tonemap": self.tonemap, "error_gain": self.error_gain,
            "window_size": list(size), "render_size": list(self.render_size),
            "camera": {"eye": cam.eye.tolist(), "target": cam.target.tolist(),
                       "up": cam.up.tolist(), "fov_y_deg": cam.fov_y_deg},
            "lights": [light_spec(light) for light in self.scene.lights],
            "selected_light": self.selected,
            "reference_spp": self.reference.spp if mode == 1 else 0,
            "frame": self.frames,
        }
        tmp = out / "state.json.tmp"
        tmp.write_text(json.dumps(state, indent=1))
        tmp.replace(out / "state.json")  # written last: its presence means the shot is complete
        print(f"demo: saved {out}", flush=True)
        return out

    def print_summary(self) -> None:
        if self.frames == 0:
            print("demo: no frame drawn", flush=True)
            return
        seconds, frames = self._run_dt
        fps = frames / seconds if seconds > 0 else 0.0
        n = max(1, min(self._pass_count, self._ring))  # frames of the last renderer
        med = np.median(self._pass_ms[:n, : len(self._pass_names)], axis=0)
        passes = ", ".join(f"{name} {m:.2f}" for name, m in zip(self._pass_names, med))
        size = f"{self.render_size[0]}x{self.render_size[1]}" if self.render_size else "?"
        frame = (f"frame {self._timing.host_ms:.1f} ms (last)" if self._timing is not None
                 else "")
        print(f"demo: {self.frames} frames, {fps:.1f} fps; at {size} {self.method}: median ms "
              f"{passes or frame}", flush=True)
