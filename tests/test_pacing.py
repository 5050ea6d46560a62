"""The demo's frame pacing (apps/pacing.py, issue #17): the controller steps the render scale
down the ladder when frames are too slow (at once by several levels when far too slow), back
up when a level up fits the target with headroom, and never off the ladder; the demo, drawn
offscreen, renders lower while the view moves, refines at full resolution with the given
settings once it stands still (the same image as the renderer's), then holds the picture
without rendering the method again until something moves."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import SCENES

W, H = 160, 120


def _run(pacer, ms, frames):
    return [pacer.record(ms) for _ in range(frames)]


def test_far_too_slow_frames_drop_several_levels_after_two_frames():
    from vsgl_wgpu.apps.pacing import Pacer

    p = Pacer(33.0)
    assert p.record(260.0) is False and p.level == 0  # one frame is not a measurement
    assert p.record(260.0) is True
    assert p.level == 3 and p.scale == 0.35  # 260/33 = 7.9: three halvings of the pixels
    assert np.isnan(p.median_ms())  # the new level's frames start afresh


def test_slightly_slow_frames_drop_one_level_after_a_window():
    from vsgl_wgpu.apps.pacing import Pacer

    p = Pacer(33.0, window=5)
    assert _run(p, 40.0, 4) == [False] * 4 and p.level == 0
    assert p.record(40.0) and p.level == 1


def test_fast_frames_step_back_up_only_with_headroom():
    from vsgl_wgpu.apps.pacing import LADDER, Pacer

    p = Pacer(33.0, level=2)  # scale 0.5: one level up is ~2× the pixels
    assert _run(p, 12.0, 5)[-1] is False and p.level == 2  # 12 × 2 = 24 > 0.7 × 33
    p = Pacer(33.0, level=2)
    assert _run(p, 10.0, 5)[-1] is True and p.level == 1  # 10 × 2 = 20 ≤ 23.1
    p = Pacer(33.0, level=0)
    assert not any(_run(p, 1.0, 20)) and p.scale == 1.0  # never above full resolution
    p = Pacer(33.0)
    _run(p, 1e4, 20)
    assert p.level == len(LADDER) - 1  # never below the ladder's last step


def test_a_target_must_be_positive():
    from vsgl_wgpu.apps.pacing import Pacer

    with pytest.raises(ValueError, match="target"):
        Pacer(0.0)


@pytest.fixture
def demo_and_canvas(gpu, monkeypatch, tmp_path):
    monkeypatch.setenv("RENDERCANVAS_FORCE_OFFSCREEN", "1")
    from rendercanvas.offscreen import OffscreenRenderCanvas

    from vsgl_wgpu.apps.demo import Demo
    from vsgl_wgpu.frame.renderer import RenderSettings
    from vsgl_wgpu.scene.loader import load_scene

    def make(target_ms, spin_px=4.0):
        scene = load_scene(SCENES / "cornell_box.json")
        canvas = OffscreenRenderCanvas(size=(W, H))
        given = RenderSettings()
        moving = dataclasses.replace(given, shadow=dataclasses.replace(given.shadow,
                                                                       pixel_rays=1))
        demo = Demo(gpu, scene, canvas, given, method="direct", out_dir=tmp_path,
                    target_ms=target_ms, moving_settings={"direct": moving}, spin_px=spin_px)
        return demo, canvas

    return make


def _still(demo):
    """Camera and lights unchanged for a second (the clock of the last change set back)."""
    from vsgl_wgpu.apps.demo import REFINE_SETTLE_S

    demo.spin_px = 0.0
    demo.last_change -= 4 * REFINE_SETTLE_S


def test_the_demo_renders_lower_while_moving_and_refines_when_still(demo_and_canvas, gpu):
    from vsgl_wgpu.frame.renderer import Renderer

    demo, canvas = demo_and_canvas(target_ms=1e-3)  # every real frame is far too slow
    for _ in range(4):
        canvas.draw()
    assert demo.state == "moving" and demo.pacer.level > 0
    assert demo.render_size[0] < W and demo.render_size[1] < H
    assert demo.renderer.settings.shadow.pixel_rays == 1  # the moving settings
    assert f"{demo.render_size[0]}x{demo.render_size[1]}" in demo.title()
    assert "moving" in demo.title() and "R512" in demo.title()

    _still(demo)
    img = canvas.draw()
    assert demo.state == "refining" and demo.render_size == (W, H)
    assert demo.renderer.settings.shadow.pixel_rays == 4  # the given settings
    full = Renderer(gpu, dataclasses.replace(demo.scene), W, H, "direct")
    full.frame()
    d = np.abs(img[..., :3].astype(int) - full.images().display.astype(int))
    assert d.max() <= 1  # the canvas format's sRGB vs the composite's: one 8-bit step

    frames = []
    demo.renderer.frame = lambda: frames.append(1)  # would render the method again
    for _ in range(3):
        assert np.array_equal(canvas.draw(), img)
    assert frames == [] and demo.state == "still" and "still" in demo.title()

    demo.handle_event({"event_type": "wheel", "dx": 0, "dy": 50, "x": 0, "y": 0,
                       "modifiers": ()})
    canvas.draw()
    assert demo.state == "moving" and demo.render_size[0] < W
    assert not demo.failed
    canvas.close()


def test_frames_within_the_target_keep_full_resolution_while_moving(demo_and_canvas):
    demo, canvas = demo_and_canvas(target_ms=1e6)
    for _ in range(6):
        canvas.draw()
    assert demo.state == "moving" and demo.pacer.level == 0 and demo.render_size == (W, H)
    assert not demo.failed
    canvas.close()


def test_the_demo_command_paces_a_spinning_view_headless(tmp_path):
    """`demo --spin` offscreen (RENDERCANVAS_FORCE_OFFSCREEN: no X): the budget chooser's
    message per method, the frames drawn, a clean exit."""
    import os
    import subprocess
    import sys

    from conftest import ROOT

    env = {**os.environ, "RENDERCANVAS_FORCE_OFFSCREEN": "1"}
    p = subprocess.run([sys.executable, "-m", "vsgl_wgpu", "demo", "--method", "rsm",
                        "--size", "80x60", "--max-frames", "4", "--spin", "3", "--target-ms",
                        "1", "--out", str(tmp_path)], env=env, cwd=ROOT, capture_output=True,
                       text=True, timeout=300, check=False)
    assert p.returncode == 0, p.stderr
    assert "demo: rsm while moving" in p.stdout and "demo: 4 frames" in p.stdout, p.stdout
    assert "Traceback" not in p.stderr
