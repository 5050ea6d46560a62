"""Closed-form light transport of CONVENTIONS.md in numpy (float64), for the tests."""

import numpy as np


def spot_falloff(cos_theta, cutoff_deg, beam_deg):
    theta = np.degrees(np.arccos(np.clip(cos_theta, -1, 1)))
    return np.clip((cutoff_deg - theta) / (cutoff_deg - beam_deg), 0, 1)


def ggx_brdf(n, l, v, albedo, alpha, diffuse_weight):
    """f(l, v) of CONVENTIONS.md (per-pixel arrays of unit vectors, shape (..., 3))."""
    nl = np.sum(n * l, -1)
    nv = np.sum(n * v, -1)
    h = l + v
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    nh = np.sum(n * h, -1)
    a2 = alpha * alpha
    d = a2 / (np.pi * (nh * nh * (a2 - 1) + 1) ** 2)

    def g1(c):
        return 2 / (1 + np.sqrt(1 + a2 * (1 - c * c) / (c * c)))

    spec = d * g1(nl) * g1(nv) / (4 * nl * nv)
    f = diffuse_weight / np.pi + (1 - diffuse_weight) * spec
    f = np.where((nl > 0) & (nv > 0), f, 0.0)
    return f[..., None] * np.asarray(albedo)


def direct_radiance(x, n, eye, light, albedo, alpha=0.0, diffuse_weight=1.0):
    """L = f · I·falloff·cos/d² at points x (…, 3) with normals n, unshadowed."""
    pos = np.asarray(light["position"], float)
    axis = np.asarray(light["target"], float) - pos
    axis /= np.linalg.norm(axis)
    to_l = pos - x
    d2 = np.sum(to_l**2, -1)
    l = to_l / np.sqrt(d2)[..., None]
    v = eye - x
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    cos_t = np.sum(-l * axis, -1)
    fall = spot_falloff(cos_t, light["cutoff_deg"], light["beam_width_deg"])
    cos_l = np.maximum(np.sum(n * l, -1), 0)
    e = (np.asarray(light["intensity"]) * (fall * cos_l / d2)[..., None])
    return ggx_brdf(n, l, v, albedo, alpha, diffuse_weight) * e
