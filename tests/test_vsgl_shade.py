"""The VSGL shading kernel's light loops run to the end with many VSGLs: lavapipe caps the
iterations of all loops of a shader together at 65535, so a loop over a block's pixels inside a
light loop silently drops lights (wgsl/vsgl/vsgl_shade.wgsl, add_block)."""

import numpy as np
from conftest import SCENES, mask_of, render_method

from vsgl_wgpu.scene.loader import load_scene
from vsgl_wgpu.truth.metrics import energy_ratio


def test_glossy_scene_keeps_every_vsgl_at_the_convergence_limit(gpu):
    """All three light loops run (glossy receivers and reflectors). Measured: 4096 VSGLs (one
    per RSM texel) against 1024, energy +0.6-0.9 %; with a loop over 16 pixels per light (2 × 17
    × 4096 iterations) −4 to −7 %."""
    scene = load_scene(SCENES / "glossy.json")
    r, fine = render_method(gpu, scene, "vsgl", (48, 36), 64, count=4096, placement="level")
    _, coarse = render_method(gpu, scene, "vsgl", (48, 36), 64, count=1024, placement="level")
    ratio = energy_ratio(fine.indirect, coarse.indirect, mask_of(r))
    assert np.all(np.abs(ratio - 1) < 0.025), ratio
