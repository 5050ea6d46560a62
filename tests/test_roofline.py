"""The roofline tool (tools/roofline.py, tools/roofline_work.py, tools/bench.py): the rate
microbenchmarks run and give positive finite rates, the work model's bytes are the pass's
textures' bytes, the table has a row for every pass of every method (32², one frame), and the
near field's model lists the VSGLs the shader refines."""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import fields
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

import bench  # noqa: E402
from roofline import Rates, Work, measure_rates  # noqa: E402
from roofline_work import Frame, base_name, graph_bytes, near_lists, pass_work  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402


@pytest.fixture(scope="module")
def rates(gpu) -> Rates:
    return measure_rates(gpu, scale=0.01, warmup=0, repeats=1)


@pytest.fixture(scope="module")
def scene():
    return load_scene(ROOT / "scenes" / "cornell_box.json")


def test_rates_are_positive_and_finite(rates):
    for f in fields(Rates):
        value = getattr(rates, f.name)
        if f.name != "timer":
            assert math.isfinite(value) and value > 0, f"{f.name} = {value}"


def test_composite_bytes_are_its_textures(gpu, scene):
    """composite reads direct and indirect (rgba32float) and writes total (rgba32float) and the
    display (rgba8unorm): 32 bytes read and 20 written per pixel, all of them texture bytes;
    its ops are 3 pow (one exp2 and one log2 each) per pixel."""
    r = Renderer(gpu, scene, 32, 32, "direct", RenderSettings())
    r.frame()
    p = next(p for p in r.graph.passes if p.name == "composite")
    px = 32 * 32
    assert graph_bytes(p) == (32 * px, 20 * px, 52 * px)
    w = pass_work(Frame(r), p)
    assert (w.bytes_read, w.bytes_written, w.texture_bytes) == (32 * px, 20 * px, 52 * px)
    assert w.ops.exp == 6 * px and w.model


def test_unknown_pass_gets_bytes_only(gpu, scene, rates):
    r = Renderer(gpu, scene, 32, 32, "direct", RenderSettings())
    r.frame()
    composite = next(p for p in r.graph.passes if p.name == "composite")
    stranger = SimpleNamespace(name="a_pass_added_later@2", reads=composite.reads,
                               writes=composite.writes)
    w = pass_work(Frame(r), stranger)
    assert w == Work(*graph_bytes(composite))
    assert w.model == "" and w.bound(rates)[0] > 0
    assert base_name("rsm_gather@3") == "rsm_gather"


def _small(s):
    """The same passes with fewer points to splat (seconds less per ISM frame on lavapipe)."""
    return dataclasses.replace(
        s, ism=dataclasses.replace(s.ism, points=4096, points_per_vpl=512, vpls=64),
        vsgl=dataclasses.replace(s.vsgl, visibility_points=4096, visibility_points_per_light=512))


def test_table_has_every_pass_of_every_method(gpu, scene, rates):
    for name, (method, settings) in bench.variants().items():
        run = bench.bench(gpu, scene, 32, method, _small(settings), frames=1, warmup=0)
        rows = bench.roofline_rows({32: run}, rates)
        timed = [k for k in run.row if k in {p.name for p in run.passes}]
        assert [p.name for p in run.passes] == timed and timed, name  # every timed pass
        assert len(rows) == 2 + len(run.passes), name
        for p, row in zip(run.passes, rows[2:]):
            assert row.startswith(f"| {p.name} | 32² | "), (name, row)
            assert p.work.model and "op model failed" not in row, (name, row)
            assert math.isfinite(p.work.bound(rates)[0])


@pytest.mark.parametrize("near", ["deep", "patches"])
@pytest.mark.parametrize("shape", ["cpu", "gpu"])
def test_near_field_model_lists_what_the_shader_refines(gpu, scene, shape, near):
    """vsgl_near's work model counts the sub-lights from a CPU replica of the shader's listing:
    on the Cornell box at 64², an invocation (a 4×8 block, or a pixel) changes the light loops'
    image exactly where the replica lists a VSGL for it, in both kernel shapes; with `--vsgl-near
    deep` or `patches` some of them refine sub-lights further (deeper sub-lights, cells)."""
    s = dataclasses.replace(RenderSettings(), kernel_shape=shape,
                            vsgl=dataclasses.replace(RenderSettings().vsgl, near=near))
    r = Renderer(gpu, scene, 64, 64, "vsgl", s)
    r.frame()
    f = Frame(r)
    p = next(p for p in r.graph.passes if base_name(p.name) == "vsgl_near")
    listed, subs, cells = near_lists(f, p, f.word(p, "vsgl.cut"))
    changed = np.any(r.graph.read_texture("vsgl_near.out")[..., :3]
                     != r.graph.read_texture("vsgl_shade.out")[..., :3], axis=-1)
    bx, by = p.block
    rows, cols = listed.shape
    padded = np.zeros((rows * by, cols * bx), bool)
    padded[:64, :64] = changed
    per_invocation = padded.reshape(rows, by, cols, bx).any(axis=(1, 3))
    assert (listed > 0).any()
    np.testing.assert_array_equal(per_invocation, listed > 0)
    assert (subs >= listed).all() and subs.sum() > 4 * listed.sum()
    assert 0 < cells.sum() < subs.sum(), (cells.sum(), subs.sum())
