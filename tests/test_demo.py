"""The windowed demo.

- without a display: one line and exit status 2, never glfw's abort;
- offscreen (RENDERCANVAS_FORCE_OFFSCREEN, no X needed): the app driven with synthetic events,
  its canvas image against the offscreen renderer of the same view; lights of each type added,
  selected, moved and deleted on the demo's state (the renderers' lights, graph rebuilt or not,
  reference restarted, the last light kept);
- under Xvfb with glfw: a scripted session through xdotool (real X input events: drags, wheel,
  keys) that switches method and view, moves camera and light, saves screenshots; the window's
  pixels (grabbed with xwd) are checked against the offscreen render of the same view, and the
  camera against the orbit controller's prediction for the same pointer motion; a second one
  adds, selects, moves, turns and deletes lights by keystrokes.

Tolerance: the window's sRGB encoding is the canvas format's (bgra8unorm-srgb), the offscreen
PNG's is the composite shader's; they agree within one 8-bit step.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, SCENES

W, H = 160, 120
SRGB_TOL_MAX = 1  # 8-bit steps
SRGB_TOL_MEAN = 0.1


def _env(**extra):
    env = dict(os.environ)
    for k in ("DISPLAY", "WAYLAND_DISPLAY", "RENDERCANVAS_FORCE_OFFSCREEN", "WGPU_FORCE_OFFSCREEN",
              "RENDERCANVAS_BACKEND", "WGPU_GUI_BACKEND"):
        env.pop(k, None)
    env.update(extra)
    return env


def _offscreen(gpu, scene, method, camera=None, light=None, w=W, h=H, lights=None):
    from vsgl_wgpu.frame.renderer import Renderer

    s = replace(scene)
    if camera is not None:
        s.camera = camera
    if lights is not None:
        s.lights = list(lights)
    if light is not None:
        s.light = light
    r = Renderer(gpu, s, w, h, method)
    r.frame()
    return r.images()


def _diff(a, b):
    d = np.abs(a.astype(np.int32) - b.astype(np.int32))
    return int(d.max()), float(d.mean())


# --- no display ----------------------------------------------------------------------------------


@pytest.mark.parametrize("display", [None, ":93"])
def test_no_display_is_one_line_and_status_2(display):
    env = _env() if display is None else _env(DISPLAY=display)
    if display and Path(f"/tmp/.X11-unix/X{display[1:]}").exists():
        pytest.skip(f"an X server runs on {display}")
    p = subprocess.run([sys.executable, "-m", "vsgl_wgpu", "demo"], env=env, cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "no display" in lines[0], p.stderr
    assert "Traceback" not in p.stderr


# --- offscreen canvas: the app logic without X -----------------------------------------------------


def test_offscreen_demo_matches_the_renderer(gpu, monkeypatch, tmp_path):
    monkeypatch.setenv("RENDERCANVAS_FORCE_OFFSCREEN", "1")
    from rendercanvas.offscreen import OffscreenRenderCanvas

    from vsgl_wgpu.apps.demo import Demo
    from vsgl_wgpu.apps.orbit import Orbit
    from vsgl_wgpu.frame.renderer import METHODS, RenderSettings
    from vsgl_wgpu.scene.loader import load_scene

    scene = load_scene(SCENES / "cornell_box.json")
    canvas = OffscreenRenderCanvas(size=(W, H))
    demo = Demo(gpu, scene, canvas, RenderSettings(), method=METHODS[0], out_dir=tmp_path)
    first = canvas.draw()
    assert first.shape == (H, W, 4)
    base = _offscreen(gpu, scene, METHODS[0])
    assert _diff(first[..., :3], base.display)[0] <= SRGB_TOL_MAX

    # synthetic input straight into the handler: rotate, pan, zoom, drag the light
    ev = {"modifiers": (), "buttons": (1,)}
    demo.handle_event({"event_type": "pointer_down", "x": 80, "y": 60, "button": 1, **ev})
    demo.handle_event({"event_type": "pointer_move", "x": 95, "y": 70, "button": 0, **ev})
    demo.handle_event({"event_type": "pointer_up", "x": 110, "y": 65, "button": 1, **ev})
    demo.handle_event({"event_type": "wheel", "dx": 0, "dy": -200, "x": 0, "y": 0,
                       "modifiers": ()})
    demo.handle_event({"event_type": "key_down", "key": "ArrowLeft", "modifiers": ()})
    orbit = Orbit.from_camera(scene.camera).rotate(30, 5).zoom(-200)
    assert np.allclose(demo.scene.camera.eye, orbit.camera().eye, atol=1e-12)
    right, _, _ = orbit.step_axes()
    assert np.allclose(demo.scene.light.position, scene.light.position - demo.light_step * right)

    img = canvas.draw()
    moved = _offscreen(gpu, scene, METHODS[0], demo.scene.camera, demo.scene.light)
    dmax, dmean = _diff(img[..., :3], moved.display)
    assert dmax <= SRGB_TOL_MAX and dmean <= SRGB_TOL_MEAN, (dmax, dmean)
    assert _diff(img[..., :3], base.display)[1] > 5  # the view really changed

    # views and screenshot
    demo.handle_key("d")
    assert demo.view == "direct"
    demo.handle_key("s")
    canvas.draw()
    shot = tmp_path / "shot-000"
    state = json.loads((shot / "state.json").read_text())
    assert state["view"] == "direct" and state["method"] == METHODS[0]
    assert np.allclose(state["camera"]["eye"], demo.scene.camera.eye)
    assert np.array_equal(np.load(shot / "total.npy"), moved.total)
    for name in ("direct", "indirect", "total"):
        assert (shot / f"{name}.npy").is_file()
    import imageio.v3 as iio

    from vsgl_wgpu.apps.images import tonemap

    png = iio.imread(shot / "screenshot.png")
    assert _diff(png, tonemap(moved.direct))[0] <= SRGB_TOL_MAX

    # error view: the progressive reference starts once camera and light stand still
    demo.handle_key("e")
    assert demo.view == "error"
    time.sleep(0.3)  # > REFERENCE_SETTLE_S
    for _ in range(3):
        canvas.draw()
    assert not demo.reference.stale and demo.reference.spp == 3
    demo.handle_key("s")
    canvas.draw()
    shot = tmp_path / "shot-001"
    state = json.loads((shot / "state.json").read_text())
    assert state["view"] == "error" and state["reference_spp"] == 4
    ref_total = np.load(shot / "reference_total.npy")
    assert ref_total.shape == (H, W, 3) and ref_total.mean() > 0
    err = iio.imread(shot / "screenshot.png").astype(float)
    if METHODS[0] == "direct":  # no indirect light: darker than the reference, blue
        assert err[..., 2].mean() > 2 * err[..., 0].mean()
    demo.handle_event({"event_type": "wheel", "dx": 0, "dy": 100, "x": 0, "y": 0,
                       "modifiers": ()})
    assert demo.reference.stale  # a camera move restarts the reference
    assert not demo.failed
    canvas.close()


def test_offscreen_demo_adds_selects_moves_and_deletes_lights(gpu, monkeypatch, tmp_path,
                                                               capsys):
    """The light controls on the demo's state, drawn offscreen: the open-topped box under the sun
    (scenes/sun.json), where every light type lights what the camera sees."""
    monkeypatch.setenv("RENDERCANVAS_FORCE_OFFSCREEN", "1")
    from rendercanvas.offscreen import OffscreenRenderCanvas

    from vsgl_wgpu.apps.demo import LIGHT_TURN_DEG, Demo
    from vsgl_wgpu.frame.renderer import RenderSettings
    from vsgl_wgpu.scene.loader import (DirectionalLight, PointLight, SpotLight, light_spec,
                                        load_scene)

    scene = load_scene(SCENES / "sun.json")
    canvas = OffscreenRenderCanvas(size=(W, H))
    demo = Demo(gpu, scene, canvas, RenderSettings(), method="direct", out_dir=tmp_path)
    demo.handle_key("2")  # a second method's renderer in the cache, to catch up later
    canvas.draw()
    demo.handle_key("1")
    img = canvas.draw()
    assert "light 1/1 directional" in demo.title()

    def changed(action):
        """Run `action`, draw; the image, and whether the reference restarted and the graph is
        the same."""
        nonlocal img
        demo.reference.stale = False
        graph = demo.renderer.graph
        action()
        before, img = img, canvas.draw()
        assert _diff(img[..., :3], before[..., :3])[1] > 0.05  # the image changed
        return demo.reference.stale, demo.renderer.graph is graph

    # add one light of each type: it is selected, in the title and in the renderer's scene
    for key, kind, name in (("c", SpotLight, "spot"), ("p", PointLight, "point"),
                            ("u", DirectionalLight, "directional")):
        n = len(demo.scene.lights)
        assert changed(lambda: demo.handle_key(key)) == (True, False)  # a new graph
        assert demo.selected == n and isinstance(demo.selected_light, kind)
        assert f"light {n + 1}/{n + 1} {name}" in demo.title()
        assert [type(x) for x in demo.renderer.scene.lights] == [type(x) for x in
                                                                 demo.scene.lights]
    expected = _offscreen(gpu, scene, "direct", lights=demo.scene.lights)
    assert _diff(img[..., :3], expected.display)[0] <= SRGB_TOL_MAX

    # select: Tab wraps around, Shift + Tab goes back
    demo.handle_key("Tab")
    assert demo.selected == 0 and "light 1/4 directional" in demo.title()
    demo.handle_key("Tab", ("Shift",))
    demo.handle_key("Tab", ("Shift",))
    assert demo.selected == 2 and "light 3/4 point" in demo.title()

    # move each type: only the uniforms change (the same graph), the reference restarts
    right, _, _ = demo.orbit.step_axes()
    point = demo.selected_light
    assert changed(lambda: demo.handle_key("ArrowRight")) == (True, True)
    assert np.allclose(demo.renderer.scene.lights[2].position,
                       point.position + demo.light_step * right)
    demo.handle_key("Tab", ("Shift",))
    spot = demo.selected_light
    assert changed(lambda: demo.handle_key("ArrowLeft", ("Shift",))) == (True, True)
    moved = demo.renderer.scene.lights[1]
    assert np.allclose(moved.target, spot.target - demo.light_step * right)
    assert np.array_equal(moved.position, spot.position)
    ev = {"modifiers": ("Shift",), "buttons": (1,)}
    demo.handle_event({"event_type": "pointer_down", "x": 80, "y": 60, "button": 1, **ev})
    assert changed(lambda: demo.handle_event({"event_type": "pointer_up", "x": 70, "y": 60,
                                              "button": 1, **ev})) == (True, True)
    assert np.allclose(demo.renderer.scene.lights[1].position,
                       demo.orbit.drag_point(spot.position, -10, 0, H))
    demo.handle_key("Tab", ("Shift",))
    sun = demo.selected_light
    assert changed(lambda: demo.handle_key("ArrowDown")) == (True, True)
    assert np.allclose(demo.renderer.scene.lights[0].direction,
                       demo.orbit.turn(sun.direction, 0.0, math.radians(LIGHT_TURN_DEG)))
    assert "light 1/4 directional → (" in demo.title()
    expected = _offscreen(gpu, scene, "direct", lights=demo.scene.lights)
    assert _diff(img[..., :3], expected.display)[0] <= SRGB_TOL_MAX

    # the cached renderer of the other method catches up when it is chosen again
    demo.handle_key("2")
    canvas.draw()
    assert [light_spec(x) for x in demo.renderer.scene.lights] == [light_spec(x) for x in
                                                                   demo.scene.lights]
    demo.handle_key("1")

    # the screenshot's state holds every light as a scene file would
    demo.handle_key("s")
    canvas.draw()
    state = json.loads((tmp_path / "shot-000" / "state.json").read_text())
    assert state["lights"] == [light_spec(x) for x in demo.scene.lights]
    assert state["selected_light"] == 0

    # delete: a new graph with the others; never the last light
    demo.handle_key("Tab", ("Shift",))
    assert changed(lambda: demo.handle_key("Delete")) == (True, False)
    assert demo.selected == 2 and "light 3/3 point" in demo.title()
    assert [type(x) for x in demo.renderer.scene.lights] == [DirectionalLight, SpotLight,
                                                             PointLight]
    demo.handle_key("Backspace")
    demo.handle_key("Tab")
    demo.handle_key("Delete")
    assert [type(x) for x in demo.scene.lights] == [SpotLight]
    capsys.readouterr()
    demo.handle_key("Delete")
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 1 and "last light cannot be deleted" in lines[0], lines
    assert len(demo.scene.lights) == 1
    img = canvas.draw()
    expected = _offscreen(gpu, scene, "direct", lights=demo.scene.lights)
    assert _diff(img[..., :3], expected.display)[0] <= SRGB_TOL_MAX

    # reset: the scene's lights again
    demo.handle_key("r")
    canvas.draw()
    assert [light_spec(x) for x in demo.renderer.scene.lights] == [light_spec(scene.light)]
    assert not demo.failed
    canvas.close()


# --- Xvfb + glfw + xdotool -----------------------------------------------------------------------


def read_xwd(path: Path) -> np.ndarray:
    """An xwd dump (ZPixmap, 32 bits per pixel) as uint8 (H, W, 3) RGB."""
    data = path.read_bytes()
    h = struct.unpack(">25I", data[:100])
    header_size, version, width, height = h[0], h[1], h[4], h[5]
    byte_order, bits_per_pixel, bytes_per_line = h[7], h[11], h[12]
    masks, ncolors = h[14:17], h[19]
    assert version == 7 and bits_per_pixel == 32, h
    off = header_size + 12 * ncolors
    px = np.frombuffer(data[off: off + height * bytes_per_line],
                       dtype="<u4" if byte_order == 0 else ">u4")
    px = px.reshape(height, bytes_per_line // 4)[:, :width]
    chans = [((px & m) >> ((m & -m).bit_length() - 1)).astype(np.uint8) for m in masks]
    return np.stack(chans, -1)


def _missing_tools() -> list[str]:
    missing = [t for t in ("Xvfb", "xdotool", "xwd") if shutil.which(t) is None]
    if importlib.util.find_spec("glfw") is None:
        missing.append("glfw (pip)")
    return missing


@pytest.fixture(scope="module")
def xvfb():
    missing = _missing_tools()
    if missing:
        pytest.skip("needs " + ", ".join(missing) + " (apt: xvfb xdotool x11-apps; pip: glfw)")
    r, w = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", "1024x768x24",
                             "-nolisten", "tcp"], pass_fds=(w,), stderr=subprocess.DEVNULL)
    os.close(w)
    with os.fdopen(r) as f:
        number = f.readline().strip()
    if not number:
        proc.kill()
        pytest.fail("Xvfb did not start")
    yield f":{number}"
    proc.terminate()
    proc.wait(10)


class Session:
    def __init__(self, display: str, out: Path, *args, scene: str = "cornell_box.json"):
        self.display, self.out = display, out
        self.env = _env(DISPLAY=display)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "vsgl_wgpu", "demo", str(SCENES / scene),
             "--size", f"{W}x{H}", "--out", str(out), *args],
            cwd=ROOT, env=self.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.window = self._wait_for_window()

    def x(self, *args, check=True) -> str:
        p = subprocess.run(["xdotool", *map(str, args)], env=self.env, capture_output=True,
                           text=True, timeout=30)
        if check and p.returncode != 0:
            raise AssertionError(f"xdotool {args}: {p.stderr}")
        return p.stdout.strip()

    def _wait_for_window(self, timeout=120.0) -> str:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                out, err = self.proc.communicate()
                raise AssertionError(f"demo exited ({self.proc.returncode}): {out}\n{err}")
            ids = self.x("search", "--name", "^vsgl_wgpu", check=False).split()
            if ids and "fps" in self.x("getwindowname", ids[0], check=False):
                return ids[0]  # the title is set after the first frame
            time.sleep(0.2)
        raise AssertionError("no demo window")

    def title(self) -> str:
        return self.x("getwindowname", self.window)

    def wait_title(self, text: str, timeout=60.0) -> str:
        end = time.monotonic() + timeout
        while text not in (title := self.title()):
            assert time.monotonic() < end and self.proc.poll() is None, (text, title)
            time.sleep(0.1)
        return title

    def move(self, x, y):
        self.x("mousemove", "--window", self.window, x, y)
        time.sleep(0.15)

    def drag(self, button, path, keys=()):
        self.move(*path[0])
        for k in keys:
            self.x("keydown", k)
        self.x("mousedown", button)
        time.sleep(0.1)
        for p in path[1:]:
            self.move(*p)
        self.x("mouseup", button)
        for k in keys:
            self.x("keyup", k)
        time.sleep(0.15)

    def key(self, *keys):
        for k in keys:
            self.x("key", k)
            time.sleep(0.15)

    def screenshot(self, index: int, timeout=60.0):
        self.key("s")
        state = self.out / f"shot-{index:03d}" / "state.json"
        end = time.monotonic() + timeout
        while not state.is_file():
            assert self.proc.poll() is None, self.proc.communicate()
            assert time.monotonic() < end, "no screenshot"
            time.sleep(0.1)
        time.sleep(0.5)  # a few more frames of the same (still) view, then grab the window
        xwd = self.out / f"window-{index:03d}.xwd"
        subprocess.run(["xwd", "-id", self.window, "-silent", "-out", str(xwd)], env=self.env,
                       check=True, timeout=30)
        return json.loads(state.read_text()), read_xwd(xwd), state.parent

    def quit(self, timeout=60.0):
        self.key("q")
        out, err = self.proc.communicate(timeout=timeout)
        return self.proc.returncode, out, err

    def stop(self):
        """End the demo (q, or collect what it left if it already stopped): rc, stdout, stderr."""
        if self.proc.poll() is None:
            return self.quit()
        out, err = self.proc.communicate()
        return self.proc.returncode, out, err


def assert_clean_exit(rc, out, err) -> None:
    print(out)
    assert rc == 0, err
    assert "Traceback" not in err and "error" not in err.lower(), err


def test_scripted_window_session(xvfb, gpu, tmp_path):
    import imageio.v3 as iio

    from vsgl_wgpu.apps.images import tonemap
    from vsgl_wgpu.apps.orbit import Orbit
    from vsgl_wgpu.frame.renderer import METHODS
    from vsgl_wgpu.scene.loader import Camera, SpotLight, load_scene

    scene = load_scene(SCENES / "cornell_box.json")
    s = Session(xvfb, tmp_path)
    try:
        assert f"{W}x{H}" in s.title()
        # method switch: the next method in METHODS (the first again when there is only one)
        s.move(W // 2, H // 2)  # the pointer inside: focus follows it (no window manager)
        s.key("m")
        method = METHODS[1 % len(METHODS)]
        # camera: rotate (left), pan (right button = X button 3), zoom (wheel up = button 4),
        # light: Shift + left drag
        s.drag(1, [(80, 60), (100, 70), (120, 80)])
        s.drag(3, [(60, 60), (70, 52)])
        s.move(W // 2, H // 2)
        s.x("click", 4)
        time.sleep(0.15)
        s.drag(1, [(80, 60), (90, 70)], keys=("shift",))  # right and down: under the ceiling

        orbit = Orbit.from_camera(scene.camera).rotate(40, 20).pan(10, -8, H).zoom(-100)
        light_pos = orbit.drag_point(scene.light.position, 10, 10, H)

        state, window, shot = s.screenshot(0)
        assert state["method"] == method and state["view"] == "total"
        assert state["window_size"] == [W, H] and state["render_size"] == [W, H]
        assert np.allclose(state["camera"]["eye"], orbit.camera().eye, atol=1e-9)
        assert np.allclose(state["camera"]["target"], orbit.pivot, atol=1e-9)
        assert len(state["lights"]) == 1 and state["selected_light"] == 0
        assert np.allclose(state["lights"][0]["position"], light_pos, atol=1e-9)
        assert np.allclose(state["lights"][0]["target"], scene.light.target)

        cam = Camera(np.array(state["camera"]["eye"]), np.array(state["camera"]["target"]),
                     np.array(state["camera"]["up"]), state["camera"]["fov_y_deg"])
        light = replace(scene.light, position=np.array(state["lights"][0]["position"]))
        assert isinstance(light, SpotLight)
        ref = _offscreen(gpu, scene, method, cam, light)
        shot_png = iio.imread(shot / "screenshot.png")
        assert window.shape == (H, W, 3)
        assert np.array_equal(window, shot_png)  # what is on screen is what was saved
        dmax, dmean = _diff(window, ref.display)
        print(f"\nwindow vs offscreen render ({method}, total): max {dmax}, mean {dmean:.4f}")
        assert dmax <= SRGB_TOL_MAX and dmean <= SRGB_TOL_MEAN, (dmax, dmean)
        assert np.array_equal(np.load(shot / "total.npy"), ref.total)
        initial = _offscreen(gpu, scene, method)
        assert _diff(window, initial.display)[1] > 5  # the camera really moved
        assert window.mean() > 0.5 * initial.display.mean()  # and the light still lights it

        # view switch: the indirect image (zeros for a method without indirect light)
        s.key("i")
        state, window, shot = s.screenshot(1)
        assert state["view"] == "indirect"
        dmax, dmean = _diff(window, tonemap(ref.indirect))
        print(f"window vs offscreen render ({method}, indirect): max {dmax}, mean {dmean:.4f}")
        assert dmax <= SRGB_TOL_MAX and dmean <= SRGB_TOL_MEAN, (dmax, dmean)

        # resize: the renderer is rebuilt at the new size once the size is stable
        s.x("windowsize", s.window, 200, 150)
        end = time.monotonic() + 60
        while "200x150" not in s.title():
            assert time.monotonic() < end and s.proc.poll() is None, s.title()
            time.sleep(0.2)

        title = s.title()
        fps = float(re.search(r"([\d.]+) fps", title).group(1))
        print(f"title: {title}")
        assert fps > 0
        shutil.copy(shot.parent / "shot-000" / "screenshot.png", tmp_path / "total.png")
    finally:
        rc, out, err = s.stop()
    assert_clean_exit(rc, out, err)
    assert re.search(r"demo: \d+ frames, [\d.]+ fps; at 200x150 ", out), out


def test_scripted_window_lights(xvfb, gpu, tmp_path):
    """Lights through real keystrokes: add, select, move, turn, delete, refuse the last one."""
    from vsgl_wgpu.apps.demo import LIGHT_STEP_REL
    from vsgl_wgpu.apps.orbit import Orbit, placed_light
    from vsgl_wgpu.scene.loader import PointLight, load_scene

    scene = load_scene(SCENES / "sun.json")
    orbit = Orbit.from_camera(scene.camera)
    lo, hi = scene.bounds
    step = LIGHT_STEP_REL * float(np.linalg.norm(hi - lo))
    s = Session(xvfb, tmp_path, "--method", "direct", scene="sun.json")
    try:
        s.move(W // 2, H // 2)  # focus follows the pointer
        s.wait_title("light 1/1 directional")
        s.key("p")
        s.wait_title("light 2/2 point")
        s.key("Next")  # PgDn: the point light down one step
        s.key("c")
        s.wait_title("light 3/3 spot")
        s.key("Tab")
        s.wait_title("light 1/3 directional")
        s.drag(1, [(80, 60), (86, 60), (90, 60)], keys=("shift",))  # turn the sun
        s.key("Tab", "Tab")
        s.wait_title("light 3/3 spot")
        s.key("Delete")
        s.wait_title("light 2/2 point")

        state, window, shot = s.screenshot(0)
        assert [x["type"] for x in state["lights"]] == ["directional", "point"]
        assert state["selected_light"] == 1
        sun = orbit.turn(scene.light.direction, 10 * orbit.rotate_rad_per_px, 0.0)
        assert np.allclose(state["lights"][0]["direction"], sun, atol=1e-9)
        point = placed_light(PointLight, orbit, scene.bounds, scene.light)
        assert np.allclose(state["lights"][1]["position"], point.position - step * orbit.up)
        doc = json.loads((SCENES / "sun.json").read_text())
        doc["lights"] = state["lights"]  # the saved lights read back as a scene file's
        for mesh in doc["meshes"]:
            if "file" in mesh:
                mesh["file"] = str(SCENES / mesh["file"])
        (tmp_path / "sun.json").write_text(json.dumps(doc))
        lit = _offscreen(gpu, load_scene(tmp_path / "sun.json", allow_external_meshes=True),
                         "direct")
        dmax, dmean = _diff(window, lit.display)
        assert dmax <= SRGB_TOL_MAX and dmean <= SRGB_TOL_MEAN, (dmax, dmean)
        assert _diff(window, _offscreen(gpu, scene, "direct").display)[1] > 1  # lights changed it

        s.key("BackSpace")  # the point light
        s.wait_title("light 1/1 directional")
        s.key("Delete")  # refused
    finally:
        rc, out, err = s.stop()
    assert_clean_exit(rc, out, err)
    assert out.count("demo: the last light cannot be deleted") == 1, out
