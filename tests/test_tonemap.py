"""Tone maps (issue 15): the WGSL of the demo's present shader and the numpy of the PNG files
are one formula; the filmic ones keep highlights below white; auto exposure hits its key."""

import numpy as np
import pytest
import wgpu

from vsgl_wgpu.apps.tonemap import TONEMAPS, auto_exposure, srgb_encode, to_display, tone_map
from vsgl_wgpu.core.kernel import run_wgsl


def ramp() -> np.ndarray:
    """Grey and coloured ramps from black to 64× white, log-spaced, plus exact zeros."""
    t = np.concatenate([[0.0], np.geomspace(1e-4, 64.0, 255)])
    tints = np.array([[1, 1, 1], [1, 0.2, 0.05], [0.1, 0.9, 0.3], [0.05, 0.1, 1.0]])
    return (t[:, None, None] * tints[None]).reshape(-1, 3)


@pytest.mark.parametrize("op", TONEMAPS)
def test_wgsl_and_numpy_agree_on_a_ramp(gpu, op):
    x = ramp()
    inputs = np.zeros((len(x), 4), np.float32)
    inputs[:, :3] = x
    got = run_wgsl(gpu.device, ["common/tonemap.wgsl"],
                   f"out[0] = vec4<f32>(srgb_encode(tone_map(a0.rgb, {TONEMAPS.index(op)}u)), 0.0);",
                   inputs, 1)[:, :3]
    want = srgb_encode(tone_map(x.astype(np.float32), op))
    assert np.max(np.abs(got - want)) < 2e-4  # float32 against float64: far below one 8-bit step


def test_present_shader_matches_the_png(gpu):
    """The demo's blit (present.wgsl into an rgba8unorm target, sRGB in the shader) gives the
    PNG's pixels for every tone map and an exposure, to one 8-bit step (rounding)."""
    from vsgl_wgpu.apps.present import Presenter

    x = ramp().astype(np.float32)
    w, h = 64, len(x) // 64
    img = np.concatenate([x, np.ones((len(x), 1), np.float32)], 1).reshape(h, w, 4)
    dev = gpu.device
    tex = dev.create_texture(size=(w, h, 1), format="rgba32float",
                             usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST)
    dev.queue.write_texture({"texture": tex}, img.tobytes(), {"bytes_per_row": w * 16,
                                                               "rows_per_image": h}, (w, h, 1))
    p = Presenter(dev, "rgba8unorm")
    p.bind({"ramp": tex})
    for op in TONEMAPS:
        shot = p.render_to_array((w, h), "ramp", exposure=0.7, tonemap=op)
        want = to_display(img[..., :3], 0.7, op)
        assert np.max(np.abs(shot.astype(int) - want.astype(int))) <= 1, op


def test_filmic_maps_keep_highlights_and_order():
    x = np.geomspace(1e-3, 1e3, 200)[:, None] * np.ones(3)
    for op in ("aces", "agx"):
        y = tone_map(x, op)[:, 1]
        assert np.all(np.diff(y) >= -1e-12), op  # monotone
        assert y[np.searchsorted(x[:, 0], 1.0)] < 0.95, op  # white at exposure 1 is not burnt out
        assert y[-1] > 0.95, op  # and it still reaches white far above
    assert tone_map(x, "clamp")[np.searchsorted(x[:, 0], 1.0), 0] == 1.0
    with pytest.raises(ValueError):
        tone_map(x, "reinhard")


def test_auto_exposure_maps_the_log_average_to_middle_grey():
    rng = np.random.default_rng(0)
    img = np.exp(rng.normal(-3, 1.5, (24, 32, 1))) * np.ones(3)
    img[:4] = 0  # black background left out
    e = auto_exposure(img)
    lum = (img * e) @ [0.2126, 0.7152, 0.0722]
    assert np.exp(np.mean(np.log(1e-6 * e + lum[4:]))) == pytest.approx(0.18, rel=1e-3)
    assert auto_exposure(np.zeros((4, 4, 3))) == 1.0
    assert np.array_equal(to_display(img, "auto", "aces"), to_display(img, e, "aces"))


def test_cli_writes_the_tone_mapped_png_of_the_linear_floats(tmp_path):
    import subprocess
    import sys

    import imageio.v3 as iio
    from conftest import ROOT, SCENES

    out = tmp_path / "o"
    p = subprocess.run([sys.executable, "-m", "vsgl_wgpu", "render", SCENES / "cornell_box.json",
                        "--method", "direct", "--size", "32x24", "--out", out,
                        "--tonemap", "agx", "--exposure", "auto"],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr
    total = np.load(out / "total.npy")
    assert total.max() > 1.0  # linear radiance, not display values
    assert np.array_equal(iio.imread(out / "total.png"), to_display(total, "auto", "agx"))
    # the three PNGs share the total's exposure
    e = auto_exposure(total)
    assert np.array_equal(iio.imread(out / "direct.png"), to_display(np.load(out / "direct.npy"), e, "agx"))
    bad = subprocess.run([sys.executable, "-m", "vsgl_wgpu", "render", SCENES / "cornell_box.json",
                          "--out", out, "--exposure", "bright"], capture_output=True, text=True,
                         cwd=ROOT, timeout=60)
    assert bad.returncode == 2 and "exposure" in bad.stderr


def test_demo_tone_map_keys(gpu, monkeypatch, tmp_path):
    """The demo's o (next tone map) and x (meter the exposure) keys: what it draws is the PNG
    formula of the renderer's total with that tone map and exposure (one or two 8-bit steps:
    the canvas's sRGB encoding is the format's)."""
    monkeypatch.setenv("RENDERCANVAS_FORCE_OFFSCREEN", "1")
    from conftest import SCENES
    from rendercanvas.offscreen import OffscreenRenderCanvas

    from vsgl_wgpu.apps.demo import Demo
    from vsgl_wgpu.frame.renderer import RenderSettings
    from vsgl_wgpu.scene.loader import load_scene

    scene = load_scene(SCENES / "gltf_demo.glb")
    canvas = OffscreenRenderCanvas(size=(40, 30))
    demo = Demo(gpu, scene, canvas, RenderSettings(rsm_size=64), method="direct",
                out_dir=tmp_path, auto_exposure=True)
    canvas.draw()  # meters the first frame (--exposure auto)
    total = demo.renderer.images().total
    assert demo.exposure == pytest.approx(auto_exposure(total))
    for op in ("aces", "agx", "clamp"):
        demo.handle_key("o")
        assert demo.tonemap == op
        img = np.asarray(canvas.draw())[..., :3].astype(int)
        want = to_display(total, demo.exposure, op).astype(int)
        assert np.abs(img - want).max() <= 2, op
    demo.exposure = 5.0
    demo.handle_key("x")
    canvas.draw()
    assert demo.exposure == pytest.approx(auto_exposure(total))
    canvas.close()
