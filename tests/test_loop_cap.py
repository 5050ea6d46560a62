"""lavapipe ends every loop of an invocation once 65535 iterations have run in total (gallivm's
LP_MAX_TGSI_LOOP_ITERATIONS), silently: the renderer refuses configurations that would pass it
(Gpu.loop_cap, device.check_loop_iterations) and keeps its long loops below it."""

import numpy as np
import pytest
from conftest import SCENES

from vsgl_wgpu.core.errors import UserError
from vsgl_wgpu.core.kernel import run_wgsl
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings
from vsgl_wgpu.methods.rsm.settings import RsmSettings
from vsgl_wgpu.methods.vsgl.settings import VsglSettings
from vsgl_wgpu.scene.loader import load_scene

# two loops in a row, of a0.x and a0.y iterations: how many each ran
LOOPS = """
  var a = 0u;
  for (var i = 0u; i < u32(a0.x); i++) { a += 1u; }
  var b = 0u;
  for (var i = 0u; i < u32(a0.y); i++) { b += 1u; }
  out[0] = vec4<f32>(f32(a), f32(b), 0.0, 0.0);"""


def run_loops(device, first: int, second: int) -> tuple[int, int]:
    out = run_wgsl(device, [], LOOPS, np.array([[first, second, 0, 0]], np.float32), 1)
    return int(out[0, 0]), int(out[0, 1])


def test_the_cap_is_what_the_adapter_does(gpu):
    """One loop of 70 000 iterations runs 65 535 times, and a loop after one of 60 000 gets only
    what is left (measured 5426); without a cap (GPUs) both run to the end."""
    first, _ = run_loops(gpu.device, 70_000, 0)
    assert first == min(70_000, gpu.loop_cap or 70_000)
    first, second = run_loops(gpu.device, 60_000, 10_000)
    assert first == 60_000
    if gpu.loop_cap:
        assert second <= gpu.loop_cap - 60_000
    else:
        assert second == 10_000


@pytest.mark.parametrize("method,settings", [
    ("rsm", RenderSettings(rsm_size=512, rsm=RsmSettings(gather="full"))),
    ("vsgl", RenderSettings(rsm_size=256, vsgl=VsglSettings(count=30_000, placement="fis"))),
    ("vsgl", RenderSettings(rsm_size=256, vsgl=VsglSettings(count=8_000, placement="cut"))),
])
def test_configurations_past_the_cap_are_refused(gpu, method, settings):
    if gpu.loop_cap is None:
        pytest.skip("this adapter has no loop cap")
    scene = load_scene(SCENES / "glossy.json")  # glossy: three VSGL light loops
    with pytest.raises(UserError, match="lavapipe stops every loop"):
        Renderer(gpu, scene, 8, 8, method, settings)


def test_full_gather_at_rsm_256_is_within_the_cap(gpu):
    """Four VPLs per iteration: 256 + 256·64 iterations (one per iteration, 256 + 65 536, would
    lose the last RSM row's VPLs)."""
    scene = load_scene(SCENES / "cornell_box.json")
    Renderer(gpu, scene, 8, 8, "rsm", RenderSettings(rsm_size=256, rsm=RsmSettings(gather="full")))
