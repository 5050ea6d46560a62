"""Contacts and corners (issue #14): the indirect image's error within 4 pixels of a crease
(truth/metrics.py contact_band: wall–floor corners, block bases), less the reference's own
noise there, on the Cornell box at 96², against the reference with y→x visibility (ISM, VSGL
with ISM visibility) or without it (the paper's VSGL, which has none). tools/contacts.py
prints the same figures."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
import contacts  # noqa: E402

from vsgl_wgpu.methods.vsgl.settings import VsglSettings  # noqa: E402
from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth.metrics import contact_band  # noqa: E402


@pytest.fixture(scope="module")
def measured(gpu):
    scene = load_scene(Path(__file__).resolve().parent.parent / "scenes" / "cornell_box.json")
    out, band, _, heights = contacts.measure(gpu, scene, 96, 256, 4)
    print("contacts (band, outside):", {k: tuple(round(x, 4) for x in v) for k, v in out.items()})
    print("by height:", {k: np.round(v, 3).tolist() for k, v in heights.items()})
    return out, band, heights


@pytest.fixture(scope="module")
def measured_ism_256(gpu):
    """ISM alone at 256², 64 spp: the lowest 5 mm of a face is below one pixel at 96²."""
    scene = load_scene(Path(__file__).resolve().parent.parent / "scenes" / "cornell_box.json")
    ism = [c for c in contacts.CASES if c[0] == "ism"]
    out, _, _, heights = contacts.measure(gpu, scene, 256, 64, 4, cases=ism)
    return out["ism"], heights["ism"]


@pytest.fixture(scope="module")
def foot(gpu):
    """The foot of the short block's front face in contacts.FOOT_CAMERA's close-up (192 × 128,
    ~0.45 mm a pixel, RSM 512²), VSGL without and with visibility, their near field
    refined by the sub-lights' patches (VsglSettings.near = "patches")."""
    scene = load_scene(Path(__file__).resolve().parent.parent / "scenes" / "cornell_box.json")
    cases = [c for c in contacts.CASES if c[0] in ("vsgl", "vsgl+ism")]
    out, _ = contacts.measure_foot(gpu, scene, spp=64, cases=cases, near="patches")
    print("foot (means, ripples):", {k: (np.round(m, 3).tolist(), np.round(r, 3).tolist())
                                      for k, (m, r) in out.items()})
    return out


@pytest.fixture(scope="module")
def foot_deep(gpu):
    """The same close-up, the paper's VSGL at 16 lights and at its default count, with the
    near field's default (VsglSettings.near = "deep") and one level shallower ("refine")."""
    scene = load_scene(Path(__file__).resolve().parent.parent / "scenes" / "cornell_box.json")
    cases = [(f"vsgl {n}", "vsgl", {"vsgl": VsglSettings(count=n)}, "indirect_novis")
             for n in (16, VsglSettings().count)]
    out = {near: contacts.measure_foot(gpu, scene, spp=64, cases=cases, near=near)[0]
           for near in ("deep", "refine")}
    print("foot (means, ripples):", {(near, k): (np.round(m, 3).tolist(), np.round(r, 3).tolist())
                                      for near, o in out.items() for k, (m, r) in o.items()})
    return out


def _corner(h: int, ledge: float | None):
    """G-buffer of a wall z = −1 (normal +z) above a floor y = −0.25 (normal +y), seen from the
    origin along −z with tan(fov/2) = 0.5; the floor ends at z = −ledge if given."""
    y, x = np.mgrid[0:h, 0:h] + 0.5
    d = np.stack([(2 * x / h - 1) * 0.5, (1 - 2 * y / h) * 0.5, -np.ones_like(x)], -1)
    floor_t = np.where(d[..., 1] < 0, -0.25 / np.minimum(d[..., 1], -1e-9), np.inf)
    floor_end = 1.0 if ledge is None else ledge
    floor_t = np.where(floor_t * -d[..., 2] < floor_end, floor_t, np.inf)
    on_floor = floor_t < 1.0  # the wall is hit at t = 1
    t = np.where(on_floor, floor_t, 1.0)
    pos = np.concatenate([d * t[..., None], np.ones((h, h, 1))], -1).astype(np.float32)
    nrm = np.zeros((h, h, 4), np.float32)
    nrm[..., 1], nrm[..., 2] = on_floor, ~on_floor
    return pos, nrm


def test_band_finds_creases_not_silhouettes():
    """Around a wall–floor corner the band is the rows within k of the crease (less the crease
    rows themselves); where the floor ends in front of the wall (a depth jump) there is none."""
    h, k = 32, 2
    eye, fov = np.zeros(3), 2 * np.degrees(np.arctan(0.5))
    pos, nrm = _corner(h, None)
    band = contact_band(pos, nrm, eye, fov, k)
    crease = int(np.argmax(nrm[:, 0, 1] > 0))  # first floor row
    rows = set(np.nonzero(band.all(1))[0])
    assert rows == {crease - 3, crease - 2, crease + 1, crease + 2}, (crease, sorted(rows))
    assert not band[[crease - 1, crease]].any()
    pos, nrm = _corner(h, 0.6)
    assert not contact_band(pos, nrm, eye, fov, k).any()


def test_ism_at_contacts(measured):
    """Measured (relMSE − noise in the band; outside for scale): before the blur filled the
    classes that a crease cuts off (rsm_blur.wgsl) 0.0086 (outside 0.0019), after 0.0082
    (0.0018); since the lookup leaves the receiver's own plane out of its filter 0.0078
    (0.0016); with stratified points (ism/settings.py sample_points) 0.0082 (0.0015); 0.0046
    (0.0015) with the near field (IsmSettings.near); 0.0041 (0.0015) since its cells are
    shaded as patches (ism_near.wgsl cell_radiance; at 256², 64 spp: 0.0075 → 0.0048), 0.0032
    (0.0015) with its reach 1.25 (IsmSettings.near_radius; 256²: 0.0043)."""
    (band, outside) = measured[0]["ism"]
    assert band < 0.0060 and outside < 0.0020, (band, outside)


def test_vsgl_visibility_at_contacts(measured):
    """Measured: before the blur's class filling 0.0078 (outside 0.0033), after 0.0072 (0.0031);
    since the shadow ratio (vsgl_shadow_ratio.wgsl: the classes' visibility is blurred, not
    their light) 0.0032 (0.0010); with stratified points 0.0030 (0.0009); 0.0029 (0.0008) since
    the convex-crease VSGLs; 0.0017 (0.0007) with the near field (VsglSettings.near); 0.0013
    (0.0006) since it reaches 6σ and 4σ from the plane (vsgl_shade.wgsl NEAR_START); 0.0009
    (0.0006) with the sub-lights' own sub-lights (`deep`)."""
    (band, outside) = measured[0]["vsgl+ism"]
    assert band < 0.0016 and outside < 0.0010, (band, outside)


def test_vsgl_at_contacts(measured):
    """The paper's VSGL (no interleave, so no blur) against the reference without visibility:
    measured 0.0028 (outside 0.0014) before and after; 0.0017 (0.0005) since the clusters'
    second moments (the cut's flatness test, the VSGL's plane); 0.0004 (0.0002) with the near
    field (VsglSettings.near, 0.0016 / 0.0003 without it); 0.0001 (0.0001) since it reaches 6σ
    and 4σ from the plane, for receivers of every orientation (at 256², 64 spp: 0.0023 →
    0.0006)."""
    (band, outside) = measured[0]["vsgl"]
    assert band < 0.0003 and outside < 0.0003, (band, outside)


def test_vsgl_lights_the_foot_of_a_face(measured):
    """The light on upright faces (the blocks', the walls') 5-10 mm and 10-20 mm above the floor,
    over the reference's (metrics.light_by_height): an even floor lights a face's foot as
    brightly as the rest, but a floor VSGL seen from there by its mean alone sees the receiver
    at grazing elevation. Measured without the near field (VsglSettings.near = "none") VSGL
    0.744 and 0.892, VSGL + ISM 0.735 and 0.870; with it 0.911 and 0.957, 0.901 and 0.933 (the
    reference with visibility; ISM 0.847 and 0.902). At 256² (tools/contacts.py, 64 spp) the
    lowest 5 mm: VSGL 0.385 → 0.835. Since the near field reaches 6σ and 4σ from the plane, for
    receivers of every orientation: 0.964 and 0.980, 0.953 and 0.955 (256², lowest 5 mm:
    0.835 → 0.953); with `deep` (the sub-lights' own sub-lights) 0.964 and 0.978, 0.960 and
    0.967. Bounds: ≥ 0.93 and ≥ 0.945."""
    heights = measured[2]
    for label in ("vsgl", "vsgl+ism"):
        foot, above = heights[label][1], heights[label][2]
        assert foot >= 0.93 and above >= 0.945, (label, foot, above)


def test_vsgl_patches_leave_no_dots_on_a_base(foot):
    """`--vsgl-near patches`, a close-up of a block's base (metrics.foot_profile, rows 2 and 3 up,
    0.9 and 1.4 mm): the sub-lights, Gaussians as wide as their VPLs' spread, put a row of
    bright dots along it where a mean lay by chance within a pixel of the face, and the sub-
    lights straddling the crease (the floor's texels and the lit face's, the mean in the air)
    left it dark. Measured: VSGL ripple along the base 0.240 and 0.165, light over the
    reference's 0.673 and 0.775 (VSGL + ISM 0.241, 0.165; 0.659, 0.762); with the sub-lights'
    own near field (patches, the straddling ones' texels: vsgl_shade.wgsl cell) 0.044 and 0.020,
    0.926 and 0.921 (0.044, 0.020; 0.907, 0.907); `refine` is the former. Bounds: ripple ≤ 0.08
    and ≤ 0.05, light ≥ 0.85."""
    for label in ("vsgl", "vsgl+ism"):
        means, ripples = foot[label]
        assert ripples[1] <= 0.08 and ripples[2] <= 0.05, (label, ripples)
        assert means[1] >= 0.85 and means[2] >= 0.85, (label, means)


def test_deep_near_field_lights_the_foot_at_any_count(foot_deep):
    """The same close-up (rows 2 and 3 up). Two levels of sub-lights below a VSGL are still
    centimetres wide at few VSGLs, and one level shallower left the foot dark: `refine` at 16
    VSGLs 0.090 and 0.123 of the reference's light, at 256 0.673 and 0.775 (ripple 0.240 and
    0.165); `deep`, whose sub-lights' own near fields take their sub-lights in turn
    (vsgl_shade.wgsl further_side), 0.459 and 0.540 at 16, 0.977 and 0.957 at 256 (ripple 0.123
    and 0.046). Bounds: ≥ 0.40 at 16, ≥ 0.93 at 256 with a ripple ≤ 0.08 in row 3; and deep at
    least 3× refine's light at 16."""
    deep, refine = foot_deep["deep"], foot_deep["refine"]
    few, default = "vsgl 16", f"vsgl {VsglSettings().count}"
    assert min(deep[few][0][1:3]) >= 0.40, deep[few]
    assert all(d >= 3 * r for d, r in zip(deep[few][0][1:3], refine[few][0][1:3])), (deep, refine)
    assert min(deep[default][0][1:3]) >= 0.93 and deep[default][1][2] <= 0.08, deep[default]


def test_ism_lights_the_foot_of_a_face(measured):
    """ISM's VPLs stand for ~1/256 of the lit area each, and their d² clamp cut off what the
    nearest would give the foot of a face: 0.847 and 0.902 of the reference's light 5-10 and
    10-20 mm above the floor without the near field (IsmSettings.near = "none"), 1.100 and 1.120
    with it (the near field has no visibility: the reference without it is 1-3 % brighter
    there). At 256² (tools/contacts.py, 64 spp) the lowest 5 mm: 0.548 → 0.779, 5-10 mm 0.713 →
    0.977. With the near field's cells shaded as points, whose cos·cos/d² peaks at each gathered
    texel beside a face (a line of bright dots along the bases), 1.100 and 1.120; as the
    patches they are (ism_near.wgsl cell_radiance) 1.034 and 1.071 (at 256² the lowest 5 mm
    0.779 → 0.850, 1-2 cm 1.051 → 1.002), and 1.004 and 1.020 with the reach 1.25. Bounds:
    0.95-1.09 in both bands (with the gather's reach and the VPLs' share computed from
    different areas, a bug on the way, 1.29-1.44 at 192²)."""
    foot, above = measured[2]["ism"][1], measured[2]["ism"][2]
    assert 0.95 <= foot <= 1.09 and 0.95 <= above <= 1.09, (foot, above)


def test_ism_splits_the_cells_across_a_crease(measured_ism_256):
    """A near-field cell whose centre lies on one side of a crease carried the texels beyond it
    on its own plane: at 256², 64 spp the lowest 5 mm of the upright faces got 0.844 of the
    reference's light, 5-10 mm 0.891, and the contact band's relMSE was 0.0043; with such cells
    near x shaded as their four quarters (ism_near.wgsl flat_cell) 0.907, 0.932 and 0.0033.
    Bounds: ≥ 0.88, ≥ 0.91 and < 0.0038."""
    (band, _), heights = measured_ism_256
    assert heights[0] >= 0.88 and heights[1] >= 0.91 and band < 0.0038, (heights[:2], band)
