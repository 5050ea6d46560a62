"""The WGSL spherical-Gaussian helpers (wgsl/common/sg.wgsl), run on the GPU through a tiny
kernel, against numerical quadrature in numpy."""

import numpy as np
import pytest

from vsgl_wgpu.core.kernel import run_wgsl

INCLUDES = ["common/brdf.wgsl", "common/sg.wgsl"]
rng = np.random.default_rng(7)


def unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def sphere_grid(axis, n_theta=1500, n_phi=600):
    """Directions and solid-angle weights of a (θ, φ) grid about `axis` (dense near it)."""
    axis = unit(axis)
    t = np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0.0, 0.0])
    t = unit(t)
    b = np.cross(axis, t)
    # θ = π u² puts half the nodes within π/4 of the axis, for sharp lobes
    u = (np.arange(n_theta) + 0.5) / n_theta
    theta = np.pi * u * u
    dtheta = 2 * np.pi * u / n_theta
    phi = (np.arange(n_phi) + 0.5) * 2 * np.pi / n_phi
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    w = np.sin(th) * dtheta[:, None] * (2 * np.pi / n_phi)
    d = (np.cos(th)[..., None] * axis + (np.sin(th) * np.cos(ph))[..., None] * t
         + (np.sin(th) * np.sin(ph))[..., None] * b)
    return d.reshape(-1, 3), w.ravel()


def sg(d, axis, lam, amp=1.0):
    return amp * np.exp(lam * (d @ unit(axis) - 1))


def vec4s(*cols):
    """Rows of vec4s from (N, ≤4) column blocks."""
    out = []
    for c in cols:
        c = np.atleast_2d(np.asarray(c, np.float32))
        block = np.zeros((c.shape[0], 4), np.float32)
        block[:, : c.shape[1]] = c
        out.append(block)
    return np.concatenate(out, 1)


@pytest.fixture(scope="module")
def device(gpu):
    return gpu.device


LAMBDAS = [1e-4, 0.01, 0.5, 2.2925, 10.0, 300.0, 1e4]


def test_unit_integral(device):
    lam = np.array(LAMBDAS)
    got = run_wgsl(device, INCLUDES, "out[0] = vec4<f32>(sg_unit_integral(a0.x));",
                   vec4s(lam[:, None]), 1)[:, 0]
    for l, g in zip(lam, got):
        d, w = sphere_grid([0, 0, 1.0])
        exact = np.sum(sg(d, [0, 0, 1.0], l) * w)
        assert abs(g / exact - 1) < 1e-4, (l, g, exact)


def test_eval_and_product(device):
    n = 64
    a1, a2, w = unit(rng.normal(size=(n, 3))), unit(rng.normal(size=(n, 3))), unit(rng.normal(size=(n, 3)))
    l1, l2 = rng.uniform(0.1, 50, n), rng.uniform(0.1, 50, n)
    body = """
  let g1 = SG(a0.xyz, a0.w, 1.5);
  let g2 = SG(a1.xyz, a1.w, 0.5);
  let p = sg_product(g1, g2);
  out[0] = vec4<f32>(sg_eval(g1, a2.xyz), sg_eval(p, a2.xyz), sg_eval(g1, a2.xyz) * sg_eval(g2, a2.xyz), 0.0);"""
    got = run_wgsl(device, INCLUDES, body, vec4s(np.c_[a1, l1], np.c_[a2, l2], w), 1)
    assert np.allclose(got[:, 0], sg(w, a1.T, 0) * 0 + 1.5 * np.exp(l1 * (np.sum(w * a1, 1) - 1)),
                       rtol=1e-4, atol=1e-30)
    assert np.allclose(got[:, 1], got[:, 2], rtol=2e-4, atol=1e-30)


def test_inner_product(device):
    n = 12
    a1, a2 = unit(rng.normal(size=(n, 3))), unit(rng.normal(size=(n, 3)))
    l1, l2 = rng.uniform(0.5, 80, n), rng.uniform(0.5, 80, n)
    body = "out[0] = vec4<f32>(sg_inner_product(SG(a0.xyz, a0.w, 1.0), SG(a1.xyz, a1.w, 1.0)));"
    got = run_wgsl(device, INCLUDES, body, vec4s(np.c_[a1, l1], np.c_[a2, l2]), 1)[:, 0]
    for i in range(n):
        axis = unit(l1[i] * a1[i] + l2[i] * a2[i])
        d, w = sphere_grid(axis)
        exact = np.sum(sg(d, a1[i], l1[i]) * sg(d, a2[i], l2[i]) * w)
        assert abs(got[i] - exact) <= 1e-4 * exact + 1e-12, (i, got[i], exact)


# ∫ SG · max(0, n·ω): the series below λ = 2 (< 0.4 % measured in numpy), Hill's fit above
# (< 1.6 %), as a fraction of the SG's integral: what the VSGL diffuse shading inherits.
@pytest.mark.parametrize("lam,tol", [(0.01, 0.002), (0.5, 0.002), (1.9, 0.006), (2.2925, 0.02),
                                     (10.0, 0.02), (50.0, 0.02), (1e3, 0.02)])
def test_clamped_cosine_fit(device, lam, tol):
    cos = np.linspace(-1, 1, 21)
    axis = np.c_[np.sqrt(1 - cos**2), np.zeros_like(cos), cos]
    body = "out[0] = vec4<f32>(sg_clamped_cosine(SG(a0.xyz, a0.w, 1.0), vec3<f32>(0.0, 0.0, 1.0)));"
    got = run_wgsl(device, INCLUDES, body, vec4s(np.c_[axis, np.full_like(cos, lam)]), 1)[:, 0]
    total = 2 * np.pi * (1 - np.exp(-2 * lam)) / lam
    for i, a in enumerate(axis):
        d, w = sphere_grid(a)
        exact = np.sum(sg(d, a, lam) * np.maximum(d[:, 2], 0) * w)
        assert abs(got[i] - exact) <= tol * total, (cos[i], got[i], exact, total)


def test_mean_cosine_and_its_inverse(device):
    lam = np.array([1e-3, 0.1, 1.0, 2.2925, 10.0, 30.0, 1e3])
    body = "out[0] = vec4<f32>(vmf_mean_cosine(a0.x), sharpness_from_mean_cosine(vmf_mean_cosine(a0.x)), 0.0, 0.0);"
    got = run_wgsl(device, INCLUDES, body, vec4s(lam[:, None]), 1)
    exact = 1 / np.tanh(lam) - 1 / lam
    assert np.allclose(got[:, 0], exact, rtol=2e-3, atol=1e-6)
    # Banerjee's estimate inverts A(λ) within 10 % (it is an approximation of the inverse)
    ok = lam >= 0.1
    assert np.all(np.abs(got[ok, 1] / lam[ok] - 1) < 0.1), got[:, 1] / lam
    # the guard at r̄ → 1: finite, capped
    g = run_wgsl(device, INCLUDES, "out[0] = vec4<f32>(sharpness_from_mean_cosine(a0.x));",
                 vec4s(np.array([[1.0], [1.5], [0.0], [-1.0]])), 1)[:, 0]
    assert np.all(np.isfinite(g)) and np.all(g > 0)


GLOSSY_BODY = """
  let n = vec3<f32>(0.0, 0.0, 1.0);
  let v = a0.xyz;
  let a2 = a0.w * a0.w;
  let n_dot_v = max(dot(n, v), 1e-4);
  let ndf = SG(reflect(-v, n), (2.0 / a2) / (4.0 * n_dot_v), 1.0 / (PI * a2));
  let prod = sg_product(SG(a1.xyz, a1.w, 1.0), ndf);
  let n_dot_l = dot(n, prod.axis);
  var f = 0.0;
  if (n_dot_l > 0.0) {
    f = sg_integral(prod) * ggx_g1(n_dot_l, a2) * ggx_g1(n_dot_v, a2) / (4.0 * n_dot_v);
  }
  out[0] = vec4<f32>(f);"""


def test_glossy_convolution_against_exact_ggx(device):
    """The VSGL glossy receiver (vsgl_shade.wgsl: the GGX NDF as an SG warped to the reflection
    direction, G1 at the product axis, F = 1) against ∫ SG_light · f_GGX · cos by quadrature.
    Measured: within 2-4 % for sharp lights (λ = 1000) at the mirror direction up to 45° from
    the normal; broad lights are overestimated by 10-40 % (up to 57 % at 70°), the SG warp's
    known excess (its lobe is wider than GGX's after shadowing). The bounds below are those
    measurements, so a change to the warp that makes it worse fails."""
    from analytic import ggx_brdf

    cases = []
    for alpha in (0.15, 0.4):
        for tv in (10, 45, 70):
            v = np.array([np.sin(np.radians(tv)), 0, np.cos(np.radians(tv))])
            for lam in (10.0, 100.0, 1000.0):
                for off in (0, 10):
                    t = np.radians(tv + off)
                    axis = np.array([-np.sin(t), 0, np.cos(t)])  # mirror direction, tilted
                    cases.append((alpha, tv, lam, off, v, axis))
    inp = vec4s(np.array([np.r_[c[4], c[0]] for c in cases]),
                np.array([np.r_[c[5], c[2]] for c in cases]))
    got = run_wgsl(device, INCLUDES, GLOSSY_BODY, inp, 1)[:, 0]
    for (alpha, tv, lam, off, v, axis), g in zip(cases, got):
        d, w = sphere_grid(axis, 1200, 480)
        f = ggx_brdf(np.array([0, 0, 1.0]), d, np.broadcast_to(v, d.shape), np.ones(3), alpha,
                     0.0)[:, 0]
        exact = np.sum(sg(d, axis, lam) * f * np.maximum(d[:, 2], 0) * w)
        ratio = g / exact
        assert 0.75 < ratio < 1.6, (alpha, tv, lam, off, ratio)
        if lam == 1000.0 and off == 0 and tv <= 45:
            assert abs(ratio - 1) < 0.04, (alpha, tv, ratio)
