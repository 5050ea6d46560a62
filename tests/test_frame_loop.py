"""The frame loop's Python cost (issue #17): a frame replays the commands recorded from the
passes' first `encode` (core/commands.py) instead of calling wgpu-py per command, renders the
same image as the passes' own encoding, and calls no wgpu-py encoding method and keeps no
allocation after its first frame.

Time: issue #17's goal is 0.5 ms of Python per frame, measured by tools/bench.py (0.23-0.70 ms
for every method at 256² and 512² on 2026-12-25). The time test here is a regression guard, not
the benchmark: the fastest of 30 frames of VSGL and ISM at 64×48, this thread's CPU time, against
encoding the same passes through wgpu-py in the same process, interleaved frame by frame. An
absolute bound failed by machine speed, not by a change: the same code's fastest frame took
0.41-0.97 ms in processes started minutes apart on this VM (its bound was 0.75 ms; a fresh CI
clone measured ISM at 0.773), while the ratio to wgpu-py's encoding stayed 0.55-0.68 (VSGL and
ISM, replay with timestamps and the uniform upload, wgpu-py without timestamps): ≤ 0.8 holds,
and encoding through wgpu-py again makes it ≥ 1. The fastest frame, not the lower quartile:
what a change adds, it adds to every frame, while lavapipe's own threads, which run the previous
frame's work on the same two cores, slow some."""

from __future__ import annotations

import os
import time
import tracemalloc

import numpy as np
import pytest
from conftest import SCENES
from wgpu.backends.wgpu_native import _api as native

W, H = 64, 48
REPLAY_SHARE = 0.8  # a regression guard (module docstring); the 0.5 ms goal is tools/bench.py's
PYTHON_MS_MAX = 2.0
FRAMES = 30


@pytest.fixture(scope="module")
def scene():
    from vsgl_wgpu.scene.loader import load_scene

    return load_scene(SCENES / "cornell_box.json")


def _renderer(gpu, scene, method, timing=True, **settings):
    """ISM with fewer VPLs and points than its defaults: the same passes in less GPU time."""
    from vsgl_wgpu.frame.renderer import Renderer, RenderSettings
    from vsgl_wgpu.methods.ism.settings import IsmSettings

    ism = IsmSettings(vpls=64, points=16384, points_per_vpl=1024)
    return Renderer(gpu, scene, W, H, method, RenderSettings(ism=ism, **settings), timing=timing)


def _encoded_by_wgpu_py(gpu, r) -> np.ndarray:
    """The frame as the passes encode it through wgpu-py, no recording: its total image."""
    g = r.graph
    enc = gpu.device.create_command_encoder()
    for i, p in enumerate(g.passes):
        p.encode(enc, None)
    gpu.device.queue.submit([enc.finish()])
    return g.read_texture(r.total)


@pytest.mark.parametrize("method", ["direct", "rsm", "vsgl", "ism"])
@pytest.mark.parametrize("timing", [True, False])
def test_the_replayed_frame_renders_what_the_passes_encode(gpu, scene, method, timing):
    """Replayed (timestamps per pass, or compute passes merged) = encoded pass by pass through
    wgpu-py, bit for bit; two lights: seven light views."""
    from vsgl_wgpu.scene.loader import load_scene

    for s in (scene, load_scene(SCENES / "two_lights.json")):
        r = _renderer(gpu, s, method, timing, rsm_size=64)
        r.frame()
        replayed = r.graph.read_texture(r.total)
        assert np.array_equal(replayed, _encoded_by_wgpu_py(gpu, r))
        assert np.isfinite(replayed).all() and replayed[..., :3].max() > 0


@pytest.mark.parametrize("method", ["vsgl", "ism"])
def test_without_timing_consecutive_compute_passes_are_one(gpu, scene, method):
    """timing=False: each run of compute passes (between render passes, or a pass that clears
    buffers first) is one compute pass; timing=True: one pass per graph pass (its timestamps)."""
    timed, merged = (_renderer(gpu, scene, method, t, rsm_size=64) for t in (True, False))
    timed.frame(), merged.frame()
    passes = merged.graph.passes
    runs = sum(p.kind == "render" or i == 0 or passes[i - 1].kind == "render"
               or bool(getattr(p, "clear", ())) for i, p in enumerate(passes))
    assert merged.graph.commands.pass_count == runs < len(passes)
    assert timed.graph.commands.pass_count == len(timed.graph.passes)
    assert merged.frame().passes == [] and len(timed.frame().passes) == len(passes)


def test_a_frame_calls_no_wgpu_py_encoding_and_no_pass_encode(gpu, scene, monkeypatch):
    """After the first frame: no pass's `encode`, no wgpu-py pass or command wrapper runs (the
    commands go through the recorded C calls), and frames allocate nothing that stays."""
    r = _renderer(gpu, scene, "vsgl", rsm_size=64)
    r.frame()
    calls = []

    def forbid(name):
        def f(*a, **k):
            calls.append(name)
            raise AssertionError(f"{name} called in a frame")
        return f

    for cls, names in ((native.GPUCommandEncoder, ("begin_compute_pass", "begin_render_pass",
                                                   "clear_buffer", "copy_buffer_to_buffer",
                                                   "resolve_query_set")),
                       (native.GPUComputePassEncoder, ("set_pipeline", "set_bind_group",
                                                       "dispatch_workgroups", "end")),
                       (native.GPURenderPassEncoder, ("set_pipeline", "draw", "end"))):
        for name in names:
            monkeypatch.setattr(cls, name, forbid(f"{cls.__name__}.{name}"))
    for p in r.graph.passes:
        monkeypatch.setattr(p, "encode", forbid(f"{p.name}.encode"))
    for _ in range(3):
        r.frame()
    tracemalloc.start()
    try:
        before = tracemalloc.take_snapshot()
        for _ in range(10):
            r.frame()
        after = tracemalloc.take_snapshot()
    finally:
        tracemalloc.stop()
    grown = sum(s.size_diff for s in after.compare_to(before, "filename"))
    assert calls == []
    assert grown < 16 * 1024, f"{grown} bytes stayed allocated after 10 frames"


@pytest.mark.parametrize("method", ["vsgl", "ism"])
def test_python_time_per_frame_is_well_below_encoding_through_wgpu_py(gpu, scene, method):
    """Uniform upload and encoding (FrameTiming.encode_cpu_ms) with per-pass timestamps, as
    tools/bench.py measures it, after the camera moved (so the uniforms are uploaded), against
    encoding the same passes through wgpu-py (without timestamps) in the same process, frame by
    frame: the fastest replayed frame at most REPLAY_SHARE of the fastest encoded one, and under
    PYTHON_MS_MAX outright."""
    r = _renderer(gpu, scene, method, rsm_size=128)
    r.frame()
    g = r.graph
    replayed, encoded = [], []
    for _ in range(FRAMES):
        r.set_camera(r.scene.camera)  # repacks the uniforms: frame() uploads them
        replayed.append(r.frame().encode_cpu_ms)
        c0 = time.thread_time()
        enc = gpu.device.create_command_encoder()
        for p in g.passes:
            p.encode(enc, None)
        cmd = enc.finish()
        encoded.append((time.thread_time() - c0) * 1e3)
        gpu.device.queue.submit([cmd])  # a finished buffer never submitted stays alive
    # the fastest frame: other threads only add time (CI shares its 2 cores with lavapipe's),
    # and the question is what the frame loop itself costs
    rep, wgpu_py = min(replayed), min(encoded)
    print(f"{method}: {rep:.3f} ms CPU replayed, {wgpu_py:.3f} through wgpu-py "
          f"({rep / wgpu_py:.2f}), the fastest of {FRAMES}")
    assert rep <= REPLAY_SHARE * wgpu_py and rep <= PYTHON_MS_MAX, (rep, wgpu_py)


def test_the_api_renderer_without_timing(gpu):
    """vsgl_wgpu.Renderer(timing=False): no per-pass times, the whole frame's, the same image."""
    import vsgl_wgpu

    timed, untimed = (vsgl_wgpu.Renderer("cornell_box.json", "vsgl", (W, H), rsm_size=64,
                                         gpu=gpu, timing=t).render() for t in (True, False))
    assert untimed.timings == {} and untimed.frame_ms > 0 and len(timed.timings) > 1
    assert np.array_equal(untimed.total, timed.total)


def test_renderers_release_their_gpu_memory(gpu, scene):
    """Renderers built and dropped one after another (the budget chooser's calibration, the
    demo's sizes, a training run over many scenes) give their memory back. The graph's first
    frame used to be checked by a replay into an encoder that was finished and never submitted,
    which kept every resource of the graph alive in wgpu-native: +13 MiB per ISM renderer at
    this size (a budget training run died at 21 GB)."""
    import gc

    from vsgl_wgpu.frame.renderer import Renderer, RenderSettings

    def rss_mib() -> float:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20

    sizes = []
    for _ in range(6):
        r = Renderer(gpu, scene, W, H, "ism", RenderSettings(rsm_size=128))
        r.frame()
        del r
        gc.collect()
        sizes.append(rss_mib())
    per_renderer = (sizes[-1] - sizes[1]) / (len(sizes) - 2)
    assert per_renderer < 3.0, f"{per_renderer:.1f} MiB kept per renderer ({sizes})"
