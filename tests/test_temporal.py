"""The temporal average of the indirect image (vsgl_wgpu/frame/temporal.py): it leaves a still
image exactly as it was, takes the flicker out of small light steps, lags a moving light by no
more than its bound, starts afresh after a jump, and follows a moving camera by reprojection."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import SCENES, mask_of

from vsgl_wgpu.frame.renderer import Renderer, RenderSettings
from vsgl_wgpu.frame.temporal import VIEW_MOTION_STRIDE, TemporalSettings, blend_weight
from vsgl_wgpu.scene.loader import load_scene
from vsgl_wgpu.truth.metrics import flicker_steps, relmse
from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
from bench_shadows import atrium  # noqa: E402
from camera_motion import main as camera_main  # noqa: E402
from camera_motion import pan_flicker, panned, shifted_change, whole_pixel_frames  # noqa: E402
from visibility import _moved  # noqa: E402

OFF = TemporalSettings(frames=1)


def _renderer(gpu, scene, method, size=(48, 48), temporal=TemporalSettings(), **kw):
    return Renderer(gpu, scene, *size, method,
                    RenderSettings(rsm_size=128, temporal=temporal, **kw))


def _indirect(r):
    r.frame()
    return r.images().indirect.copy()


@pytest.fixture(scope="module")
def cornell():
    return load_scene(SCENES / "cornell_box.json")


@pytest.mark.parametrize("method", ["rsm", "ism"])
def test_a_still_light_renders_the_same_image_with_or_without_the_average(gpu, cornell, method):
    """Every method is deterministic, so a light that stands still converges to its first
    frame: bit for bit, in the first frame and after many."""
    on, off = _renderer(gpu, cornell, method), _renderer(gpu, cornell, method, temporal=OFF)
    first = _indirect(off)
    assert np.array_equal(_indirect(on), first)
    for _ in range(5):
        on.set_lights(list(cornell.lights))  # a new list of the same lights: no motion
        img = _indirect(on)
    assert np.array_equal(img, first)
    assert off.temporal is None and on.temporal is not None


def test_one_still_frame_fills_the_history(gpu, cornell):
    """A light that stood still for one frame starts to move with the history of one that stood
    for the average's 16: the same image at every later step, bit for bit."""
    light = cornell.lights[0]
    out = []
    for still in (1, 16):
        r = _renderer(gpu, cornell, "rsm")
        for _ in range(1 + still):
            _indirect(r)
        steps = []
        for k in range(1, 4):
            r.set_light(_moved(light, np.array([1e-4 * k, 0.0, 0.0])))
            steps.append(_indirect(r))
        out.append(steps)
    for a, b in zip(*out):
        assert np.array_equal(a, b)


def test_blend_weight_follows_the_motion():
    s = TemporalSettings(frames=16, lag=0.02)
    assert blend_weight(s, 0.0) == 1 / 16
    assert blend_weight(s, 0.001) == 1 / 16  # slower than the history's own decay
    assert blend_weight(s, 0.01) == pytest.approx(0.5)
    assert blend_weight(s, 0.02) == 1.0 and blend_weight(s, 5.0) == 1.0
    assert blend_weight(TemporalSettings(frames=1), 0.0) == 1.0


def _lit_distance(r, view=0):
    """r of frame/temporal.py for light view `view`, as the GPU measured it last frame."""
    record = r.graph.read_buffer("temporal.motion").view(np.float32)[view * VIEW_MOTION_STRIDE // 4:]
    return 1.0 / record[2]


def test_lit_distance_is_where_the_light_lands(gpu, write_scene):
    """A spot 14 m above the atrium's floor lands ~13 m away (the floor and the pillars); a
    spot 5 cm from a wall, aimed at it, a few centimetres away (it sees only the wall), though
    the rest of the atrium lies metres away."""
    doc = atrium()
    r = _renderer(gpu, load_scene(write_scene(doc)), "rsm", (16, 16))
    r.frame()
    assert 11.0 < _lit_distance(r) < 14.0, _lit_distance(r)
    doc["lights"][0].update(position=[0.0, 3.0, 9.95], target=[0.0, 3.0, 10.0])
    r = _renderer(gpu, load_scene(write_scene(doc, "wall.json")), "rsm", (16, 16))
    r.frame()
    assert 0.05 <= _lit_distance(r) < 0.15, _lit_distance(r)


@pytest.mark.parametrize("method", ["rsm", "ism"])
def test_the_average_takes_the_flicker_out_of_small_light_steps(gpu, write_scene, method):
    """The issue's case: 1 cm steps of a spot 14 m up in an atrium. Without the average RSM's
    and ISM's indirect images change by 0.97 % and 2.5 % of their mean per step (64×48, 8
    steps), where the true image moves by ~1e-4; with it (64 frames, from a light that stood
    still for a frame) by 0.083 % and 0.17 % (16 frames: 0.13 % and 0.26 %). Bound: ≤ 0.6 % and ≤ 1/3 of the unaveraged change."""
    scene = load_scene(write_scene(atrium()))
    way = np.array([1.0, 0.0, 0.3]) / np.linalg.norm([1.0, 0.0, 0.3]) * 0.01
    light = scene.lights[0]
    out = {}
    for name, temporal in (("off", OFF), ("on", TemporalSettings())):
        r = _renderer(gpu, scene, method, (64, 48), temporal)
        _indirect(r)  # a still frame fills the history
        frames = [_indirect(r)]
        for k in range(1, 9):
            r.set_light(_moved(light, k * way))
            frames.append(_indirect(r))
        out[name] = float(flicker_steps(frames, mask_of(r)).mean())
    print(method, out)
    assert out["on"] <= 0.006 and out["on"] <= out["off"] / 3, out


def test_a_moving_light_lags_no_more_than_the_bound(gpu, cornell):
    """A spot moving at a constant speed, 1/32 of the lag bound per frame: after 48 frames the
    average lies nearer to this frame's image than the image of the light one lag bound
    (lag · lit distance) back along its path does. A jump of more than the bound starts the
    average afresh: the next frame is that frame's image exactly."""
    s = TemporalSettings()
    light = cornell.lights[0]
    avg = _renderer(gpu, cornell, "vsgl")
    raw = _renderer(gpu, cornell, "vsgl", temporal=OFF)
    avg.frame()
    r_lit = _lit_distance(avg)
    way = np.array([1.0, 0.0, 0.0])
    step = way * s.lag * r_lit / 32
    for k in range(48):
        avg.set_light(_moved(light, k * step))
        img = _indirect(avg)
    raw.set_light(_moved(light, 47 * step))
    now = _indirect(raw)
    raw.set_light(_moved(light, 47 * step - way * s.lag * r_lit))
    behind = _indirect(raw)
    mask = mask_of(avg)
    err = np.abs(img - now)[mask].mean()
    bound = np.abs(behind - now)[mask].mean()
    print(f"average − now {err:.3e}, one bound back − now {bound:.3e}")
    assert 0 < err < bound
    jump = _moved(light, 47 * step + way * 2 * s.lag * r_lit)
    avg.set_light(jump)
    raw.set_light(jump)
    assert np.array_equal(_indirect(avg), _indirect(raw))


def test_a_moving_camera_reprojects_the_history(gpu, cornell):
    """A still light and a camera that pans by about three pixels (with a lag bound large
    enough to keep the history through it): the average stays within 3 % of the new view's own
    image, where keeping each pixel's history in place would be off by the pan (the same
    blend, computed here from the two raw images), and it is at least 3× nearer."""
    s = TemporalSettings(frames=8, lag=1.0)
    avg = _renderer(gpu, cornell, "vsgl", temporal=s)
    raw = _renderer(gpu, cornell, "vsgl", temporal=OFF)
    for _ in range(8):
        old = _indirect(avg)
    cam = cornell.camera
    shift = (cam.target - cam.eye) * 0.02  # about 3 px of 48 at this field of view
    side = np.cross(cam.target - cam.eye, cam.up)
    side = side / np.linalg.norm(side) * np.linalg.norm(shift)
    moved = dataclasses.replace(cam, eye=cam.eye + side, target=cam.target + side)
    avg.set_camera(moved)
    raw.set_camera(moved)
    img, new = _indirect(avg), _indirect(raw)
    mask = mask_of(raw)
    mean = new[mask].mean()
    motion = np.linalg.norm(side) / np.linalg.norm(cam.target - cam.eye)
    a = blend_weight(s, motion)
    in_place = old + a * (new - old)
    err = np.abs(img - new)[mask].mean() / mean
    naive = np.abs(in_place - new)[mask].mean() / mean
    print(f"reprojected {err:.4f}, in place {naive:.4f} (a = {a:.3f})")
    assert err < 0.03 and err * 3 < naive


def test_each_frame_runs_the_accumulate_entry_of_its_camera(gpu, cornell):
    """A still camera's frames dispatch accumulate_still over the image and accumulate_moving
    with no workgroups, a moving camera's the other way round, and a camera that stops goes back
    (lavapipe would run the moving camera's code under a mask in a shared entry: 5-8× the still
    pass's time)."""
    r = _renderer(gpu, cornell, "rsm", size=(40, 24))
    covering, empty = [0, 5, 3, 1], [0, 0, 0, 0]

    def dispatched():
        r.frame()
        return [r.graph.read_buffer(f"temporal.{k}_dispatch").view(np.uint32).tolist()
                for k in ("still", "moving")]

    assert dispatched() == [covering, empty]
    cam = cornell.camera
    moved = dataclasses.replace(cam, eye=cam.eye + 0.01 * (cam.target - cam.eye))
    r.set_camera(moved)
    assert dispatched() == [empty, covering]
    r.set_camera(moved)  # the same view again: still
    assert dispatched() == [covering, empty]


def test_methods_declare_whether_their_estimate_follows_the_pixel_grid():
    from vsgl_wgpu.methods.registry import REGISTRY
    s = RenderSettings()
    assert REGISTRY["rsm"].pixel_grid(s.rsm) and REGISTRY["ism"].pixel_grid(s.ism)
    assert not REGISTRY["vsgl"].pixel_grid(s.vsgl)
    assert REGISTRY["vsgl"].pixel_grid(dataclasses.replace(s.vsgl, visibility="ism"))
    assert not REGISTRY["ism"].pixel_grid(dataclasses.replace(s.ism, interleave=1))
    assert not REGISTRY["rsm"].pixel_grid(dataclasses.replace(s.rsm, gather="full"))
    assert TemporalSettings().follows(True) and not TemporalSettings().follows(False)
    assert TemporalSettings(follow_camera="on").follows(False)
    assert not TemporalSettings(follow_camera="off").follows(True)


def test_pan_flicker_compares_frames_a_whole_number_of_pixels_apart():
    """A sharp image panning by 0.4 px per frame with nothing else changing has no flicker: the
    metric compares frames 5 apart (2 px), where the interpolated previous frame would count
    its blur as change."""
    x = np.arange(64) * 1.0

    def frame(t):  # stripes, content moving left by 0.4 px per frame
        stripes = (np.sin(0.9 * (x + 0.4 * t)) > 0).astype(np.float64)
        return np.repeat(np.tile(stripes, (8, 1))[..., None], 3, -1)

    images = [frame(t) for t in range(12)]
    mask = np.ones((8, 64), bool)
    assert [whole_pixel_frames(k) for k in (0.4, 1.0, 2.5)] == [5, 1, 2]
    assert pan_flicker(images, mask, 0.4) < 1e-12
    assert shifted_change(images[0].sum(-1), images[1].sum(-1), mask, 0.4) > 0.1


def test_camera_motion_tool_writes_its_table(gpu, tmp_path, monkeypatch):
    """tools/camera_motion.py --quick at a tiny size: a row per motion and method, the flicker
    of the pan and the relMSE of every mode, and the figure."""
    out = tmp_path / "camera_motion.md"
    monkeypatch.setattr(sys, "argv", ["camera_motion.py", "--quick", "--size", "32", "--spp",
                                      "16", "--methods", "rsm", "--out", str(out)])
    camera_main()
    rows = [line for line in out.read_text().splitlines() if line.startswith("| pan")
            or line.startswith("| orbit")]
    assert len(rows) == 2
    assert np.isfinite(float(rows[0].split("|")[3]))  # the pan's flicker, following
    assert all(np.isfinite(float(row.split("|")[-2])) for row in rows)
    assert out.with_suffix(".png").exists()


@pytest.mark.parametrize("method", ["rsm", "ism"])
def test_a_panning_camera_keeps_the_average_of_a_pixel_grid_estimate(gpu, cornell, method):
    """A method whose estimate depends on the pixel grid (RSM's rotated pattern and its
    low-resolution pass, ISM's interleaved classes) changes by more than the view under a
    moving camera: its pattern slides over the surfaces. The average follows the camera for
    diffuse pixels, its history clamped to each frame's neighbourhood, instead of restarting:
    per frame of a one-pixel pan (48², after a still start) it changes at most 0.5× as much as
    the single frames do, and its last frame is no farther from the reference (128 spp) than
    the last single frame. Measured: flicker RSM 0.016 against 0.049, ISM 0.020 against 0.056
    (0.034 and 0.038 when the camera's motion shortened every pixel's average); relMSE RSM
    0.0297 against 0.0315, ISM 0.0089 against 0.0093."""
    avg = _renderer(gpu, cornell, method)
    raw = _renderer(gpu, cornell, method, temporal=OFF)
    for _ in range(4):
        avg.frame()
    frames = {"avg": [], "raw": []}
    for k in range(8):
        cam = panned(cornell.camera, k, 48)
        for name, r in (("avg", avg), ("raw", raw)):
            r.set_camera(cam)
            frames[name].append(_indirect(r))
    mask = mask_of(raw)
    flicker = {name: float(np.mean([shifted_change(a.sum(-1), b.sum(-1), mask, 1)
                                    for a, b in zip(images[1:], images[2:])]))
               for name, images in frames.items()}
    view = dataclasses.replace(cornell, camera=cam)
    ref = ReferenceRenderer(gpu, view, 48, 48, ReferenceSettings(spp=128, seed=2)).render()
    err = {name: relmse(images[-1], ref.indirect, mask) for name, images in frames.items()}
    print(f"{method}: flicker {flicker}, relMSE {err}")
    assert flicker["avg"] < 0.5 * flicker["raw"], flicker
    assert err["avg"] <= err["raw"], err
