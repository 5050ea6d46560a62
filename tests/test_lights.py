"""Spot, point and directional lights, any number, in the raster frame: each light type against
the reference (direct light, and the RSM's convergence limit for one bounce without y→x
visibility), the lights' contributions adding, and lights moved or changed between frames."""

import dataclasses
import json

import numpy as np
import pytest

from conftest import SCENES, mask_of, plane_scene

SIZE = (48, 48)


@pytest.fixture(scope="module")
def reference_of(gpu):
    from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

    cache = {}

    def render(scene, spp=128):
        key = (str(scene.path), json.dumps([repr(light) for light in scene.lights]))
        if key not in cache:
            cache[key] = ReferenceRenderer(gpu, scene, *SIZE,
                                           ReferenceSettings(spp=spp, seed=5)).render()
        return cache[key]

    return render


def _cornell_with(tmp_path, lights):
    doc = json.loads((SCENES / "cornell_box.json").read_text())
    doc.pop("light")
    doc["lights"] = lights
    for m in doc["meshes"]:
        if "file" in m:
            m["file"] = str(SCENES / m["file"])
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(doc))
    from vsgl_wgpu.scene.loader import load_scene

    return load_scene(path, allow_external_meshes=True)  # the shipped meshes, by absolute path


POINT = {"type": "point", "position": [0.278, 0.45, 0.28], "intensity": [0.3, 0.25, 0.2]}
SUN = {"type": "directional", "direction": [0.3, -1.0, 0.45], "irradiance": [2.0, 1.8, 1.5]}
SPOT = {"type": "spot", "position": [0.278, 0.530, 0.100], "target": [0.278, 0.0, 0.380],
        "intensity": [1.0, 1.0, 1.0], "cutoff_deg": 50, "beam_width_deg": 35}


def _energy(a, b, mask):
    m = np.broadcast_to(mask[..., None], a.shape)
    return float(a[m].mean() / b[m].mean())


@pytest.mark.parametrize("light", [POINT, SUN], ids=["point", "directional"])
def test_direct_light_of_each_type_on_an_open_plane_matches_the_reference(
        gpu, write_scene, reference_of, light):
    """No occluder, so no shadow edge: the direct image is the light's irradiance × BRDF."""
    from conftest import render_method
    from vsgl_wgpu.scene.loader import load_scene
    from vsgl_wgpu.truth.metrics import relmse

    doc = plane_scene()
    doc.pop("light")
    doc["lights"] = [{**light, "position": [0.0, 1.0, 0.0]} if "position" in light else light]
    scene = load_scene(write_scene(doc))
    r, im = render_method(gpu, scene, "direct", SIZE, 64)
    ref = reference_of(scene)
    mask = mask_of(r)
    assert _energy(im.direct, ref.direct, mask) == pytest.approx(1.0, abs=2e-3)
    assert relmse(im.direct, ref.direct, mask) < 2e-4


@pytest.mark.parametrize("lights", [[POINT], [SUN], [SPOT, POINT]],
                         ids=["point", "directional", "spot+point"])
def test_rsm_limit_of_each_light_type_matches_the_reference(gpu, tmp_path, reference_of, lights):
    """Every RSM texel a VPL (the full gather) is one bounce without y→x visibility, for a
    point light's six cube faces and a directional light's orthographic map as for a spot.
    Measured (RSM 64², 64², reference 256 spp): energy 0.993–0.994 and relMSE 1.7e-3–2.3e-3
    (mostly the reference's noise) for every type, as for the spot alone (0.993, 2.0e-3)."""
    from conftest import render_method
    from vsgl_wgpu.truth.metrics import noise_relmse, relmse

    scene = _cornell_with(tmp_path, lights)
    r, im = render_method(gpu, scene, "rsm", SIZE, 64, gather="full")
    ref = reference_of(scene)
    mask = mask_of(r)
    assert len(r.views) == sum({"point": 6}.get(x["type"], 1) for x in lights)
    assert _energy(im.indirect, ref.indirect_novis, mask) == pytest.approx(1.0, abs=0.015)
    noise = noise_relmse(ref.variance["indirect_novis"], ref.indirect_novis, mask)
    err = relmse(im.indirect, ref.indirect_novis, mask)
    assert err <= 1.5 * noise + 1.5e-3, (err, noise)


@pytest.mark.parametrize("method", ["direct", "rsm", "vsgl", "ism"])
def test_lights_add(gpu, tmp_path, method):
    """One bounce is linear in the emission: two lights render as the sum of each alone."""
    from conftest import render_method

    both = render_method(gpu, _cornell_with(tmp_path, [SPOT, POINT]), method, SIZE, 64)[1]
    spot = render_method(gpu, _cornell_with(tmp_path, [SPOT]), method, SIZE, 64)[1]
    point = render_method(gpu, _cornell_with(tmp_path, [POINT]), method, SIZE, 64)[1]
    for k in ("direct", "indirect"):
        a, b = getattr(both, k), getattr(spot, k) + getattr(point, k)
        assert np.abs(a - b).max() <= 1e-5 * max(float(b.max()), 1e-12), k


def test_moving_a_light_updates_and_a_new_light_rebuilds(gpu, tmp_path):
    from vsgl_wgpu.frame.renderer import Renderer, RenderSettings

    scene = _cornell_with(tmp_path, [SPOT])
    r = Renderer(gpu, scene, *SIZE, "vsgl", RenderSettings(rsm_size=64))
    graph = r.graph
    spot = scene.lights[0]
    moved = dataclasses.replace(spot, position=spot.position + np.array([0.05, 0.0, 0.0]))
    r.set_light(moved)
    r.frame()
    assert r.graph is graph  # same configuration: uniforms only
    fresh = Renderer(gpu, _cornell_with(tmp_path, [SPOT]), *SIZE, "vsgl",
                     RenderSettings(rsm_size=64))
    fresh.set_light(moved)
    fresh.frame()
    assert np.array_equal(r.images().total, fresh.images().total)
    point = _cornell_with(tmp_path, [POINT]).lights[0]
    r.set_lights([moved, point])
    r.frame()
    assert r.graph is not graph and len(r.views) == 7
    assert r.images().direct.mean() > fresh.images().direct.mean()
