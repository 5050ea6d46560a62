"""The frame graph's contracts: bindings by WGSL name (swapped, missing, misspelled, unused or
mistyped bindings fail with the pass, shader and binding named), handles allocated per handle
(a subgraph built twice renders twice), passes in the order added, and the method registry."""

import dataclasses

import numpy as np
import pytest
import wgpu
from conftest import SCENES


@pytest.fixture(scope="module")
def graph(gpu):
    from vsgl_wgpu.core.graph import FrameGraph

    return FrameGraph(gpu)


def _direct_bindings(g, frame):
    gb = dict(position=g.texture("p", "rgba32float", (8, 8)),
              normal=g.texture("n", "rgba16float", (8, 8)),
              material=g.texture("m", "rgba16float", (8, 8)))
    shadow = g.texture("shadow", "r32float", (16, 16))
    out = g.texture("out", "rgba32float", (8, 8))
    return {"frame": frame, "gbuffer_position": gb["position"], "gbuffer_normal": gb["normal"],
            "gbuffer_material": gb["material"], "shadow_map": shadow, "direct_out": out}


@pytest.fixture
def frame(gpu):
    from vsgl_wgpu.frame.uniforms import FRAME_LAYOUT

    return gpu.device.create_buffer(size=FRAME_LAYOUT.size,
                                    usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)


def _add(g, bindings):
    from vsgl_wgpu.core.passes import add_compute

    return add_compute(g, "direct", "frame/direct.wgsl", bindings, size=(8, 8))


def test_bindings_by_name_are_accepted_and_sorted_into_reads_and_writes(gpu, frame):
    from vsgl_wgpu.core.graph import FrameGraph

    g = FrameGraph(gpu)
    b = _direct_bindings(g, frame)
    p = _add(g, b)
    assert [h.name for h in p.writes] == ["out"]
    assert {h.name for h in p.reads} == {"p", "n", "m", "shadow"}


@pytest.mark.parametrize("change, message", [
    # a texture where the shader writes a storage texture of another format
    (lambda b: {**b, "direct_out": b["gbuffer_normal"], "gbuffer_normal": b["direct_out"]},
     "binding 'direct_out'.*writes rgba32float, n is rgba16float"),
    # a buffer and a texture swapped
    (lambda b: {**b, "frame": b["shadow_map"], "shadow_map": b["frame"]},
     "binding 'frame'.*needs a buffer"),
    (lambda b: {k: v for k, v in b.items() if k != "gbuffer_material"},
     r"binding\(s\) \['gbuffer_material'\] not given"),
    (lambda b: {**{k: v for k, v in b.items() if k != "shadow_map"},
                "shadow_mpa": b["shadow_map"]},
     r"unknown binding\(s\) \['shadow_mpa'\]"),
])
def test_a_wrong_binding_fails_naming_pass_shader_and_binding(gpu, frame, change, message):
    from vsgl_wgpu.core.graph import FrameGraph
    from vsgl_wgpu.core.passes import BindingError

    g = FrameGraph(gpu)
    with pytest.raises(BindingError, match="pass direct \\(frame/direct.wgsl, main\\).*" + message):
        _add(g, change(_direct_bindings(g, frame)))


def test_a_binding_the_entry_point_does_not_use_fails(gpu, frame):
    """ism_vpls.wgsl's `cdf_total` touches only params and cdf: binding the VPLs too fails."""
    from vsgl_wgpu.core.graph import FrameGraph
    from vsgl_wgpu.core.passes import BindingError, add_compute

    g = FrameGraph(gpu)
    params = gpu.device.create_buffer(size=256, usage=wgpu.BufferUsage.STORAGE)
    cdf, vpls = g.buffer("cdf", 64), g.buffer("vpls", 64)
    with pytest.raises(BindingError, match=r"\['vpls'\] given but not used"):
        add_compute(g, "ism_cdf_total", "ism/ism_vpls.wgsl",
                    {"params": params, "cdf": cdf, "vpls": vpls},
                    entry_point="cdf_total", workgroups=(1, 1, 1))


def test_a_constant_buffer_cannot_be_bound_where_the_shader_writes(gpu):
    from vsgl_wgpu.core.graph import FrameGraph
    from vsgl_wgpu.core.passes import BindingError, add_compute

    g = FrameGraph(gpu)
    params = gpu.device.create_buffer(label="ism.params", size=256,
                                      usage=wgpu.BufferUsage.STORAGE)
    with pytest.raises(BindingError, match="binding 'depth'.*ism.params is a constant input"):
        add_compute(g, "ism_pull_push", "ism/ism_pull_push.wgsl",
                    {"params": params, "vpls": params, "depth": params},
                    entry_point="pull_push", workgroups=(1, 1, 1))


def test_a_buffer_past_the_binding_limit_fails_naming_it_and_the_fix(gpu):
    """`--vsgl-placement level --rsm-size 2048` sized its cluster pyramid at 512 MiB and failed
    in wgpu's buffer creation, naming no flag."""
    from vsgl_wgpu.core.errors import UserError
    from vsgl_wgpu.core.graph import FrameGraph

    g = FrameGraph(gpu)
    limit = gpu.device.limits["max-storage-buffer-binding-size"]
    g.buffer("fits", limit)
    with pytest.raises(UserError, match=r"buffer too_big: .* MiB.*--rsm-size"):
        g.buffer("too_big", limit + 4)


def test_a_pass_cannot_read_what_only_a_later_pass_writes(gpu, frame):
    from vsgl_wgpu.core.graph import FrameGraph
    from vsgl_wgpu.core.passes import add_compute

    g = FrameGraph(gpu)
    b = _direct_bindings(g, frame)
    _add(g, b)
    # a later pass writes the G-buffer positions that `direct` read
    add_compute(g, "composite", "frame/composite.wgsl", {
        "frame": frame, "direct_in": b["direct_out"], "indirect_in": b["gbuffer_normal"],
        "total_out": b["gbuffer_position"], "display_out": g.texture("d", "rgba8unorm", (8, 8))},
        size=(8, 8))
    with pytest.raises(ValueError, match="direct reads p before composite writes it"):
        g.compile()


@pytest.mark.parametrize("history", [True, False])
def test_a_history_texture_holds_what_a_later_pass_wrote_last_frame(gpu, history):
    """A counter: each frame `count` = history + 1, then `keep` writes the count into the
    history, which the next frame's `count` reads before `keep` runs: 3 after three frames.
    Without `history=True` the same graph is refused, as any read before a write."""
    from vsgl_wgpu.core.graph import FrameGraph
    from vsgl_wgpu.core.passes import add_compute

    g = FrameGraph(gpu)
    size = (8, 8)
    past = g.texture("past", "rgba32float", size, history=history)
    one, zero = g.texture("one", "rgba32float", size), g.texture("zero", "rgba32float", size)
    count = g.texture("count", "rgba32float", size)
    add_compute(g, "count", "frame/add.wgsl", {"a_in": past, "b_in": one, "sum_out": count},
                size=size)
    add_compute(g, "keep", "frame/add.wgsl", {"a_in": count, "b_in": zero, "sum_out": past},
                size=size)
    if not history:
        with pytest.raises(ValueError, match="count reads past before keep writes it"):
            g.compile()
        return
    g.use(one, wgpu.TextureUsage.COPY_DST)  # filled from the host below
    g.compile()
    gpu.device.queue.write_texture({"texture": g.textures["one"]},
                                   np.ones((8, 8, 4), np.float32).tobytes(),
                                   {"bytes_per_row": 8 * 16, "rows_per_image": 8}, (8, 8, 1))
    for _ in range(3):
        g.run_frame()
    assert np.all(g.read_texture(count) == 3.0)


def test_a_subgraph_built_twice_gets_its_own_resources(gpu):
    """The RSM factory called twice: two sets of textures, under unique names, each rendered."""
    from vsgl_wgpu.core.graph import FrameGraph
    from vsgl_wgpu.frame.rsm import rsm_pass
    from vsgl_wgpu.frame.uniforms import FRAME_LAYOUT, pack_frame
    from vsgl_wgpu.scene.gpu_scene import GpuScene
    from vsgl_wgpu.scene.loader import load_scene

    scene = load_scene(SCENES / "cornell_box.json")
    device = gpu.device
    frame = device.create_buffer(size=FRAME_LAYOUT.size,
                                 usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
    device.queue.write_buffer(frame, 0, pack_frame(scene, 32, 32, 32))
    g = FrameGraph(gpu)
    gs = GpuScene.upload(device, scene)
    a, b = rsm_pass(g, frame, gs, 32), rsm_pass(g, frame, gs, 32)
    assert a.flux.name == "rsm.flux" and b.flux.name == "rsm.flux@2"
    g.compile()
    g.run_frame()
    fa, fb = g.read_texture(a.flux), g.read_texture(b.flux)
    assert g.textures[a.flux.name] is not g.textures[b.flux.name]
    assert fa.astype(np.float32).sum() > 0 and np.array_equal(fa, fb)


def test_every_registered_method_has_flags_and_builds(gpu):
    """The registry drives the settings (and so the flags): a field per method with settings."""
    from vsgl_wgpu.frame.renderer import RenderSettings
    from vsgl_wgpu.methods.registry import REGISTRY

    fields = {f.name for f in dataclasses.fields(RenderSettings)}
    for m in REGISTRY.values():
        assert (m.name in fields) == (m.settings is not None)
        assert m.sweep and m.summary


def test_every_swept_configuration_passes_its_settings_checks():
    """The sweep's and the temporal study's configurations are valid settings: tools/sweep.py
    records one that raises as failed and leaves it out of the charts (ISM `points=4096` did so
    on every scene once the default took 8192 points per VPL)."""
    from vsgl_wgpu.apps import budget
    from vsgl_wgpu.methods.ism.settings import IsmSettings
    from vsgl_wgpu.methods.registry import REGISTRY
    from vsgl_wgpu.methods.vsgl.settings import VsglSettings

    for m in REGISTRY.values():
        for config in (*m.sweep, *m.sweep_quick, *m.temporal):
            rs = budget.render_settings(m.name, config)
            s = getattr(rs, m.name, None)
            if isinstance(s, IsmSettings):
                s.validate(rs.rsm_size)
            if isinstance(s, VsglSettings):
                s.level(rs.rsm_size)
                if s.visibility == "ism":
                    s.visibility_maps().validate(rs.rsm_size)
