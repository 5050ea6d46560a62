"""Direct light against closed forms: a plane under the spot (beam, falloff ring, cutoff), a GGX
plane, and the shadow edge of a square occluder."""

import numpy as np
import pytest
from analytic import direct_radiance
from conftest import plane_scene

from vsgl_wgpu.frame.renderer import Renderer, RenderSettings
from vsgl_wgpu.scene.loader import load_scene

# float32 shading against float64: what remains is acos() rounding near the beam's kink and the
# G-buffer's float16 normals (relative 5e-4).
REL_TOL = 2e-3


def render(gpu, path, size=(96, 80), **settings):
    scene = load_scene(path)
    r = Renderer(gpu, scene, *size, "direct", RenderSettings(**settings))
    r.frame()
    pos = r.graph.read_texture("gbuffer.position")
    n = r.graph.read_texture("gbuffer.normal")[..., :3].astype(np.float64)
    return scene, r.images(), pos, n


def angle_to_axis(x, light):
    p = np.asarray(light["position"], float)
    axis = np.asarray(light["target"], float) - p
    axis /= np.linalg.norm(axis)
    w = x - p
    w /= np.linalg.norm(w, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(w @ axis, -1, 1)))


@pytest.mark.parametrize("material", [
    {"albedo": (0.5, 0.25, 1.0)},
    {"albedo": (0.75, 0.5, 0.25), "roughness": 0.3, "diffuse_weight": 0.25},
])
def test_plane_under_spot_matches_closed_form(gpu, write_scene, material):
    doc = plane_scene(**material)
    scene, img, pos, n = render(gpu, write_scene(doc))
    covered = pos[..., 3] > 0
    assert covered.mean() > 0.9
    x = pos[..., :3].astype(np.float64)
    m = scene.materials[0]
    expected = direct_radiance(x, n / np.linalg.norm(n, axis=-1, keepdims=True),
                               scene.camera.eye, doc["light"], m.albedo.astype(np.float64),
                               m.roughness or 0.0, m.diffuse_weight)
    got = img.direct.astype(np.float64)
    theta = angle_to_axis(x, doc["light"])
    beam, ring, outside = theta < 24.5, (theta > 25.5) & (theta < 39.5), theta > 40.5
    # the image really contains all three zones of the profile
    for zone in (beam, ring, outside):
        assert (zone & covered).sum() > 100
    scale = expected.max()
    err = np.abs(got - expected)[covered]
    assert err.max() <= REL_TOL * scale, err.max() / scale
    assert np.all(got[outside & covered] == 0.0)
    # inside the ring the falloff is linear in the angle: radiance / (f·cos/d²) ∝ (γ−θ)/(γ−β)
    assert np.all(got[ring & covered][:, 1] < got[beam & covered][:, 1].max())


def test_shadow_edge_of_square_occluder(gpu, write_scene):
    h, s = 0.5, 0.2  # occluder at height h, half-size s; light at height 1 → shadow half-size 2s
    occluder = {"name": "occluder", "albedo": [0.5, 0.5, 0.5], "roughness": None,
                "quad": {"corners": [[-s, h, -s], [s, h, -s], [s, h, s], [-s, h, s]]}}
    cam = {"eye": [0.0, 3.0, 0.01], "target": [0, 0, 0], "up": [0, 0, -1], "fov_y_deg": 40}
    doc = plane_scene(extra_meshes=[occluder], camera=cam)
    rsm_size = 512
    scene, img, pos, n = render(gpu, write_scene(doc), size=(128, 128), rsm_size=rsm_size)
    x = pos[..., :3].astype(np.float64)
    on_plane = (pos[..., 3] > 0) & (np.abs(x[..., 1]) < 1e-4)
    lit = direct_radiance(x, np.array([0, 1.0, 0]), scene.camera.eye, doc["light"],
                          scene.materials[0].albedo.astype(np.float64))
    # exact shadow: the ray from x to the light (0, 1, 0) crosses y = h at x·(1 − h)
    half = s / (1 - h)  # shadow half-size on the plane
    dist_to_edge = np.maximum(np.abs(x[..., 0]), np.abs(x[..., 2])) - half
    texel = 2 * np.tan(np.radians(40)) / rsm_size * 1.0  # RSM texel footprint at the plane
    umbra = on_plane & (dist_to_edge < -3 * texel)
    lit_zone = on_plane & (dist_to_edge > 3 * texel)
    assert umbra.sum() > 200 and lit_zone.sum() > 200
    assert np.all(img.direct[umbra] == 0.0)
    err = np.abs(img.direct[lit_zone] - lit[lit_zone]).max()
    assert err <= REL_TOL * lit.max()
    penumbra = on_plane & ~umbra & ~lit_zone
    frac = img.direct[penumbra][:, 1] / lit[penumbra][:, 1]
    assert np.all((frac >= -1e-6) & (frac <= 1 + REL_TOL))
    # the shadow's area matches the closed form (edges anti-aliased by PCF, not shifted by bias)
    shadowed = (img.direct[on_plane][:, 1] < 0.5 * lit[on_plane][:, 1]).sum()
    inside = (dist_to_edge[on_plane] < 0).sum()
    assert abs(shadowed - inside) <= 0.03 * inside


def test_renders_are_bit_identical(gpu):
    from conftest import SCENES

    a = render(gpu, SCENES / "cornell_box.json", size=(64, 64))[1]
    b = render(gpu, SCENES / "cornell_box.json", size=(64, 64))[1]
    assert np.array_equal(a.total, b.total) and np.array_equal(a.display, b.display)
    assert a.total.max() > 0
