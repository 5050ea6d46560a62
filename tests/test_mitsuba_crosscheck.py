"""Mitsuba 3 cross-check: the export's conventions against analytic values, then the project's
reference path tracer against Mitsuba on the Cornell box, a glossy scene and scenes lit by point,
directional and several lights.

Every bound comes from the renders' own noise (tests/agreement.py): per-pixel z-scores
|a − b| / sqrt(var_a + var_b) (variances of the mean; Mitsuba's from independent seed batches,
pooled over 3×3 pixels) with a fraction-of-pixels criterion, and the image-mean difference within
4 combined sigma.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")

from agreement import agreement, assert_agree  # noqa: E402

from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth import mitsuba_export as mx  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


# ----------------------------------------------------------------------------- helpers


def plane_doc(material: dict) -> dict:
    """A plane under an off-centre spot, seen obliquely, so a mirrored or flipped image fails."""
    return {
        "camera": {"eye": [0.3, 1.6, -2.0], "target": [0.0, 0.0, 0.0], "up": [0, 1, 0], "fov_y_deg": 50},
        "light": {"type": "spot", "position": [0.6, 1.0, 0.2], "target": [0.9, 0.0, 0.5],
                  "intensity": [2.0, 1.0, 0.5], "cutoff_deg": 40, "beam_width_deg": 20},
        "meshes": [{"name": "floor", "quad": {"corners": [[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2]]},
                    **material}],
    }


def analytic_plane(scene, width, height, profile="linear", n=12) -> np.ndarray:
    """Pixel area averages (n×n stratified) of the direct radiance of the y = 0 plane, per
    CONVENTIONS.md: f(l, v) · I · falloff(θ) · cos θ_l / d²."""
    offs = [((i + 0.5) / n, (j + 0.5) / n) for i in range(n) for j in range(n)]
    dirs = mx.camera_rays(scene, width, height, offs)
    eye = scene.camera.eye
    t = -eye[1] / dirs[..., 1]
    p = eye + t[..., None] * dirs
    L = scene.light
    to_l = L.position - p
    d2 = np.sum(to_l**2, -1)
    l = to_l / np.sqrt(d2)[..., None]  # noqa: E741
    v = -dirs
    cl, cv = np.abs(l[..., 1]), np.abs(v[..., 1])
    cos_axis = np.sum(-l * L.axis, -1)
    if profile == "linear":
        fall = L.falloff(cos_axis)
    else:  # smoothstep in the angle: what the conventions rule out
        th = np.degrees(np.arccos(np.clip(cos_axis, -1, 1)))
        x = np.clip((L.cutoff_deg - th) / (L.cutoff_deg - L.beam_width_deg), 0, 1)
        fall = x * x * (3 - 2 * x)
    m = scene.materials[0]
    f = np.zeros(p.shape[:-1] + (3,))
    if m.diffuse_weight > 0:
        f = f + m.diffuse_weight * m.albedo / math.pi
    if m.roughness is not None and m.diffuse_weight < 1:
        a2 = m.roughness**2
        h = l + v
        h /= np.linalg.norm(h, axis=-1, keepdims=True)
        nh = np.abs(h[..., 1])
        D = a2 / (math.pi * (nh**2 * (a2 - 1) + 1) ** 2)

        def g1(c):
            tan2 = (1 - c**2) / c**2
            return 2 / (1 + np.sqrt(1 + a2 * tan2))

        spec = D * g1(cl) * g1(cv) / (4 * cl * cv)
        f = f + (1 - m.diffuse_weight) * m.albedo * spec[..., None]
    ok = (t > 0) & (np.abs(p[..., 0]) < 2) & (np.abs(p[..., 2]) < 2)
    rad = np.where(ok[..., None], f * L.intensity * (fall * cl / d2)[..., None], 0.0)
    return rad.mean(0).astype(np.float32)


# ----------------------------------------------------------------------------- export vs analytic

MATERIALS = {
    "lambert": {"albedo": [0.8, 0.6, 0.4], "roughness": None},
    "ggx": {"albedo": [0.9, 0.7, 0.5], "roughness": 0.3},
    "blend": {"albedo": [0.7, 0.8, 0.6], "roughness": 0.2, "diffuse_weight": 0.4},
}


@pytest.mark.parametrize("kind", list(MATERIALS))
def test_direct_matches_analytic_plane(tmp_path, kind):
    path = tmp_path / "plane.json"
    path.write_text(json.dumps(plane_doc(MATERIALS[kind])))
    scene = load_scene(path)
    W, H = 48, 32
    r = mx.render_mitsuba(scene, W, H, spp=256, seed=3)
    ref = analytic_plane(scene, W, H)
    # the analytic area average is exact up to its 12×12 quadrature: zero variance
    st = agreement(r.direct, r.variance["direct"], ref, np.zeros_like(ref))
    assert_agree(f"{kind} direct vs analytic", st)
    assert np.allclose(st["ratio"], 1, atol=0.01), st
    # no second surface: no indirect
    assert float(r.indirect.max()) == 0.0
    if kind == "lambert":
        # the measurement tells the spot profiles apart: a smoothstep falloff is rejected
        bad = agreement(r.direct, r.variance["direct"], analytic_plane(scene, W, H, "smoothstep"), np.zeros_like(ref))
        assert bad["frac_bad"] > 0.1, bad
        # and a horizontally mirrored image is rejected
        flip = agreement(r.direct[:, ::-1], r.variance["direct"][:, ::-1], ref, np.zeros_like(ref))
        assert flip["frac_bad"] > 0.1, flip


def test_fresnel_is_one():
    """roughconductor without a material preset: η = 0 + 1i, Mitsuba's conductor Fresnel ≡ 1."""
    mx.choose_variant()
    import drjit as dr

    bsdf = mi.load_dict(mx.material_bsdf(_ggx_material()))
    si = dr.zeros(mi.SurfaceInteraction3f)
    si.n = mi.Normal3f(0, 0, 1)
    si.sh_frame = mi.Frame3f(si.n)
    ctx = mi.BSDFContext()
    # white specular, α = 0.3: eval / (D G / (4 cos_i)) must be 1 at all angles
    a = 0.3
    for ti, to in [(0.1, 0.2), (0.7, 0.3), (1.2, 1.1), (1.45, 0.05)]:
        si.wi = mi.Vector3f(math.sin(ti), 0, math.cos(ti))
        wo = mi.Vector3f(-math.sin(to), 0, math.cos(to))
        val = np.array(bsdf.eval(ctx, si, wo)).reshape(-1)[:3]
        l, v = np.array([-math.sin(to), 0, math.cos(to)]), np.array([math.sin(ti), 0, math.cos(ti)])
        h = (l + v) / np.linalg.norm(l + v)
        D = a * a / (math.pi * (h[2] ** 2 * (a * a - 1) + 1) ** 2)
        g1 = lambda c: 2 / (1 + math.sqrt(1 + a * a * (1 - c * c) / (c * c)))  # noqa: E731
        expect = D * g1(l[2]) * g1(v[2]) / (4 * v[2])  # Mitsuba's eval includes cos θ_o
        assert np.allclose(val, expect, rtol=2e-4), (ti, to, val, expect)


def _ggx_material():
    from vsgl_wgpu.scene.loader import Material

    return Material("white_ggx", np.ones(3, np.float32), 0.3, 0.0)


# ----------------------------------------------------------------------------- reference vs Mitsuba


def glossy_doc() -> dict:
    """A GGX floor (α = 0.2) under the spot, next to a coloured diffuse wall."""
    return {
        "camera": {"eye": [0.0, 0.9, -2.2], "target": [0.0, 0.35, 0.0], "up": [0, 1, 0], "fov_y_deg": 45},
        "light": {"type": "spot", "position": [-0.3, 1.2, -0.2], "target": [0.1, 0.0, 0.3],
                  "intensity": [3.0, 3.0, 3.0], "cutoff_deg": 45, "beam_width_deg": 30},
        "meshes": [
            {"name": "floor", "quad": {"corners": [[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]]},
             "albedo": [0.9, 0.9, 0.9], "roughness": 0.2},
            {"name": "wall", "quad": {"corners": [[-1, 0, 0.8], [1, 0, 0.8], [1, 1.2, 0.8], [-1, 1.2, 0.8]]},
             "albedo": [0.8, 0.35, 0.1], "roughness": None},
            {"name": "side", "quad": {"corners": [[0.7, 0, -1], [0.7, 0, 0.8], [0.7, 1.2, 0.8], [0.7, 1.2, -1]]},
             "albedo": [0.2, 0.5, 0.8], "roughness": 0.3, "diffuse_weight": 0.5},
        ],
    }


@pytest.fixture(scope="module")
def reference():
    ref_mod = pytest.importorskip("vsgl_wgpu.truth.reference")
    os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp/xdg")
    os.makedirs(os.environ["XDG_RUNTIME_DIR"], exist_ok=True)
    from vsgl_wgpu.core.device import get_gpu

    try:
        gpu = get_gpu()
    except Exception as exc:  # no adapter: nothing to compare
        pytest.skip(f"no GPU adapter: {exc}")

    def render(scene, w, h, spp, seed=0):
        return ref_mod.ReferenceRenderer(gpu, scene, w, h, ref_mod.ReferenceSettings(spp=spp, seed=seed)).render()

    return render


def _scene_glossy(tmp_path):
    p = os.path.join(ROOT, "scenes", "glossy.json")
    if os.path.exists(p):
        return load_scene(p)
    path = tmp_path / "glossy.json"
    path.write_text(json.dumps(glossy_doc()))
    return load_scene(path)


def _glossy_lit_by(tmp_path, light: dict):
    doc = glossy_doc()
    del doc["light"]
    doc["lights"] = [light]
    path = tmp_path / "glossy_lit.json"
    path.write_text(json.dumps(doc))
    return load_scene(path)


SCENES = {
    "cornell": lambda tmp: load_scene(os.path.join(ROOT, "scenes", "cornell_box.json")),
    "glossy": _scene_glossy,
    # a point light above the GGX floor and beside the walls: its highlight and its shadows
    "point": lambda tmp: _glossy_lit_by(tmp, {"type": "point", "position": [0.2, 0.8, -0.3],
                                             "intensity": [0.5, 0.4, 0.3]}),
    # the sun on the open glossy scene: everything lit, light rays from the whole disc count
    "sun": lambda tmp: _glossy_lit_by(tmp, {"type": "directional", "direction": [0.4, -1.0, 0.6],
                                           "irradiance": [2.0, 1.8, 1.5]}),
    # the sun through a skylight: most of the disc is blocked by the roof. Indirect only: the
    # direct image is uniform sunlit patches (zero variance) whose few noisy pixels are their
    # hard edges, where the 3×3 pooled variance takes in the zero variance of the neighbours
    "skylight": lambda tmp: load_scene(os.path.join(ROOT, "scenes", "skylight.json")),
    "two_lights": lambda tmp: load_scene(os.path.join(ROOT, "scenes", "two_lights.json")),
}


@pytest.mark.parametrize("which", list(SCENES))
def test_reference_agrees_with_mitsuba(reference, tmp_path, which):
    """Direct and one-bounce indirect within the renders' noise.

    Sensitivity: at 32², 128 reference spp and 512 Mitsuba spp, one sigma of the masked image
    mean is ~0.05 % for direct and ~1 % for indirect on the Cornell box. (Measured at higher spp:
    the reference's direct light is ~0.02-0.03 % low where the spot's ramp lights the scene, from
    lavapipe's acos, off by up to +7.6e-5 rad at 35-50°; that is ~0.5 sigma here.)
    """
    scene = SCENES[which](tmp_path)
    W = H = 32
    r = reference(scene, W, H, spp=128, seed=1)
    m = mx.render_mitsuba(scene, W, H, spp=512, seed=2)
    mask = mx.silhouette_mask(scene, W, H)
    assert mask.mean() > 0.25
    for part in ("indirect",) if which == "skylight" else ("direct", "indirect"):
        st = agreement(np.asarray(getattr(r, part), np.float32), np.asarray(r.variance[part]),
                       m.__dict__[part], m.variance[part], mask)
        assert_agree(f"{which} {part} reference vs Mitsuba", st)
