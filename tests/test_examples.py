"""examples/ run as a user runs them (issue 15), at a tiny size, and their outputs compared with
what the API gives for the same request in this process: the examples stay working and show
what they claim."""

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

import vsgl_wgpu
from vsgl_wgpu.apps.tonemap import to_display
from vsgl_wgpu.core.errors import UserError

EXAMPLES = ROOT / "examples"
SIZE = (32, 24)
# Same GPU, same passes, same inputs: the renders are deterministic, so only float rounding of
# a different process is allowed (none measured on lavapipe).
RTOL = 1e-5


def run(script, *args, cwd):
    p = subprocess.run([sys.executable, EXAMPLES / script, *map(str, args)], capture_output=True,
                       text=True, cwd=cwd, timeout=300)
    assert p.returncode == 0, p.stderr
    return p.stdout


def close(a, b):
    return np.max(np.abs(a - b)) <= RTOL * max(float(np.max(np.abs(b))), 1e-6)


def test_render_png_example(tmp_path, gpu):
    out = tmp_path / "o"
    run("render_png.py", "--size", "32x24", "--out", out, cwd=tmp_path)  # not the repository
    want = vsgl_wgpu.render("cornell_box.json", "vsgl", size=SIZE, rsm_size=256, gpu=gpu)
    total = np.load(out / "total.npy")
    assert close(total, want.total) and total.mean() > 0
    import imageio.v3 as iio

    assert np.array_equal(iio.imread(out / "total.png"), to_display(total, "auto", "agx"))


def test_moving_light_example(tmp_path, gpu):
    import dataclasses

    out = tmp_path / "strip.png"
    text = run("moving_light.py", "--frames", "3", "--size", "32x24", "--out", out, cwd=tmp_path)
    assert text.count("frame ") == 3
    frames = np.load(out.with_suffix(".npy"))
    assert frames.shape == (3, 24, 32, 3)
    r = vsgl_wgpu.Renderer("cornell_box.json", "vsgl", SIZE, rsm_size=128, gpu=gpu)
    spot = r.scene.lights[0]
    for i in (0, 2):  # the frame loop's lights, rendered afresh
        a = 2 * np.pi * i / 3
        r.set_light(dataclasses.replace(spot, target=spot.target + 0.15 * np.array(
            [np.cos(a), 0.0, np.sin(a)])))
        assert close(frames[i], r.render().total), i
    assert not close(frames[0], frames[1])  # the light moved
    import imageio.v3 as iio

    assert iio.imread(out).shape == (24, 3 * 32, 3)


def notebook_cells(path):
    nb = json.loads(path.read_text())
    return [("".join(c["source"]), c.get("metadata", {}).get("tags", []))
            for c in nb["cells"] if c["cell_type"] == "code"]


def test_notebook_runs(tmp_path, gpu, monkeypatch):
    """The notebook's code cells in order in one namespace (what a kernel does; nbclient is not a
    dependency), its `parameters` cell replaced by a tiny size."""
    monkeypatch.chdir(tmp_path)
    ns = {}
    cells = notebook_cells(EXAMPLES / "notebook.ipynb")
    assert any("parameters" in tags for _, tags in cells)
    for src, tags in cells:
        exec(compile(f"SIZE = {SIZE}\nSPP = 4" if "parameters" in tags else src,
                     "notebook.ipynb", "exec"), ns)
    want = vsgl_wgpu.render("cornell_box.json", "vsgl", size=SIZE, rsm_size=256, gpu=gpu)
    assert close(ns["results"]["vsgl"].total, want.total)
    assert ns["strip"].shape == (24, 3 * 32, 3) and ns["strip"].dtype == np.uint8


def test_demo_canvas_draws(gpu):
    """The notebook demo's code path with rendercanvas's offscreen canvas in place of the
    Jupyter widget (jupyter-rfb is not installed here): it draws the scene."""
    from rendercanvas.offscreen import RenderCanvas

    from vsgl_wgpu.apps.jupyter import demo_canvas

    canvas = demo_canvas("cornell_box.json", "rsm", size=SIZE, canvas_class=RenderCanvas,
                         rsm_size=64)
    img = np.asarray(canvas.draw())
    assert img.shape[:2] == (SIZE[1], SIZE[0]) and img[..., :3].mean() > 5


def test_api_settings_are_checked_like_flags(gpu):
    with pytest.raises(UserError, match="rsm-size"):
        vsgl_wgpu.render("cornell_box.json", "vsgl", size=SIZE, rsm_size=3, gpu=gpu)
    with pytest.raises(UserError, match="unknown setting"):
        vsgl_wgpu.render("cornell_box.json", "vsgl", size=SIZE, vsgl_colour=3, gpu=gpu)
    # a choice the flag would refuse (argparse checks choices, the keywords were not checked)
    with pytest.raises(UserError, match="vsgl-placement must be one of"):
        vsgl_wgpu.make_settings(vsgl_placement="magic")
    s = vsgl_wgpu.make_settings(vsgl={"count": 128}, rsm_samples=64, shadow_pixel_rays=2)
    assert (s.vsgl.count, s.rsm.samples, s.shadow.pixel_rays) == (128, 64, 2)


def test_api_result_and_scene_untouched(gpu):
    scene = vsgl_wgpu.load_scene(ROOT / "scenes" / "cornell_box.json")
    lights = list(scene.lights)
    r = vsgl_wgpu.Renderer(scene, "direct", SIZE, gpu=gpu)
    r.set_lights([dataclasses_replace_intensity(lights[0], 2.0)])
    res = r.render(frames=2)
    assert scene.lights == lights  # the caller's Scene is not moved by the renderer
    base = vsgl_wgpu.render(scene, "direct", SIZE, gpu=gpu)
    assert np.allclose(res.direct, 2 * base.direct, rtol=1e-4, atol=1e-6)  # linear in intensity
    assert np.all(res.indirect == 0) and np.array_equal(res.total, res.direct)
    assert res.frame_ms > 0 and res.size == SIZE and res.method == "direct"
    assert set(res.timings) <= {p.name for p in r.graph.passes}


def dataclasses_replace_intensity(light, k):
    import dataclasses

    return dataclasses.replace(light, intensity=light.intensity * k)
