"""RSM energy: the texels' flux sums to the power the spot sends onto the surfaces it hits,
computed independently (closed form for the whole cone, quadrature for a partial hit)."""

import numpy as np
import pytest
from analytic import spot_falloff
from conftest import plane_scene

from vsgl_wgpu.frame.renderer import Renderer, RenderSettings
from vsgl_wgpu.scene.loader import load_scene


def rsm_flux(gpu, path, rsm_size):
    scene = load_scene(path)
    r = Renderer(gpu, scene, 16, 16, "rsm", RenderSettings(rsm_size=rsm_size))
    r.frame()
    flux = r.graph.read_texture("rsm.flux")[..., :3].astype(np.float64)
    return scene, r, flux * r.views[0].texel_flux(rsm_size)


def total_flux(gpu, path, rsm_size):
    """Σ over every view of every light of the RSM texels' reflected flux [W]."""
    scene = load_scene(path)
    r = Renderer(gpu, scene, 16, 16, "rsm", RenderSettings(rsm_size=rsm_size))
    r.frame()
    return sum(r.graph.read_texture(rsm.flux)[..., :3].astype(np.float64).sum((0, 1))
               * view.texel_flux(rsm_size) for rsm, view in zip(r.rsms, r.views))


def quad_power(light, y, x0, x1, z0, z1, n=2000):
    """∫ I·falloff·cos/d² dA over the rectangle [x0,x1]×[z0,z1] at height y (midpoint rule)."""
    p = np.asarray(light["position"], float)
    axis = np.asarray(light["target"], float) - p
    axis /= np.linalg.norm(axis)
    xs = x0 + (np.arange(n) + 0.5) * (x1 - x0) / n
    zs = z0 + (np.arange(n) + 0.5) * (z1 - z0) / n
    X, Z = np.meshgrid(xs, zs)
    w = np.stack([X - p[0], np.full_like(X, y - p[1]), Z - p[2]], -1)
    d2 = np.sum(w * w, -1)
    w /= np.sqrt(d2)[..., None]
    cos_n = np.abs(w[..., 1])
    fall = spot_falloff(w @ axis, light["cutoff_deg"], light["beam_width_deg"])
    return np.sum(fall * cos_n / d2) * (x1 - x0) * (z1 - z0) / n**2


@pytest.mark.parametrize("rsm_size", [128, 512])
def test_rsm_flux_sums_to_cone_power(gpu, write_scene, rsm_size):
    doc = plane_scene(size=8.0, albedo=(1.0, 0.5, 0.25))  # the plane catches the whole cone
    scene, _, flux = rsm_flux(gpu, write_scene(doc), rsm_size)
    expected = scene.light.power() * np.array([1.0, 0.5, 0.25])
    total = flux.reshape(-1, 3).sum(0)
    # measured −4.7e-4 at 128² and at 512²: the midpoint rule over texels is < 2e-5 (numpy);
    # the rest is the float16 flux target, which lavapipe fills rounding toward zero (−2⁻¹¹/2)
    assert np.allclose(total, expected, rtol=2e-3), total / expected


def test_rsm_flux_of_partially_lit_quad(gpu, write_scene):
    light = {"type": "spot", "position": [0.3, 1.0, -0.2], "target": [0.0, 0.0, 0.1],
             "intensity": [2.0, 2.0, 2.0], "cutoff_deg": 35, "beam_width_deg": 20}
    doc = plane_scene(size=1.0, albedo=(1, 1, 1), light=light)  # the cone spills past the quad
    scene, r, flux = rsm_flux(gpu, write_scene(doc), 512)
    expected = 2.0 * quad_power(light, 0.0, -0.5, 0.5, -0.5, 0.5)
    cone = scene.light.power()[0]
    assert expected < 0.9 * cone  # really a partial hit
    total = flux[..., 0].sum()
    # texels straddling the quad's edges are all-or-nothing (error ∝ edge / R): measured −3.4e-4
    assert abs(total / expected - 1) < 3e-3, total / expected
    # position and normal: covered texels lie on the plane and face the light
    pos = r.graph.read_texture("rsm.position")
    nrm = r.graph.read_texture("rsm.normal")
    covered = pos[..., 3] > 0
    assert np.abs(pos[covered][:, 1]).max() < 1e-5
    assert np.allclose(nrm[covered][:, :3], [0, 1, 0], atol=1e-3)


def test_point_light_cube_faces_hold_its_whole_power(gpu, write_scene):
    """A point light inside a closed box of albedo a: its six faces' texels reflect a·4πI, each
    direction counted once (the faces partition the sphere)."""
    box = {"box": {"min": [-1.0, -0.7, -0.9], "max": [1.2, 1.0, 1.1]}, "albedo": [0.5, 0.5, 0.5],
           "roughness": None}
    doc = {"camera": {"eye": [0, 0, 0.5], "target": [0, 0, 0], "up": [0, 1, 0], "fov_y_deg": 60},
           "lights": [{"type": "point", "position": [0.2, 0.1, -0.1],
                       "intensity": [1.0, 2.0, 0.5]}],
           "meshes": [box]}
    flux = total_flux(gpu, write_scene(doc), 128)
    np.testing.assert_allclose(flux, 0.5 * 4 * np.pi * np.array([1.0, 2.0, 0.5]), rtol=1e-3)


def test_directional_light_texels_carry_irradiance_times_area(gpu, write_scene):
    """The sun on a plane: the orthographic map's texels reflect a·E·cosθ·A_plane."""
    d = np.array([0.3, -1.0, 0.45])
    doc = plane_scene(size=4.0)
    doc.pop("light")
    doc["lights"] = [{"type": "directional", "direction": d.tolist(),
                      "irradiance": [2.0, 1.0, 0.5]}]
    flux = total_flux(gpu, write_scene(doc), 256)
    cos = -d[1] / np.linalg.norm(d)
    np.testing.assert_allclose(flux, 0.5 * np.array([2.0, 1.0, 0.5]) * cos * 16.0, rtol=2e-3)
