"""Robustness under extreme scenes (issue #16): the image must not depend on the length unit or
on the light's scale, and a spot touching a surface must still light it right."""

import json
import shutil

import numpy as np
import pytest
from conftest import SCENES, render_method

from vsgl_wgpu.scene.loader import load_scene

CORNELL = json.loads((SCENES / "cornell_box.json").read_text())


def scaled_cornell(tmp_path, length: float, intensity: float):
    """The Cornell box with every length ×`length` and the spot's intensity ×`intensity`: its
    radiance is the original's × intensity / length²."""
    if not (tmp_path / "cornell").exists():
        shutil.copytree(SCENES / "cornell", tmp_path / "cornell")
    doc = json.loads(json.dumps(CORNELL))
    for key in ("eye", "target"):
        doc["camera"][key] = [length * x for x in doc["camera"][key]]
    for key in ("position", "target"):
        doc["light"][key] = [length * x for x in doc["light"][key]]
    doc["light"]["intensity"] = [intensity * x for x in doc["light"]["intensity"]]
    k = length
    for mesh in doc["meshes"]:
        mesh["transform"] = [[k, 0, 0, 0], [0, k, 0, 0], [0, 0, k, 0], [0, 0, 0, 1]]
    path = tmp_path / f"cornell_{length:g}_{intensity:g}.json"
    path.write_text(json.dumps(doc))
    return load_scene(path)


@pytest.mark.parametrize("method", ["rsm", "vsgl", "ism"])
def test_indirect_light_does_not_depend_on_unit_or_intensity(gpu, tmp_path, method):
    """The RSM's flux used to be stored in W/sr straight in float16: millimetres (intensity
    ×1e6) saturated it (indirect 0.19× the metres'), I = 1e-7 underflowed (0.22×)."""
    base = render_method(gpu, scaled_cornell(tmp_path, 1, 1), method, (32, 24), 64)[1]
    assert base.indirect.mean() > 0
    for length, intensity in [(1000, 1e6), (1, 1e-6), (1, 1e-7), (1, 1e6), (1e-3, 1e-6)]:
        img = render_method(gpu, scaled_cornell(tmp_path, length, intensity), method,
                            (32, 24), 64)[1]
        scale = intensity / length**2
        for name in ("direct", "indirect"):
            got, want = getattr(img, name) / scale, getattr(base, name)
            assert np.isfinite(got).all()
            assert got.mean() == pytest.approx(want.mean(), rel=2e-3), (name, length, intensity)
            assert np.allclose(got, want, rtol=1e-2, atol=1e-3 * want.max()), (name, length,
                                                                                intensity)


@pytest.mark.parametrize("method,kw", [("rsm", {"pattern": "fixed"}), ("rsm", {}),
                                       ("vsgl", {}), ("ism", {})])
def test_spot_on_a_walls_plane_gives_finite_images(gpu, method, kw):
    """The green wall's plane (x = 0) through the spot: its edge-on fragments at the light had
    a direction to the light of normalize(0), NaN flux in the RSM, and 264 NaN pixels in the
    fixed-pattern gather (756 rotated), exit 0."""
    from dataclasses import replace

    scene = load_scene(SCENES / "cornell_box.json")
    scene.light = replace(scene.light, position=np.array([0.0, 0.5, 0.1]),
                          target=np.array([0.2, 0.0, 0.4]))
    r, img = render_method(gpu, scene, method, (64, 64), 512, **kw)
    assert np.isfinite(r.graph.read_texture("rsm.flux")).all()
    for name in ("direct", "indirect", "total"):
        a = getattr(img, name)
        assert np.isfinite(a).all() and (a >= 0).all(), name
    assert img.indirect.mean() > 0


def test_an_rsm_too_large_for_the_device_is_refused_with_the_fix(gpu):
    """RSM 2048² with `level` placement needs a 512 MiB cluster pyramid: past WebGPU's default
    128 MiB storage binding, it failed inside wgpu naming no flag (core/graph.py buffer)."""
    from vsgl_wgpu.core.errors import UserError
    from vsgl_wgpu.frame.renderer import Renderer, RenderSettings
    from vsgl_wgpu.methods.vsgl.settings import VsglSettings

    scene = load_scene(SCENES / "cornell_box.json")
    settings = RenderSettings(rsm_size=2048, vsgl=VsglSettings(placement="level"))
    with pytest.raises(UserError, match=r"buffer rsm\.clusters: 512 MiB.*--rsm-size"):
        Renderer(gpu, scene, 8, 8, "vsgl", settings)


def test_renderer_api_validates_lights_and_camera(gpu):
    """`set_light(s)` and `set_camera` took anything: a NaN intensity, a spot aimed at itself,
    a camera of 0° all rendered (NaN or black) without a word."""
    from dataclasses import replace

    from vsgl_wgpu.core.errors import SceneError
    from vsgl_wgpu.frame.renderer import Renderer, RenderSettings

    scene = load_scene(SCENES / "cornell_box.json")
    r = Renderer(gpu, scene, 16, 16, "direct", RenderSettings(rsm_size=16))
    spot, cam = scene.light, scene.camera
    bad = [
        (lambda: r.set_light(replace(spot, intensity=np.array([np.nan, 1, 1]))),
         "set_lights: lights[0].intensity: must be finite"),
        (lambda: r.set_light(replace(spot, target=spot.position)),
         "lights[0].target: equals lights[0].position"),
        (lambda: r.set_light(replace(spot, cutoff_deg=20.0)), "lights[0].cutoff_deg"),
        (lambda: r.set_lights([]), "set_lights: lights: must be a non-empty list"),
        (lambda: r.set_lights([spot, "sun"]), "lights[1]: must be a SpotLight"),
        (lambda: r.set_camera(replace(cam, fov_y_deg=0.0)), "set_camera: camera.fov_y_deg"),
        (lambda: r.set_camera(replace(cam, eye=np.array([1e9, 0, 0]))), "camera.eye"),
        (lambda: r.set_camera((0, 0, 1)), "set_camera: camera: must be a Camera"),
    ]
    for call, needle in bad:
        with pytest.raises(SceneError) as exc:
            call()
        assert needle in str(exc.value) and "\n" not in str(exc.value), str(exc.value)
    assert r.scene.light is spot and r.scene.camera is cam  # a refused value changes nothing
    r.set_light(replace(spot, position=[0.278, 0.5, 0.1]))  # lists are fine, stored as arrays
    assert isinstance(r.scene.light.position, np.ndarray)
    r.frame()
    assert np.isfinite(r.images().total).all()


def test_renderers_move_their_own_lights_and_camera(gpu):
    """Two renderers of one scene: moving one's light and camera moves neither the scene's nor
    the other's (both shared the caller's Scene: a tool that stepped one method's light rendered
    every method after it with the moved light)."""
    from dataclasses import replace

    from vsgl_wgpu.frame.renderer import Renderer, RenderSettings

    scene = load_scene(SCENES / "cornell_box.json")
    spot, cam = scene.light, scene.camera
    a, b = (Renderer(gpu, scene, 16, 16, "direct", RenderSettings(rsm_size=16)) for _ in "ab")
    b.frame()
    before = b.images().total
    a.set_light(replace(spot, position=spot.position + np.float32(0.05)))
    a.set_camera(replace(cam, fov_y_deg=30.0))
    assert scene.light is spot and scene.camera is cam
    assert b.scene.light is spot and b.scene.camera is cam
    b.frame()
    assert np.array_equal(b.images().total, before)


@pytest.mark.parametrize("kind", ["spot", "point"])
def test_direct_flux_of_a_light_near_a_surface(gpu, write_scene, kind):
    """A light d above a plane sends it a flux that does not depend on d (a spot aimed at it: its
    whole cone, Φ = 2πI[1 + (sin β − sin γ)/(γ − β)]; a point light: I·Ω of the seen square),
    but as d shrinks below a pixel's footprint (0.19 here) its irradiance peak narrows to a
    point that pixel centres miss or hit: summed over the image, point-sampled shading gave
    0/0/0/2.28/1.00 of the spot's flux at d = 0.1 mm/1 mm/1 cm/10 cm/1 m (point light:
    0.005/0.053/0.51/1.057/1.000). Footprint-integrated: 0.992/0.979/0.972/0.984/1.000 (spot;
    its profile is sampled per patch), the point light's within 0.2 %."""
    from conftest import plane_scene

    from vsgl_wgpu.scene.loader import load_scene as load

    W, half_view = 32, 3.0  # camera 3 above the plane, 90°: it sees [-3, 3]², pixels 0.1875 wide
    camera = {"eye": [0.0, half_view, 0.0], "target": [0.0, 0.0, 0.0], "up": [0, 0, -1],
              "fov_y_deg": 90}
    got = []
    for d in (1e-4, 1e-3, 1e-2, 1e-1, 1.0):
        x, z = 0.05, 0.07  # off the pixels' centres and corners
        if kind == "spot":
            light = {"type": "spot", "position": [x, d, z], "target": [x, 0.0, z],
                     "intensity": [1.0, 1.0, 1.0], "cutoff_deg": 40, "beam_width_deg": 25}
            b, g = np.radians(25), np.radians(40)
            want = 2 * np.pi * (1 + (np.sin(b) - np.sin(g)) / (g - b))
        else:
            light = {"type": "point", "position": [x, d, z], "intensity": [1.0, 1.0, 1.0]}
            # I·Ω of the seen square [-3, 3]² (four rectangles with a corner under the light)
            want = sum(np.arctan(a * c / (d * np.sqrt(a * a + c * c + d * d)))
                       for a in (half_view - x, half_view + x) for c in (half_view - z, half_view + z))
        doc = plane_scene(size=8.0, albedo=(0.5, 0.5, 0.5), camera=camera)
        doc.pop("light")
        doc["lights"] = [light]
        img = render_method(gpu, load(write_scene(doc)), "direct", (W, W), 64)[1]
        pixel_area = (2 * half_view / W) ** 2
        flux = float(img.direct[..., 0].astype(np.float64).sum()) * np.pi / 0.5 * pixel_area
        got.append(flux / want)
    assert np.allclose(got, 1.0, atol=0.03 if kind == "spot" else 0.002), got
