"""Indirect visibility on scenes nobody tuned for (issue: VSGL with visibility, ISM that does not
leak): the room-scale two-room leak case and fixed-seed instances of the scene family
(tools/scene_family.py), at small sizes, against the reference with y→x visibility."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import mask_of, render_method

from vsgl_wgpu.scene.loader import load_scene
from vsgl_wgpu.truth.metrics import energy_ratio, leak, relmse, unlit_mask
from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
import scene_family  # noqa: E402

W, H, SPP = 64, 48, 96
VIS = {"visibility": "ism"}


def _case(gpu, tmp_path, doc, name):
    path = tmp_path / f"{name}.json"
    path.write_text(__import__("json").dumps(doc))
    scene = load_scene(path)
    ref = ReferenceRenderer(gpu, scene, W, H, ReferenceSettings(spp=SPP, seed=5)).render()
    return scene, ref


def _indirect(gpu, scene, method, **kw):
    r, img = render_method(gpu, scene, method, (W, H), 256, **kw)
    return img.indirect, mask_of(r)


@pytest.fixture(scope="module")
def two_rooms(gpu, tmp_path_factory):
    return _case(gpu, tmp_path_factory.mktemp("two_rooms"), scene_family.two_rooms(), "two_rooms")


def test_room_scale_wall_does_not_leak(gpu, two_rooms):
    """A 10 cm wall between rooms of 3 × 4 m: where the reference's indirect light is 0, ISM and
    VSGL with visibility put ≤ 10 % of the light that RSM puts there. Measured at 64×48: ISM
    0.027, VSGL (ism) 0.031 (0.037 with 4096 points per VSGL map), VSGL (none) 0.935; 0.063 and
    0.096 with uniform random points and the lookup's whole-texel bound, whose 13 cm discs of
    VSGL's 4096 points per map left holes in the wall through which a texel saw room B's own
    ceiling (with the normal offset that the receiver-plane test replaced 0.055 and 0.052; with
    the slope-scaled bias before it, ISM was 0.55)."""
    scene, ref = two_rooms
    rsm, mask = _indirect(gpu, scene, "rsm")
    unlit = unlit_mask(ref.indirect, ref.indirect_novis, mask)
    assert unlit.mean() > 0.05  # the camera sees room B's dark floor and walls
    got = {}
    for label, method, kw in (("ism", "ism", {}), ("vsgl+ism", "vsgl", VIS), ("vsgl", "vsgl", {})):
        got[label] = leak(_indirect(gpu, scene, method, **kw)[0], rsm, unlit)
    print("leak:", {k: round(v, 3) for k, v in got.items()})
    assert got["ism"] <= 0.10 and got["vsgl+ism"] <= 0.10, got
    assert got["vsgl"] > 0.5, got  # the paper's VSGL has no visibility: the case does leak


def test_vsgl_visibility_on_the_cornell_box(gpu):
    """VSGL with visibility against the reference WITH y→x visibility on the Cornell box: less
    than 0.4× the relMSE of the paper's VSGL and no energy excess (VSGL without visibility is
    ~15 % too bright wherever there is occlusion). Measured at 64×48, 96 spp: relMSE 0.0066
    (ism; 0.0068 with 4096 points per map) against 0.0217 (none); energy 0.962 against 1.157
    (0.0069 and 0.960 with uniform random
    points and a bound of a whole texel in the ISM lookup). Before the shadow ratio
    (vsgl_shadow_ratio.wgsl: the interleaved classes' light was blurred instead of their
    visibility) 0.0097 and 0.941."""
    scene = load_scene(Path(__file__).resolve().parent.parent / "scenes" / "cornell_box.json")
    ref = ReferenceRenderer(gpu, scene, W, H, ReferenceSettings(spp=SPP, seed=5)).render()
    none, mask = _indirect(gpu, scene, "vsgl")
    vis, _ = _indirect(gpu, scene, "vsgl", **VIS)
    e_none, e_vis = relmse(none, ref.indirect, mask), relmse(vis, ref.indirect, mask)
    en_none = energy_ratio(none, ref.indirect, mask).mean()
    en_vis = energy_ratio(vis, ref.indirect, mask).mean()
    print(f"VSGL relMSE none {e_none:.4f} ism {e_vis:.4f}; energy none {en_none:.3f} ism {en_vis:.3f}")
    assert e_vis < 0.4 * e_none, (e_vis, e_none)
    assert en_none > 1.08 and 0.85 < en_vis < 1.02, (en_none, en_vis)


@pytest.mark.parametrize("seed", [5, 7])
def test_family_instances_do_not_leak(gpu, tmp_path, seed):
    """Fixed family instances whose camera stands in a room without a light (seed 5: two rooms,
    5.6 cm walls, a spot 2 cm from a wall; seed 7: three rooms, 2 cm walls, a spot 2 cm under the
    ceiling and one near a wall): ISM and VSGL with visibility leak ≤ 10 % of RSM's light.
    Measured: seed 5 0.004 and 0.004, seed 7 0.035 and 0.042 (0.009 and 0.009, 0.060 and 0.072
    with uniform random points and the whole-texel bound; 0.023 and 0.025 at seed 7 with the
    normal offset). tools/visibility.py runs the family at full size (docs/visibility.md)."""
    inst = scene_family.instance(seed)
    assert not inst.features["camera_in_lit_room"]
    scene, ref = _case(gpu, tmp_path, inst.scene, f"family{seed}")
    rsm, mask = _indirect(gpu, scene, "rsm")
    unlit = unlit_mask(ref.indirect, ref.indirect_novis, mask)
    assert unlit.sum() > 20
    ism = leak(_indirect(gpu, scene, "ism")[0], rsm, unlit)
    vis = leak(_indirect(gpu, scene, "vsgl", **VIS)[0], rsm, unlit)
    print(f"seed {seed}: leak ISM {ism:.3f}, VSGL+ISM {vis:.3f}")
    assert ism <= 0.10 and vis <= 0.10, (ism, vis)


def test_leak_region_needs_no_light_at_the_dense_reference(gpu, tmp_path):
    """tools/visibility.py leak_region on family instance 13 (48×36): a 64-spp reference finds
    pixels with no one-bounce light in the camera's room, which a sunlit window jamb lights
    faintly through a door; a 1024-spp one finds light in every one of them, so the instance has
    no region to leak into (ISM's "leak" there was 0.52). Measured: 3.9 % of the pixels unlit at
    64 spp, none at 1024."""
    import visibility

    scene = load_scene(scene_family.instance(13).write(tmp_path / "family13.json"))
    ref = ReferenceRenderer(gpu, scene, 48, 36, ReferenceSettings(spp=64, seed=1)).render()
    r, _ = render_method(gpu, scene, "rsm", (48, 36), 256)
    mask = mask_of(r)
    sparse = visibility.leak_region(gpu, scene, ref, mask, 64, 64)
    dense = visibility.leak_region(gpu, scene, ref, mask, 64, 1024)
    print(f"unlit: {sparse.mean():.3f} of the pixels at 64 spp, {dense.mean():.3f} at 1024")
    assert sparse.sum() > 20 and not dense.any()


def test_family_is_deterministic_and_varied():
    """Same seed, same scene; different seeds, different scenes; every light type and 1-3 rooms
    appear within 40 seeds; every mesh a non-degenerate box."""
    a, b = scene_family.instance(11), scene_family.instance(11)
    assert a.scene == b.scene
    insts = [scene_family.instance(s) for s in range(40)]
    kinds = {light["type"] for i in insts for light in i.scene["lights"]}
    assert kinds == {"spot", "point", "directional"}
    assert {i.features["rooms"] for i in insts} == {1, 2, 3}
    assert any(not i.features["camera_in_lit_room"] for i in insts)
    for i in insts:
        for m in i.scene["meshes"]:
            lo, hi = np.array(m["box"]["min"]), np.array(m["box"]["max"])
            assert np.all(hi - lo > 0), m


def test_light_steps_move_every_method_continuously():
    """tools/visibility.py's fine flicker on family instance 4 (a point light 6.6 cm from a
    wall, camera in its room): per light step of 1e-5 of the diagonal every method's indirect
    image changes ≥ 20× less than per step of 1e-3, as light that moves continuously with the
    light does; the exact direct image shows how much the true image moves. Measured (48×36,
    2 steps): direct 0.0195 and 0.00022 per step (3 steps); rsm 0.0146 / 0.00027, vsgl
    0.0168 / 0.00014, vsgl+ism 0.0178 / 0.00020, ism 0.0173 / 0.00021. A pass that jumps under any light move (a cut
    taking other clusters, a splat covering another texel, an RSM texel switching surfaces)
    keeps the fine column up: family instance 12's VSGL with visibility changes 0.053 and
    0.0068, 8× (docs/visibility.md)."""
    import visibility

    out = visibility.evaluate(4, 48, 36, 16, 2, mask_spp=16)
    assert out["direct_step_coarse"] > 50 * out["direct_step_fine"], out
    for label, m in out["methods"].items():
        print(f"{label}: flicker {m['flicker']:.4f}, fine {m['flicker_fine']:.5f}")
        assert m["flicker"] > 20 * m["flicker_fine"], (label, m)




# each interleaved pass, the method's settings that set its I, and the textures it writes
INTERLEAVED = {
    "vsgl": ("vsgl_shade_visible", {"visibility": "ism"}, "visibility_interleave",
             ("vsgl_shade_visible.out", "vsgl_shade_visible.unshadowed")),
    "ism": ("ism_shade", {}, "interleave", ("ism.raw",)),
}


def _interleaved(gpu, scene, method, interleave):
    _, settings, key, _ = INTERLEAVED[method]
    return render_method(gpu, scene, method, (37, 29), 256, **settings, **{key: interleave})


@pytest.mark.parametrize("method", sorted(INTERLEAVED))
@pytest.mark.parametrize("interleave", [2, 3, 4])
def test_class_by_class_dispatch_shades_every_pixel_once(gpu, method, interleave):
    """ism_shade and vsgl_shade_visible run their invocations class by class (interleave.wgsl
    class_pixel: I × I sub-images padded to whole workgroups): at an image size that no I or 8
    divides, every pixel is written (w = 1), and the blurred classes keep the energy of I = 1,
    where every pixel sums every light. Measured at 37×29: energy against I = 1 VSGL
    0.997-0.999, ISM 0.961-0.970 (its blur at this size: 0.998-1.000 at 128² and 256²)."""
    scene = load_scene(Path(__file__).resolve().parent.parent / "scenes" / "cornell_box.json")
    r1, full = _interleaved(gpu, scene, method, 1)
    mask = mask_of(r1)
    r, img = _interleaved(gpu, scene, method, interleave)
    for name in INTERLEAVED[method][3]:
        assert (r.graph.read_texture(name)[..., 3] == 1.0).all(), name
    ratio = img.indirect[mask].sum() / full.indirect[mask].sum()
    print(f"{method} I = {interleave}: energy against I = 1 {ratio:.3f}")
    assert 0.95 < ratio < 1.05, ratio
