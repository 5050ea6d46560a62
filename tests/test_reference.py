"""The GPU reference against closed forms and quadrature, its invariants, and the BVH.

Lights: spot, point and directional against closed forms on a plane, point against quadrature
over two facing squares, and several lights add.

Tolerances are derived from the renderer's own variance of the mean (z-scores), plus a small
relative term for the f32 arithmetic and the pixel-centre quadrature of the analytic side.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from agreement import agreement, assert_agree

from vsgl_wgpu.scene.loader import DirectionalLight, SpotLight, load_scene
from vsgl_wgpu.truth.bvh import MAX_DEPTH, build_bvh

Z = 4.0  # z-score bound of the aggregate checks (two-sided tail 6e-5 per check)
Z_PIXEL = 5.0  # per-pixel checks: ~2000 values each, two-sided tail 6e-7 per value


# --- numpy model of CONVENTIONS.md (double precision) ----------------------------------------


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def brdf(albedo, alpha, weight, n, l, v):
    """f(l, v) of CONVENTIONS.md (n faces v); arrays broadcast over leading axes, (..., 3)."""
    nl = np.sum(n * l, -1)
    nv = np.sum(n * v, -1)
    f = np.full(nl.shape, weight / math.pi)
    if weight < 1:
        a2 = alpha * alpha
        h = _unit(l + v)
        nh = np.sum(n * h, -1)
        d = a2 / (math.pi * (nh * nh * (a2 - 1) + 1) ** 2)

        def g1(c):
            c2 = np.maximum(c * c, 1e-300)
            return 2 / (1 + np.sqrt(1 + a2 * (1 - c2) / c2))

        spec = d * g1(nl) * g1(nv) / np.maximum(4 * nl * nv, 1e-300)
        f = f + (1 - weight) * spec
    ok = (nl > 0) & (nv > 0)
    return np.where(ok, f, 0.0)[..., None] * np.asarray(albedo)


def toward_light(light, x):
    """Unit directions from points x (..., 3) to a loaded light and the irradiance (..., 3) on a
    surface facing it, unshadowed (CONVENTIONS.md: I·falloff/d², I/d², E)."""
    if isinstance(light, DirectionalLight):
        return np.broadcast_to(-light.direction, x.shape), np.broadcast_to(light.irradiance, x.shape)
    to_l = light.position - x
    d2 = np.sum(to_l * to_l, -1, keepdims=True)
    l = to_l / np.sqrt(d2)
    e = light.intensity / d2
    if isinstance(light, SpotLight):
        e = e * light.falloff(np.sum(-l * light.axis, -1))[..., None]
    return l, e


def camera_points(scene, width, height, plane_z, sub=1):
    """Pixel-area samples (sub × sub midpoints per pixel) of the camera rays hitting z = plane_z:
    points (H, W, sub², 3) and view directions toward the eye."""
    r, u, f = scene.camera.basis()
    t = math.tan(math.radians(scene.camera.fov_y_deg) / 2)
    off = (np.arange(sub) + 0.5) / sub
    px = (np.arange(width)[:, None] + off[None, :]).reshape(-1)
    py = (np.arange(height)[:, None] + off[None, :]).reshape(-1)
    sx = (2 * px / width - 1)[None, :, None] * t * width / height
    sy = (1 - 2 * py / height)[:, None, None] * t
    d = f + sx * r + sy * u  # (H·sub, W·sub, 3)
    eye = scene.camera.eye
    s = (plane_z - eye[2]) / d[..., 2]
    p = eye + s[..., None] * d
    p = p.reshape(height, sub, width, sub, 3).transpose(0, 2, 1, 3, 4).reshape(height, width, sub * sub, 3)
    return p, _unit(eye - p)


def write_scene(tmp_path, name, doc):
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(doc))
    return load_scene(path)


def render(scene, w, h, spp, seed=0, spp_per_pass=8):
    from vsgl_wgpu.core.device import get_gpu
    from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

    settings = ReferenceSettings(spp=spp, seed=seed, spp_per_pass=spp_per_pass)
    return ReferenceRenderer(get_gpu(), scene, w, h, settings).render()


def quad(z, half, facing_up):
    c = [[-half, -half, z], [half, -half, z], [half, half, z], [-half, half, z]]
    return c if facing_up else c[::-1]


def material(spec):
    albedo, alpha, weight = spec
    out = {"albedo": albedo, "roughness": alpha}
    if alpha is not None:
        out["diffuse_weight"] = weight
    return out


# --- (a) two facing unit squares: one bounce against quadrature ------------------------------

GL_NODES = 64


def gauss_square(half, n=GL_NODES):
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = x * half, w * half
    pts = np.stack(np.meshgrid(x, x, indexing="ij"), -1).reshape(-1, 2)
    return pts, np.outer(w, w).reshape(-1)


def test_quadrature_reproduces_square_form_factor():
    """The quadrature used below gives the known form factor of two facing unit squares at
    distance 1 (0.19982, Howell's catalogue, C-11)."""
    p, w = gauss_square(0.5, 24)
    d = p[:, None, :] - p[None, :, :]
    r2 = np.sum(d * d, -1) + 1.0
    ff = np.sum(w[:, None] * w[None, :] / (math.pi * r2 * r2))  # cos θ₁ cos θ₂ = 1 / r²
    assert ff == pytest.approx(0.199825, abs=2e-6)


def spot_down(cutoff, beam):
    return {"type": "spot", "position": [0, 0, 0.5], "target": [0, 0, 0], "intensity": [2.0, 2.0, 2.0],
            "cutoff_deg": cutoff, "beam_width_deg": beam}


# receiver (albedo, α, diffuse weight), emitter (albedo, α, diffuse weight), light
WIDE, RAMP = spot_down(80, 70), spot_down(60, 40)  # emitter corners are 54.7° off the axis: inside / in the ramp
POINT = {"type": "point", "position": [0, 0, 0.5], "intensity": [2.0, 2.0, 2.0]}
SUN = {"type": "directional", "direction": [1.2, 0.3, -1.0], "irradiance": [2.0, 2.0, 2.0]}
SQUARE_CASES = {
    "lambert": ([0.8, 0.6, 0.4], None, 1.0, [0.7, 0.7, 0.7], None, 1.0, WIDE),
    "lambert_ramp": ([0.8, 0.6, 0.4], None, 1.0, [0.7, 0.7, 0.7], None, 1.0, RAMP),
    "glossy_receiver": ([0.8, 0.6, 0.4], 0.3, 0.25, [0.7, 0.7, 0.7], None, 1.0, WIDE),
    "glossy_reflector": ([0.8, 0.6, 0.4], None, 1.0, [0.9, 0.8, 0.7], 0.25, 0.0, RAMP),
    "point": ([0.8, 0.6, 0.4], None, 1.0, [0.7, 0.7, 0.7], None, 1.0, POINT),
    "sun": ([0.8, 0.6, 0.4], None, 1.0, [0.9, 0.8, 0.7], 0.25, 0.5, SUN),
}


@pytest.mark.parametrize("case", sorted(SQUARE_CASES))
def test_facing_squares_one_bounce(tmp_path, case):
    """Receiver square z = 1 seen from inside; emitter square z = 0 lit by a spot at z = 0.5
    (behind it the receiver is unlit) whose beam covers the emitter or whose linear ramp crosses
    it (which exercises the Newton inversion of the emission sampler), by a point light there
    (which lights the receiver too), or by the sun passing beside the receiver onto the whole
    emitter (light rays from the disc around the scene, most of which miss the emitter).
    L(x) = ∫_E f_x L_e cos θ_x cos θ_y / r² dA by 64²-node
    Gauss–Legendre at each pixel centre (pixels cover 1/80 of the square: the centre-vs-area
    difference is ~1e-5 relative)."""
    ra, rr, rw, ea, er, ew, light = SQUARE_CASES[case]
    doc = {
        "camera": {"eye": [0.0, 0.0, 0.2], "target": [0, 0, 1], "up": [0, 1, 0], "fov_y_deg": 2 * math.degrees(math.atan(0.1 / 0.8))},
        "light": light,
        "meshes": [
            {"name": "receiver", "quad": {"corners": quad(1.0, 0.5, False)}, **material((ra, rr, rw))},
            {"name": "emitter", "quad": {"corners": quad(0.0, 0.5, True)}, **material((ea, er, ew))},
        ],
    }
    scene = write_scene(tmp_path, case, doc)
    w = h = 16
    res = render(scene, w, h, spp=128)

    x, v = camera_points(scene, w, h, 1.0)
    x, v = x[:, :, 0], v[:, :, 0]  # (H, W, 3)
    q, qw = gauss_square(0.5)
    y = np.concatenate([q, np.zeros((len(q), 1))], 1)  # (Q, 3) on the emitter, normal +z
    l_y, e_y = toward_light(scene.light, y)
    e_y = e_y * l_y[:, 2:]  # irradiance on the emitter (n_y = +z)
    xy = y[None, None] - x[:, :, None]  # (H, W, Q, 3) x → y
    r2 = np.sum(xy * xy, -1)
    w_xy = xy / np.sqrt(r2)[..., None]
    n_y = np.array([0, 0, 1.0])
    n_x = np.array([0, 0, -1.0])
    f_y = brdf(ea, er if er else 0.0, ew, n_y, l_y[None, None], -w_xy)
    f_x = brdf(ra, rr if rr else 0.0, rw, n_x, w_xy, v[:, :, None])
    cos_x = w_xy[..., 2]
    cos_y = w_xy[..., 2]
    integrand = f_x * f_y * (e_y[None, None] * (cos_x * cos_y / r2)[..., None])
    expected = np.einsum("hwqc,q->hwc", integrand, qw)

    got, var = res.indirect.astype(np.float64), res.variance["indirect"].astype(np.float64)
    sigma = math.sqrt(var.sum()) / var.size
    diff = got.mean() - expected.mean()
    print(f"{case}: got {got.mean():.6g} expected {expected.mean():.6g} sigma {sigma:.3g} "
          f"z {diff / sigma:.2f} mean z² {np.mean(((got - expected) ** 2) / var):.2f}")
    assert abs(diff) < Z * sigma + 1e-3 * expected.mean(), (case, got.mean(), expected.mean(), sigma)
    # per pixel: mean z² ≈ 1 when the variance estimate is honest (0.9–1.4 observed; glossy
    # paths are heavy-tailed, so 128 spp under-estimate their variance somewhat)
    z = (got - expected) / np.sqrt(var)
    assert np.mean(z * z) < 2.0, np.mean(z * z)
    # no direct light on the receiver but from the point light; novis = indirect without occluders
    assert np.all(res.direct == 0) == (light is not POINT)
    np.testing.assert_allclose(res.indirect_novis, res.indirect, rtol=1e-5, atol=1e-7)


# --- (b) direct light on a plane -------------------------------------------------------------


PLANE_LIGHTS = {
    "spot": {"type": "spot", "position": [0.1, 0.0, 1.0], "target": [0.1, 0.0, 0.0], "intensity": [3.0, 2.0, 1.0],
             "cutoff_deg": 40, "beam_width_deg": 20},
    "point": {"type": "point", "position": [0.1, 0.0, 1.0], "intensity": [3.0, 2.0, 1.0]},
    "sun": {"type": "directional", "direction": [0.3, 0.2, -1.0], "irradiance": [3.0, 2.0, 1.0]},
}


@pytest.mark.parametrize("light", list(PLANE_LIGHTS))
@pytest.mark.parametrize("mat", [([0.7, 0.5, 0.3], None, 1.0), ([0.9, 0.9, 0.6], 0.35, 0.3)])
def test_direct_on_plane(tmp_path, mat, light):
    """L = f(l, v) e cos θ_l with e = I falloff(θ) / d², I / d² or E (spot, point, sun),
    averaged over each pixel (8 × 8 midpoints); the spot's beam edge and cutoff (linear ramp)
    are inside the view."""
    light = PLANE_LIGHTS[light]
    doc = {
        "camera": {"eye": [0.0, -1.2, 2.2], "target": [0, 0, 0], "up": [0, 0, 1], "fov_y_deg": 45},
        "lights": [light],
        "meshes": [{"name": "plane", "quad": {"corners": quad(0.0, 3.0, True)}, **material(mat)}],
    }
    scene = write_scene(tmp_path, "plane", doc)
    w, h = 32, 24
    res = render(scene, w, h, spp=32)
    x, v = camera_points(scene, w, h, 0.0, sub=8)
    l, e = toward_light(scene.light, x)
    n = np.array([0, 0, 1.0])
    f = brdf(mat[0], mat[1] or 0.0, mat[2], n, l, v)
    radiance = f * e * l[..., 2:]
    expected = radiance.mean(2)
    got, var = res.direct.astype(np.float64), res.variance["direct"].astype(np.float64)
    # Direct light's only noise is the jitter over the pixel, whose spread the 64 midpoints
    # give; where few of 32 samples land on a lit sliver the reported variance is too low.
    sd = np.maximum(np.sqrt(var), radiance.std(2) / math.sqrt(res.spp))
    assert np.all(np.abs(got - expected) <= Z_PIXEL * sd + 2e-3 * expected + 1e-7)
    sigma = math.sqrt(var.sum()) / var.size
    assert abs(got.mean() - expected.mean()) < Z * sigma + 1e-3 * expected.mean()
    assert np.all(res.indirect == 0)  # a single plane cannot light itself


# --- (c) indirect_novis ≥ indirect, > behind an occluder -------------------------------------


def test_novis_exceeds_indirect_behind_wall(tmp_path):
    """A lit wall (x = 0) lights the floor; a low wall at x = 0.6 hides the wall's lower part
    from the floor behind it. Per sample novis ≥ indirect term by term, so it holds exactly."""
    doc = {
        "camera": {"eye": [1.6, 1.0, 1.6], "target": [0.6, 0.0, 0.0], "up": [0, 1, 0], "fov_y_deg": 50},
        "light": {"type": "spot", "position": [1.5, 1.2, 0.0], "target": [0.0, 0.6, 0.0], "intensity": [4, 4, 4],
                  "cutoff_deg": 40, "beam_width_deg": 30},
        "meshes": [
            {"name": "floor", "quad": {"corners": [[0, 0, -1], [0, 0, 1], [2, 0, 1], [2, 0, -1]]}, "albedo": [0.7, 0.7, 0.7], "roughness": None},
            {"name": "lit_wall", "quad": {"corners": [[0, 0, -1], [0, 1.5, -1], [0, 1.5, 1], [0, 0, 1]]}, "albedo": [0.8, 0.3, 0.3], "roughness": None},
            {"name": "low_wall", "quad": {"corners": [[0.6, 0, -1], [0.6, 0.35, -1], [0.6, 0.35, 1], [0.6, 0, 1]]}, "albedo": [0.5, 0.5, 0.5], "roughness": None},
        ],
    }
    scene = write_scene(tmp_path, "wall", doc)
    res = render(scene, 24, 24, spp=64)
    novis, ind = res.indirect_novis, res.indirect
    assert np.all(novis >= ind - 1e-6 * np.abs(ind))
    diff = (novis - ind).astype(np.float64)
    sigma = math.sqrt((res.variance["indirect_novis"] + res.variance["indirect"]).sum()) / diff.size
    assert diff.mean() > 2 * Z * sigma  # (σ ignores the positive correlation: conservative)
    assert diff.mean() > 0.05 * ind.mean()


# --- (d) lights add ------------------------------------------------------------------------


def test_two_lights_are_the_sum_of_each_alone():
    """The spot and the point light of two_lights.json together against each alone, independent
    seeds: direct, indirect and indirect_novis agree within noise. The light strategy then picks
    one light per sample by power, whose probability must cancel in the estimate."""
    from dataclasses import replace

    scene = load_scene("scenes/two_lights.json")
    w = h = 24
    both = render(scene, w, h, spp=64, seed=1)
    alone = [render(replace(scene, lights=[light]), w, h, spp=64, seed=2 + i)
             for i, light in enumerate(scene.lights)]
    for part in ("direct", "indirect", "indirect_novis"):
        st = agreement(getattr(both, part), both.variance[part],
                       sum(getattr(a, part) for a in alone), sum(a.variance[part] for a in alone))
        print(part, st)
        assert_agree(f"{part}: both lights vs the sum of each alone", st)


def test_pack_lights_layout():
    """`array<Light>` of common/light.wgsl: 80-byte stride, fields by name, kinds from the WGSL."""
    from vsgl_wgpu.scene.lights import LIGHT_LAYOUT, pack_lights

    scene = load_scene("scenes/two_lights.json")
    sun = DirectionalLight(direction=np.array([0.0, -1.0, 0.0]), irradiance=np.array([1.0, 2.0, 3.0]))
    raw = pack_lights([*scene.lights, sun])
    assert LIGHT_LAYOUT.size == 80 and raw.size == 3 * 80
    f = raw.view(np.float32).reshape(3, 20)
    kinds = raw.view(np.uint32).reshape(3, 20)[:, 16]
    assert kinds.tolist() == [0, 1, 2]  # LIGHT_SPOT, LIGHT_POINT, LIGHT_DIRECTIONAL
    spot = scene.lights[0]
    np.testing.assert_allclose(f[0, 0:3], spot.position, rtol=1e-7)
    np.testing.assert_allclose(f[0, 4:7], spot.axis, rtol=1e-6)
    np.testing.assert_allclose(f[0, 12:15], [math.radians(50), math.radians(35), math.cos(math.radians(50))],
                               rtol=1e-6)
    np.testing.assert_allclose(f[1, 8:11], scene.lights[1].intensity, rtol=1e-7)
    np.testing.assert_allclose(f[2, 4:11], [0, -1, 0, 0, 1, 2, 3])


# --- (e) determinism, stopping -------------------------------------------------------------


def test_same_seed_bit_identical():
    scene = load_scene("scenes/cornell_box.json")
    a = render(scene, 16, 16, spp=8, seed=3, spp_per_pass=4)
    b = render(scene, 16, 16, spp=8, seed=3, spp_per_pass=4)
    c = render(scene, 16, 16, spp=8, seed=4, spp_per_pass=4)
    for name in ("direct", "indirect", "indirect_novis", "total"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
        assert np.array_equal(a.variance[name], b.variance[name]), name
    assert a.rays == b.rays
    assert not np.array_equal(a.indirect, c.indirect)
    np.testing.assert_allclose(a.total, a.direct + a.indirect, rtol=1e-5, atol=1e-7)


def test_stops_at_target_error_or_time_and_reports_progress():
    from vsgl_wgpu.core.device import get_gpu
    from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

    scene = load_scene("scenes/cornell_box.json")
    calls = []
    settings = ReferenceSettings(spp=400, target_rel_error=0.05, spp_per_pass=4)
    res = ReferenceRenderer(get_gpu(), scene, 16, 16, settings).render(lambda *a: calls.append(a))
    assert res.spp < 400 and res.rel_error <= 0.05
    assert [c[1] for c in calls] == list(range(4, res.spp + 1, 4))
    assert calls[-1][2] == pytest.approx(res.rel_error, rel=1e-5)
    assert res.rays > 16 * 16 * res.spp

    timed = ReferenceSettings(spp=None, time_limit_s=1e-3, spp_per_pass=2)
    res = ReferenceRenderer(get_gpu(), scene, 16, 16, timed).render()
    assert res.passes == 1 and res.spp == 2  # at least one pass, then the limit
    with pytest.raises(ValueError):
        ReferenceSettings(spp=None)


# --- (f) BVH ---------------------------------------------------------------------------------


def _check_bvh(tris):
    bvh = build_bvh(tris)
    nodes = bvh.nodes
    assert bvh.depth <= MAX_DEPTH
    seen = np.zeros(len(tris), int)
    stack = [0]
    while stack:
        i = stack.pop()
        node = nodes[i]
        if node["count"] > 0:
            ids = bvh.order[node["a"] : node["a"] + node["count"]]
            seen[ids] += 1
            pts = tris[ids].reshape(-1, 3)
            assert np.all(pts >= node["lo"]) and np.all(pts <= node["hi"])
            continue
        for c in (node["a"], node["a"] + 1):
            assert i < c < len(nodes)
            assert np.all(nodes[c]["lo"] >= node["lo"]) and np.all(nodes[c]["hi"] <= node["hi"])
            stack.append(c)
    assert np.all(seen == 1)  # every triangle in exactly one leaf
    arr = bvh.triangle_array(tris, np.arange(len(tris), dtype=np.uint32))
    np.testing.assert_array_equal(arr["v0"], tris[bvh.order, 0])
    np.testing.assert_allclose(arr["v0"] + arr["e1"], tris[bvh.order, 1], atol=1e-6)
    np.testing.assert_allclose(arr["v0"] + arr["e2"], tris[bvh.order, 2], atol=1e-6)
    assert np.array_equal(arr["material"], bvh.order)


def test_bvh_random_triangles():
    rng = np.random.default_rng(1)
    centres = rng.uniform(-5, 5, (3000, 1, 3))
    _check_bvh((centres + rng.normal(0, 0.2, (3000, 3, 3))).astype(np.float32))


def test_bvh_degenerate_layouts():
    # identical centroids (stacked copies) and a single triangle
    tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], np.float32)
    _check_bvh(np.repeat(tri, 200, 0))
    _check_bvh(tri)
    _check_bvh(load_scene("scenes/cornell_box.json").triangles)
