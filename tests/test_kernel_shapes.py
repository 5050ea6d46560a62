"""The two shapes of the VSGL shading kernel (wgsl/vsgl/vsgl_shade.wgsl): `shade_blocks`, a 4×8
pixel block per invocation for CPU adapters, and `shade_pixels`, one pixel per invocation with
the VSGLs staged in workgroup memory for GPUs, and the same two shapes of the near-field pass
after it (`near_blocks`, `near_pixels`, and their `deep` and `patches` forms). They compute
the same sums, and `--kernel-shape auto` picks by adapter (Gpu.kernel_shape).

Tolerance: max |Δ| over the indirect image ≤ 1e-5 × its maximum. Both shapes add the same pairs
in the same order, but the block shape's face-on diffuse loop has its own algebra (1/d folded
into the dot products): float32 rounding only. Measured 4.8e-7 (Cornell box) and 7.2e-7 (glossy)
of the maximum, at 61×45 (partial workgroups in both shapes: 32×64 and 8×8 pixels)."""

import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, SCENES

from vsgl_wgpu.core.errors import UserError
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings
from vsgl_wgpu.methods.vsgl.settings import VsglSettings
from vsgl_wgpu.methods.vsgl.vsgl_shade import NEAR_ENTRIES
from vsgl_wgpu.scene.loader import load_scene

ENTRY = {"cpu": "shade_blocks", "gpu": "shade_pixels"}
RELATIVE = 1e-5


def shade(gpu, scene, size, rsm_size, shape, **vsgl):
    r = Renderer(gpu, scene, *size, "vsgl",
                 RenderSettings(rsm_size=rsm_size, kernel_shape=shape, vsgl=VsglSettings(**vsgl)))
    (p,) = [p for p in r.graph.passes if p.name == "vsgl_shade"]
    assert p.entry_point == ENTRY[gpu.kernel_shape(shape)]
    near = [p.entry_point for p in r.graph.passes if p.name == "vsgl_near"]
    v = r.settings.vsgl
    expected = NEAR_ENTRIES[v.near][0 if gpu.kernel_shape(shape) == "cpu" else 1]
    assert near == ([expected] if v.refines_near() else [])
    r.frame()
    return r.images().indirect


@pytest.mark.parametrize("scene,vsgl", [
    ("cornell_box", {}),
    ("cornell_box", {"near": "refine"}),  # the near field one level shallower than the default
    # the other pairs of lobes (1/|ω·n|, SG lobes for diffuse VPLs) on diffuse receivers
    ("cornell_box", {"foreshortening": "cos", "lobes": "sg"}),
    ("glossy", {}),  # glossy receivers and reflectors: all three light loops of shade_blocks
])
def test_both_shapes_give_the_same_image(gpu, scene, vsgl):
    s = load_scene(SCENES / f"{scene}.json")
    blocks, pixels = (shade(gpu, s, (61, 45), 64, shape, **vsgl) for shape in ("cpu", "gpu"))
    peak = blocks.max()
    assert peak > 0 and blocks.mean() > 0.01 * peak  # lit, not a few bright pixels
    assert np.abs(blocks - pixels).max() <= RELATIVE * peak


def test_auto_picks_the_adapters_shape(gpu):
    """The block shape on CPU adapters (here lavapipe), the per-pixel one on GPUs."""
    assert gpu.kernel_shape("auto") == ("cpu" if gpu.is_cpu else "gpu")
    if "llvmpipe" in gpu.adapter.summary.lower():
        assert gpu.is_cpu and gpu.kernel_shape("auto") == "cpu"
    assert gpu.kernel_shape("cpu") == "cpu" and gpu.kernel_shape("gpu") == "gpu"
    with pytest.raises(UserError, match="kernel shape must be"):
        gpu.kernel_shape("tpu")  # the API's settings keywords skip the flags' choices
    scene = load_scene(SCENES / "cornell_box.json")
    r = Renderer(gpu, scene, 8, 8, "vsgl", RenderSettings(rsm_size=16))
    (p,) = [p for p in r.graph.passes if p.name == "vsgl_shade"]
    assert p.entry_point == ENTRY[gpu.kernel_shape("auto")]


def test_pixel_shape_runs_every_light_up_to_the_loop_cap(gpu):
    """shade_pixels has one light loop (Gpu.loop_cap): 64 000 VSGLs all count, where a loop of
    batches around a loop over each batch lost 0.7 % of them on lavapipe (measured: the exit
    tests count too). Tolerance 1e-4 of the maximum here: 64 000 float32 terms (measured
    1.1e-5 at 50 000)."""
    if gpu.loop_cap is None:
        pytest.skip("this adapter has no loop cap")
    scene = load_scene(SCENES / "cornell_box.json")
    blocks, pixels = (shade(gpu, scene, (8, 8), 256, shape, count=64_000, placement="fis")
                      for shape in ("cpu", "gpu"))
    assert blocks.max() > 0
    assert np.abs(blocks - pixels).max() <= 1e-4 * blocks.max()
    # glossy: the block shape runs three light loops, the pixel shape one
    glossy = load_scene(SCENES / "glossy.json")
    fis = {"count": 30_000, "placement": "fis"}
    with pytest.raises(UserError, match="use --vsgl-count 21845 or less"):
        Renderer(gpu, glossy, 8, 8, "vsgl", RenderSettings(
            rsm_size=256, kernel_shape="cpu", vsgl=VsglSettings(**fis)))
    Renderer(gpu, glossy, 8, 8, "vsgl", RenderSettings(
        rsm_size=256, kernel_shape="gpu", vsgl=VsglSettings(**fis)))


def test_help_names_the_shapes():
    p = subprocess.run([sys.executable, "-m", "vsgl_wgpu", "render", "--help"],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr
    text = " ".join(p.stdout.split())
    assert "--kernel-shape {auto,cpu,gpu}" in text
    assert "4×8 pixel block per invocation" in text and "workgroup memory" in text
