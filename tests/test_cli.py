"""The command line end to end, in a subprocess as a user runs it."""

import subprocess
import sys

import numpy as np
from conftest import ROOT, SCENES


def run(*args):
    return subprocess.run([sys.executable, "-m", "vsgl_wgpu", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)


def test_render_writes_float_images_and_png(tmp_path):
    out = tmp_path / "out"
    p = run("render", SCENES / "cornell_box.json", "--method", "direct", "--out", out,
            "--size", "64x48", "--timings")
    assert p.returncode == 0, p.stderr
    assert "gbuffer" in p.stdout and "python" in p.stdout  # the timing table
    import imageio.v3 as iio

    from vsgl_wgpu.apps.images import read_exr

    images = {}
    for name in ("direct", "indirect", "total"):
        a = np.load(out / f"{name}.npy")
        assert a.shape == (48, 64, 3) and a.dtype == np.float32
        assert np.array_equal(read_exr(out / f"{name}.exr"), a)
        images[name] = a
    assert np.all(images["indirect"] == 0)  # direct computes no indirect light
    assert np.array_equal(images["total"], images["direct"])
    assert images["direct"].max() > 0.1
    # row 0 is the top: the Cornell box's ceiling (unlit, outside the cone) is at the top,
    # the lit floor at the bottom
    assert images["direct"][:4].mean() < images["direct"][-8:].mean()
    png = iio.imread(out / "total.png")
    assert png.shape == (48, 64, 3) and png.dtype == np.uint8


def test_reference_writes_all_four_images_with_progress(tmp_path):
    out = tmp_path / "ref"
    p = run("render", SCENES / "cornell_box.json", "--method", "reference", "--spp", "8",
            "--size", "32x24", "--out", out)
    assert p.returncode == 0, p.stderr
    assert "8/8 spp" in p.stderr and "est. error" in p.stderr  # the progress lines
    imgs = {n: np.load(out / f"{n}.npy") for n in ("direct", "indirect", "indirect_novis", "total")}
    assert all(a.shape == (24, 32, 3) for a in imgs.values())
    assert np.allclose(imgs["total"], imgs["direct"] + imgs["indirect"], rtol=1e-5, atol=1e-7)
    assert imgs["indirect_novis"].mean() >= imgs["indirect"].mean() > 0
    assert all((out / f"{n}.png").exists() for n in imgs)


def test_rsm_interpolation_reports_refined_pixels(tmp_path):
    p = run("render", SCENES / "cornell_box.json", "--method", "rsm", "--rsm-low-factor", "4",
            "--size", "64x64", "--rsm-samples", "16", "--out", tmp_path)
    assert p.returncode == 0, p.stderr
    line = next(x for x in p.stdout.splitlines() if x.startswith("rsm interpolation"))
    fraction = float(line.split("%")[0].split()[-1]) / 100
    assert 0.05 < fraction < 0.6  # edges are refined, flat walls interpolated
    import imageio.v3 as iio

    assert iio.imread(tmp_path / "rsm_refined.png").shape == (64, 64, 3)


def test_help_documents_every_option():
    p = run("render", "--help")
    assert p.returncode == 0
    for flag in ("--method", "--out", "--size", "--timings", "--adapter", "--rsm-size",
                 "--exposure", "--shadow-normal-offset", "--shadow-depth-bias", "--rsm-samples",
                 "--rsm-low-factor", "--vsgl-count", "--spp", "--time-limit", "--target-error"):
        assert flag in p.stdout


def _one_line_error(p):
    assert p.returncode != 0
    assert "Traceback" not in p.stderr
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, p.stderr
    return lines[0]


def test_bad_inputs_exit_nonzero_with_one_line(tmp_path):
    cases = [
        (("render", tmp_path / "missing.json", "--out", tmp_path), "scene file not found"),
        (("render", SCENES / "cornell_box.json", "--out", tmp_path, "--size", "64"), "WxH"),
        (("render", SCENES / "cornell_box.json", "--out", tmp_path, "--rsm-size", "2"),
         "--rsm-size"),
        (("render", SCENES / "cornell_box.json", "--out", tmp_path, "--method", "magic"),
         "invalid choice"),
        (("render", SCENES / "cornell_box.json", "--out", tmp_path, "--size", "99999x4"),
         "image size"),
    ]
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    cases.append((("render", bad, "--out", tmp_path), "bad JSON"))
    for args, needle in cases:
        line = _one_line_error(run(*args))
        assert needle in line, line


def test_non_finite_float_flags_are_refused(tmp_path):
    """NaN passed every range check: --target-error / --time-limit nan ran the reference
    forever, --exposure nan wrote black PNGs, --budget-ms nan chose the slowest setting."""
    for flag in ("--exposure", "--target-error", "--time-limit", "--budget-ms",
                 "--shadow-normal-offset", "--rsm-radius"):
        for value in ("nan", "inf"):
            p = run("render", SCENES / "cornell_box.json", "--method", "reference", "--out",
                    tmp_path, "--size", "8x8", flag, value)
            line = _one_line_error(p)
            assert p.returncode == 2 and flag in line and "finite" in line, line


def test_warnings_are_printed_when_the_load_then_fails(tmp_path):
    """They were recorded and lost when the scene failed to load afterwards."""
    import json

    from conftest import plane_scene

    (tmp_path / "d.obj").write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n")
    doc = plane_scene(extra_meshes=[{"file": "d.obj", "albedo": [1, 1, 1], "roughness": None}])
    doc["render"] = {"width": 0, "height": 8}
    (tmp_path / "s.json").write_text(json.dumps(doc))
    p = run("render", tmp_path / "s.json", "--out", tmp_path / "o")
    assert p.returncode == 2
    lines = p.stderr.splitlines()
    assert "dropped 1 degenerate" in lines[0] and "render.width" in lines[-1], p.stderr


def test_external_meshes_need_the_flag(tmp_path):
    import json

    from conftest import plane_scene

    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "scene").mkdir()
    doc = plane_scene(extra_meshes=[{"file": "../tri.obj", "albedo": [1, 1, 1], "roughness": None}])
    (tmp_path / "scene" / "s.json").write_text(json.dumps(doc))
    args = ("render", tmp_path / "scene" / "s.json", "--out", tmp_path / "o", "--size", "8x8")
    line = _one_line_error(run(*args))
    assert "outside the scene's folder" in line and "--allow-external-meshes" in line
    p = run(*args, "--allow-external-meshes")
    assert p.returncode == 0, p.stderr


def test_bad_out_is_refused_before_rendering(tmp_path):
    """An unusable --out was found only when writing, after the whole render (the
    reference's progress lines came first)."""
    (tmp_path / "file").write_text("")
    for out in (tmp_path / "file", tmp_path / "file" / "sub"):
        p = run("render", SCENES / "cornell_box.json", "--method", "reference", "--spp",
                "16", "--size", "16x16", "--out", out)
        line = _one_line_error(p)
        assert "--out" in line and "not a directory" in line, line
