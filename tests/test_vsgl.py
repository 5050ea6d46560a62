"""VSGL: its convergence limit (one VPL per VSGL equals the RSM full gather), agreement with
the reference without indirect visibility on the Cornell box and the glossy scene, the
foreshortening question settled against the reference, and degenerate clusters."""


import numpy as np
import pytest
from conftest import SCENES, mask_of, plane_scene, render_method

from vsgl_wgpu.methods.vsgl.rsm_mips import CLUSTER
from vsgl_wgpu.methods.vsgl.vsgl_build import VSGL
from vsgl_wgpu.scene.loader import load_scene
from vsgl_wgpu.truth.metrics import energy_ratio, noise_relmse, relmse
from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

RSM = 64


def render(gpu, scene, method, size, rsm_size=RSM, **kw):
    return render_method(gpu, scene, method, size, rsm_size, **kw)


@pytest.fixture(scope="module")
def cornell():
    return load_scene(SCENES / "cornell_box.json")


@pytest.fixture(scope="module")
def cornell_ref(gpu, cornell):
    return ReferenceRenderer(gpu, cornell, 48, 48, ReferenceSettings(spp=256, seed=5)).render()


def test_one_vpl_per_vsgl_equals_rsm_full_gather(gpu, cornell):
    """Finest level, diffuse reflectors: the clamped-cosine emission is exact and a texel-sized
    Gaussian is, seen from anywhere but its own texel, a point: measured relMSE 2.4e-7."""
    size = (40, 40)
    _, full = render(gpu, cornell, "rsm", size, gather="full", vpl_clamp=0.0)
    r, img = render(gpu, cornell, "vsgl", size, count=RSM * RSM, placement="level")
    m = mask_of(r)
    assert relmse(img.indirect, full.indirect, m) < 1e-5
    assert np.allclose(energy_ratio(img.indirect, full.indirect, m), 1, atol=1e-3)


@pytest.mark.parametrize("placement,count,bias,energy", [
    ("level", 1024, 4e-3, 0.03), ("level", 256, 1e-2, 0.06), ("cut", 256, 4e-3, 0.02),
    ("fis", 1024, 6e-3, 0.045)])
def test_cornell_agrees_with_reference_without_visibility(gpu, cornell, cornell_ref, placement,
                                                          count, bias, energy):
    """Measured at 48², RSM 128², 256 spp (noise 2.0e-3 of relMSE): relMSE 3.6e-3 at 1024 VSGLs
    of one level, 8.6e-3 at 256, 2.7e-3 with the cut at 256, 5.1e-3 with FIS kernels (Tokuyoshi
    2016) at 1024; energy −2.0 %, −4.2 %, −0.9 %, −3.0 %. Before the receiver-plane share
    (vsgl_receive.wgsl in_front) relMSE was 5.0e-3, 2.3e-2, 3.2e-3, 7.1e-3 and energy −0.8 to
    −1.7 %: the blocks' faces took 1.19× the reference's light from floor clusters spread σ in
    front of them (now 1.04×), which hid a deficit elsewhere. Bounds: the reference's noise plus
    that bias; energy a little beyond the measured."""
    r, img = render(gpu, cornell, "vsgl", (48, 48), rsm_size=128, count=count,
                    placement=placement)
    m = mask_of(r)
    ref, var = cornell_ref.indirect_novis, cornell_ref.variance["indirect_novis"]
    err, noise = relmse(img.indirect, ref, m), noise_relmse(var, ref, m)
    assert err < noise + bias, (err, noise)
    assert np.all(np.abs(energy_ratio(img.indirect, ref, m) - 1) < energy)


def test_face_on_gaussian_matches_reference_and_cos_factor_does_not(gpu, cornell, cornell_ref):
    """The seed document's 1/|ω·n| against the author's face-on Gaussian: the reference
    settles it (measured energy ×0.95 face-on, ×1.7 with the factor; ×3.3-4.4 with SG lobes;
    face-on was ×0.98 before the receiver-plane share took the blocks' excess away, see
    test_cornell_agrees_with_reference_without_visibility)."""
    ref = cornell_ref.indirect_novis
    ratios = {}
    for fs in ("none", "cos"):
        r, img = render(gpu, cornell, "vsgl", (48, 48), count=256, foreshortening=fs,
                        placement="level")
        ratios[fs] = energy_ratio(img.indirect, ref, mask_of(r)).mean()
    assert abs(ratios["none"] - 1) < 0.07 and ratios["cos"] > 1.5, ratios


def test_glossy_scene_agrees_with_reference_within_the_sg_error(gpu):
    """Glossy floor (α = 0.15) as receiver and reflector. Measured at 96×72, 1024 spp: the RSM
    full gather agrees with the reference to 0.3 %; VSGL (1024) is +18 % in energy, relMSE
    3.9e-3 (one VPL per VSGL: the same +19 %): the SG approximations of GGX overestimate broad
    lobes (tests/test_sg.py measures the receiver side: +10-40 %)."""
    scene = load_scene(SCENES / "glossy.json")
    size = (64, 48)
    ref = ReferenceRenderer(gpu, scene, *size, ReferenceSettings(spp=192, seed=1)).render()
    b, var = ref.indirect_novis, ref.variance["indirect_novis"]
    for placement in ("cut", "fis"):
        r, img = render(gpu, scene, "vsgl", size, rsm_size=128, count=1024, placement=placement)
        m = mask_of(r)
        ratio = energy_ratio(img.indirect, b, m)
        assert np.all((ratio > 1.0) & (ratio < 1.3)), (placement, ratio)
        assert relmse(img.indirect, b, m) < noise_relmse(var, b, m) + 1.5e-2, placement


def test_cut_partitions_the_vpls_and_beats_one_level(gpu, cornell, cornell_ref):
    """The importance-driven cut covers every lit RSM texel exactly once (no flux lost or
    doubled), holds a few times `count` lights (clusters across edges split further), and errs
    less than one mip level of as many lights (measured at RSM 128²: 192 lights 7.6e-3 against
    256 of a level 2.4e-2; 561 lights 3.1e-3 against 1024 of a level 4.8e-3). The placements
    compared as placements, without the near field, which refines a level's equal clusters
    further than the cut's (at RSM 64²: 219 lights 5.1e-3 against 256 of a level 8.1e-3; with
    it 3.9e-3 against 3.1e-3)."""

    from vsgl_wgpu.methods.vsgl.vsgl_build import ABOVE_CUT

    r, img = render(gpu, cornell, "vsgl", (48, 48), rsm_size=RSM, count=64, near="none")
    cut = np.frombuffer(r.graph.read_buffer("vsgl.cut").tobytes(), np.uint32)
    clusters = np.frombuffer(r.graph.read_buffer("rsm.clusters").tobytes(), np.float32).reshape(
        -1, CLUSTER.size // 4)
    n_lights, slots = int(cut[0]), cut[4:]
    assert 0.8 * 64 <= n_lights <= 4 * 64
    cover = np.zeros((RSM, RSM), int)
    offset, size = 0, RSM
    while size >= 1:
        level_slots = slots[offset: offset + size * size].reshape(size, size)
        block = RSM // size
        for y, x in zip(*np.nonzero(level_slots < ABOVE_CUT)):
            cover[y * block:(y + 1) * block, x * block:(x + 1) * block] += 1
        offset += size * size
        size //= 2
    flux = CLUSTER.offset("flux_diffuse") // 4  # no glossy reflectors: the VPLs' whole flux
    lit = clusters[: RSM * RSM, flux:flux + 3].sum(1).reshape(RSM, RSM) > 0
    assert np.all(cover[lit] == 1) and np.all(cover[~lit] <= 1)
    assert sorted(slots[slots < ABOVE_CUT].tolist()) == list(range(n_lights))
    # coarsest first (vsgl_build.wgsl cut_build): where the cut outgrows the near list and the
    # visibility maps, the finest clusters are the ones left out
    members = np.nonzero(slots < ABOVE_CUT)[0]
    assert np.all(np.diff(slots[members].astype(np.int64)) < 0)
    m = mask_of(r)
    ref = cornell_ref.indirect_novis
    assert n_lights < 256
    _, level = render(gpu, cornell, "vsgl", (48, 48), rsm_size=RSM, count=256, placement="level",
                      near="none")
    assert relmse(img.indirect, ref, m) < relmse(level.indirect, ref, m)


def vsgl_flux(r, count):
    """Each VSGL's diffuse flux S_Φd (RGB, W) back from its radiance scale S_Φd/π/(2πσ²)."""

    v = np.frombuffer(r.graph.read_buffer("vsgl.lights").tobytes(), np.float32).reshape(
        -1, VSGL.size // 4)[:count]
    glossy, diffuse = (VSGL.offset(f) // 4 for f in ("glossy", "diffuse"))
    inv_variance = VSGL.offset("inv_variance") // 4
    assert np.all(v[:, glossy:glossy + 3] == 0)  # no glossy reflectors: no SG-lobe flux
    return v[:, diffuse:diffuse + 3] * (np.pi * 2 * np.pi) / v[:, inv_variance:inv_variance + 1]


def rsm_root(r):
    """The root cluster of the RSM pyramid: (Σ w, Σ Φ_d RGB) of every VPL."""
    from vsgl_wgpu.methods.vsgl.rsm_mips import mip_levels

    clusters = np.frombuffer(r.graph.read_buffer("rsm.clusters").tobytes(), np.float32).reshape(
        -1, CLUSTER.size // 4)
    root = clusters[sum(4**k for k in range(mip_levels(RSM))) - 1]
    flux = CLUSTER.offset("flux_diffuse") // 4
    return root[flux:flux + 3].sum(), root[flux:flux + 3]


@pytest.mark.parametrize("count,colour,fis_filter", [(16, 0.07, "bilinear"),
                                                     (256, 0.02, "bilinear"), (256, 0.02, "box")])
def test_fis_kernels_each_hold_one_nth_of_the_flux(gpu, cornell, count, colour, fis_filter):
    """Tokuyoshi 2016 sizes each kernel so that it holds 1/N of the PDF (∝ flux), and divides
    its sums by N·∫_K p (1 wherever that equation has a solution): every VSGL carries W/N, their
    total is the RSM's, and the colours of the N stratified kernels add up to the RSM's within
    the stratification's error (measured: within 4.8 % at 16, 1.4 % at 256). Plain FIS sizes a
    kernel from the PDF at its centre only: on the Cornell box the kernels overlap, and the VSGLs
    carry ×1.41 and ×1.09 the RSM's flux at 16 and 256 (RSM 64²)."""
    r, _ = render(gpu, cornell, "vsgl", (16, 16), count=count, placement="fis",
                  fis_filter=fis_filter)
    flux = vsgl_flux(r, count)
    w, rgb = rsm_root(r)
    assert np.allclose(flux.sum(1), w / count, rtol=1e-4)
    assert np.allclose(flux.sum(0), rgb, rtol=colour), (flux.sum(0), rgb)
    r, _ = render(gpu, cornell, "vsgl", (16, 16), count=count, placement="fis-centre",
                  fis_filter=fis_filter)
    assert vsgl_flux(r, count).sum() > 1.05 * w


def test_fis_converges_and_beats_centre_pdf_kernels(gpu, cornell, cornell_ref):
    """Against the reference (48², RSM 128²): relMSE of the FIS kernels 6.5e-2, 2.6e-2, 6.7e-3
    at 64, 256, 1024 VSGLs; the centre-PDF kernels of plain FIS 4.2e-1 and 5.5e-2 at 256 and 1024
    (their overlaps add flux: energy ×1.64 and ×1.23). Box kernels (one cluster per level) do not
    mix VPLs across the boxes' edges as the bilinear tents do: 3.7e-3 at 1024."""
    ref = cornell_ref.indirect_novis
    errors = {}
    for placement, count, fis_filter in (("fis", 64, "bilinear"), ("fis", 256, "bilinear"),
                                         ("fis", 1024, "bilinear"), ("fis", 1024, "box"),
                                         ("fis-centre", 256, "bilinear")):
        r, img = render(gpu, cornell, "vsgl", (48, 48), rsm_size=128, count=count,
                        placement=placement, fis_filter=fis_filter)
        errors[placement, count, fis_filter] = relmse(img.indirect, ref, mask_of(r))
    fis = [errors["fis", n, "bilinear"] for n in (64, 256, 1024)]
    assert fis[0] > fis[1] > fis[2], errors
    assert errors["fis-centre", 256, "bilinear"] > 4 * fis[1], errors
    assert errors["fis", 1024, "box"] < 0.75 * fis[2], errors


@pytest.mark.parametrize("case", ["coplanar", "single_vpl", "zero_flux", "grazing", "glossy"])
def test_degenerate_clusters_are_finite_and_non_negative(gpu, write_scene, case):
    light = {"type": "spot", "position": [0.0, 1.0, 0.0], "target": [0.0, 0.0, 0.0],
             "intensity": [1.0, 1.0, 1.0], "cutoff_deg": 40, "beam_width_deg": 25}
    wall = {"name": "wall", "quad": {"corners": [[-2, 0, -1], [2, 0, -1], [2, 2, -1], [-2, 2, -1]]},
            "albedo": [0.5, 0.5, 0.5], "roughness": None}
    extra, count, kw = [wall], 16, {}
    if case == "coplanar":
        extra = []  # every VPL on the one plane: the clusters have no spread along n
    elif case == "single_vpl":
        count = RSM * RSM
    elif case == "zero_flux":
        light["intensity"] = [0.0, 0.0, 0.0]
    elif case == "grazing":
        light.update(position=[-3.0, 0.02, 0.0], target=[0.0, 0.0, 0.0])
    elif case == "glossy":
        kw = {"roughness": 0.05, "diffuse_weight": 0.0}
    doc = plane_scene(light=light, extra_meshes=extra, **kw)
    scene = load_scene(write_scene(doc))
    for lobes, placement in (("cosine", "cut"), ("sg", "cut"), ("cosine", "fis")):
        _, img = render(gpu, scene, "vsgl", (32, 32), count=count, lobes=lobes,
                        placement=placement)
        assert np.all(np.isfinite(img.indirect)) and img.indirect.min() >= 0, (case, lobes,
                                                                               placement)
        if case == "zero_flux":
            assert img.indirect.max() == 0
        if case in ("single_vpl", "glossy"):
            assert img.indirect.max() > 0


@pytest.mark.parametrize("gap", [1e-4, 1e-3])
def test_spot_grazing_the_ceiling(gpu, tmp_path, gap):
    """A spot `gap` below the Cornell box's ceiling aimed along it: half its cone lights the
    ceiling within millimetres of itself, so the clusters there are far smaller than their
    distance to any receiver and their spatial SGs' sharpness d²/σ² passes SG_MAX_SHARPNESS.
    Clamping the sharpness without the amplitude (vsgl_delta_scale) shaded 13× the reference's
    mean indirect light at 0.1 mm; now 0.99 (RSM 0.98). Against the reference without
    visibility, 48², 96 spp."""
    import json
    import shutil

    doc = json.loads((SCENES / "cornell_box.json").read_text())
    y = 0.5488 - gap
    doc["light"] = {"type": "spot", "position": [0.278, y, 0.05], "target": [0.278, y, 0.5],
                    "intensity": [1, 1, 1], "cutoff_deg": 50, "beam_width_deg": 35}
    (tmp_path / "graze.json").write_text(json.dumps(doc))
    shutil.copytree(SCENES / "cornell", tmp_path / "cornell")
    scene = load_scene(tmp_path / "graze.json")
    ref = ReferenceRenderer(gpu, scene, 48, 48, ReferenceSettings(spp=96, seed=5)).render()
    r, img = render(gpu, scene, "vsgl", (48, 48))
    m = mask_of(r)
    ratio = energy_ratio(img.indirect, ref.indirect_novis, m).mean()
    peak = img.indirect[m].max() / ref.indirect_novis[m].max()
    print(f"grazing spot {gap * 1e3:g} mm: VSGL mean × {ratio:.3f}, max × {peak:.2f}")
    assert 0.9 < ratio < 1.1 and peak < 1.3, (ratio, peak)


def test_glossy_face_lights_only_the_side_it_faces(gpu, write_scene):
    """A glossy panel standing on a floor, sunlit on its −z face, seen from behind (+z): its
    VPLs mirror the sun down onto the floor in front of it, never behind. An SG lobe is not
    clipped to its reflectors' hemisphere, so a cut of 64 VSGLs lit the floor behind the panel
    through it: 1.37× the per-texel limit's indirect light (1.11× at 256). With each lobe's
    light scaled by the share of its VPLs that face the receiver (vsgl_receive.wgsl
    facing_share): 0.976 (0.992). Bound: within 5 % of the limit (4096 one-texel VSGLs, which
    agree with the RSM full gather, test_one_vpl_per_vsgl_equals_rsm_full_gather)."""
    scene = load_scene(write_scene(plane_scene(
        light={"type": "directional", "direction": [0, -0.8, 0.6], "irradiance": [3, 3, 3]},
        camera={"eye": [0, 2.2, 3.0], "target": [0, 0, 0.9], "up": [0, 1, 0], "fov_y_deg": 50},
        extra_meshes=[{"name": "panel", "albedo": [0.9, 0.9, 0.9], "roughness": 0.3, "quad": {
            "corners": [[-1, 0, 0], [1, 0, 0], [1, 1.5, 0], [-1, 1.5, 0]]}}])))
    _, limit = render(gpu, scene, "vsgl", (32, 32), count=RSM * RSM, placement="level")
    for count in (64, 256):
        r, img = render(gpu, scene, "vsgl", (32, 32), count=count)
        m = mask_of(r)
        ratio = img.indirect[m].mean() / limit.indirect[m].mean()
        assert abs(ratio - 1) < 0.05, (count, ratio)


def test_floor_clusters_do_not_light_a_table_top_from_below(gpu, write_scene):
    """A table top 30 cm above a floor under a spot: everything that could light the top lies
    below its plane, so the one-bounce light there is 0 (RSM: exactly 0). The paper's isotropic
    Gaussian spreads a floor cluster σ upward too, and the top's clamped cosine let that in:
    2.9 % of the direct light with 16 VSGLs of one level, 2.7e-4 with a cut of 64. Scaled by how
    far the VPLs stand in front of the receiver's plane relative to the Gaussian
    (vsgl_receive.wgsl in_front): 1.5e-3 (16 clusters of 16×16 texels, across the table's
    edges) and 5.5e-8."""
    scene = load_scene(write_scene(plane_scene(
        light={"type": "spot", "position": [0, 3, 0], "target": [0, 0, 0],
               "intensity": [5, 5, 5], "cutoff_deg": 50, "beam_width_deg": 40},
        camera={"eye": [0, 2.0, 1.2], "target": [0, 0.3, 0], "up": [0, 1, 0], "fov_y_deg": 30},
        extra_meshes=[{"name": "table", "albedo": [0.8, 0.8, 0.8], "roughness": None,
                       "box": {"min": [-0.4, 0.28, -0.4], "max": [0.4, 0.3, 0.4]}}])))
    r, direct = render(gpu, scene, "direct", (32, 32))
    top = np.abs(r.graph.read_texture("gbuffer.position")[..., 1] - 0.3) < 1e-3
    assert top.sum() > 300
    for placement, count, bound in (("level", 16, 3e-3), ("cut", 64, 1e-5)):
        _, img = render(gpu, scene, "vsgl", (32, 32), count=count, placement=placement)
        share = img.indirect[top].mean() / direct.direct[top].mean()
        assert share < bound, (placement, count, share)


def test_the_cut_takes_its_largest_rsm(gpu, cornell):
    """--vsgl-placement cut takes RSMs up to 1024²: its pyramid, 1.4 M clusters of 96 bytes,
    must fit WebGPU's default 128 MiB storage binding (at 112 bytes it did not: a validation
    error at bind-group creation)."""
    from vsgl_wgpu.methods.vsgl.rsm_mips import CLUSTER_BYTES, cluster_count

    assert CLUSTER_BYTES * cluster_count(1024) <= gpu.device.limits["max-storage-buffer-binding-size"]
    r, img = render(gpu, cornell, "vsgl", (8, 8), rsm_size=1024, count=64)
    assert np.isfinite(img.indirect).all() and img.indirect.mean() > 0


@pytest.mark.parametrize("light_pos", [[0.5, 1.5, 1.5], [0, 3, 0.4], [0, 2, 1.5], [-0.8, 1.2, 1.0]])
def test_a_convex_edge_does_not_light_its_own_faces(gpu, write_scene, light_pos):
    """A 60 cm block on a floor, seen from 12 cm at its top front edge (0.4 mm a pixel). A cluster
    of RSM texels across the edge mixes the top face's VPLs with the front face's; its mean lies
    inside the block, and its Gaussian spread σ (a few mm) toward both faces lit the front face
    just below the edge: before vsgl_build.wgsl `convex`, VSGL's light within 3 mm of the edge
    was up to 1.35× the reference's on average (single pixels 2×, the Cornell tall block's
    dots), and 1.64× over the next centimetres with the spot over the block. Bound: within 10 %
    of the reference's (its noise at 256 spp: ~1 %) on the band and on the face below it, and
    no pixel of the band above 1.15×."""
    top = 0.6
    scene = load_scene(write_scene(plane_scene(
        light={"type": "spot", "position": light_pos, "target": [0, 0.3, 0],
               "intensity": [5, 5, 5], "cutoff_deg": 50, "beam_width_deg": 40},
        camera={"eye": [0.0, top + 0.03, 0.42], "target": [0.0, top - 0.005, 0.3],
                "up": [0, 1, 0], "fov_y_deg": 12},
        extra_meshes=[{"name": "block", "albedo": [0.8, 0.8, 0.8], "roughness": None,
                       "box": {"min": [-0.3, 0.0, -0.3], "max": [0.3, top, 0.3]}}])))
    r, img = render(gpu, scene, "vsgl", (32, 32), rsm_size=256)
    pos, nrm = r.graph.read_texture("gbuffer.position"), r.graph.read_texture("gbuffer.normal")
    face = (np.abs(pos[..., 2] - 0.3) < 1e-4) & (nrm[..., 2] > 0.99)
    below = top - pos[..., 1]
    edge, lower = face & (below < 0.003), face & (below > 0.01) & (below < 0.02)
    assert edge.sum() >= 64 and lower.sum() >= 128
    ref = ReferenceRenderer(gpu, scene, 32, 32, ReferenceSettings(spp=256, seed=5)).render()
    ours, truth = img.indirect[..., :3].sum(-1), ref.indirect_novis[..., :3].sum(-1)
    for band in (edge, lower):
        assert abs(ours[band].mean() / truth[band].mean() - 1) < 0.1
    assert ours[edge].max() < 1.15 * truth[edge].mean()


@pytest.mark.parametrize("placement,count", [("cut", 256), ("cut", 16), ("level", 64),
                                             ("level", 1024)])
def test_sub_lights_partition_their_vsgl(gpu, cornell, placement, count):
    """The near field's sub-lights (vsgl_build.wgsl build): each VSGL's are the non-empty
    clusters two levels below it (one at level 1, none at the leaves), so their diffuse flux
    sums to its own, their flux-weighted mean is its mean, and no two VSGLs share a sub-light
    (a wrong index into the pyramid would give another cluster's flux or one cluster twice).
    The near list holds the first 16 × count VSGLs', at most R²/16 (here 256): at 16 lights the
    cut holds several times 16 (its normals' test), and when the list had room for 3 × 16 the
    rest, the floor's beside the blocks among them, had none."""
    from vsgl_wgpu.methods.vsgl.vsgl_build import NEAR_SUBLIGHTS

    r, _ = render(gpu, cornell, "vsgl", (16, 16), count=count, placement=placement)
    n = int(np.frombuffer(r.graph.read_buffer("vsgl.cut").tobytes(), np.uint32)[0])
    words = VSGL.size // 4
    lights = np.frombuffer(r.graph.read_buffer("vsgl.lights").tobytes(), np.float32).reshape(
        -1, words)[:n]
    subs = np.frombuffer(r.graph.read_buffer("vsgl.near").tobytes(), np.float32).reshape(
        -1, NEAR_SUBLIGHTS, words)
    refine = lights[:, VSGL.offset("refine") // 4].view(np.uint32)
    ids = VSGL.offset("id") // 4
    mean = slice(VSGL.offset("mean") // 4, VSGL.offset("mean") // 4 + 3)
    inv_var = VSGL.offset("inv_variance") // 4
    assert refine.max() <= (16 if count < RSM * RSM // 4 else 4) and refine.sum() > 0
    flux = vsgl_flux(r, n)
    seen = set()
    for i in np.nonzero(refine)[0]:
        k = int(refine[i])
        block = subs[i, :k]
        sub_flux = block[:, VSGL.offset("diffuse") // 4:VSGL.offset("diffuse") // 4 + 3] * (
            np.pi * 2 * np.pi) / block[:, inv_var:inv_var + 1]
        assert np.allclose(sub_flux.sum(0), flux[i], rtol=2e-3, atol=1e-12), i
        w = sub_flux.sum(1)
        centre = (block[:, mean] * w[:, None]).sum(0) / w.sum()
        assert np.linalg.norm(centre - lights[i, mean]) <= 1e-3 / np.sqrt(lights[i, inv_var]) + 1e-6
        sub_ids = set(block[:, ids].view(np.uint32).tolist())
        assert len(sub_ids) == k and not sub_ids & seen
        seen |= sub_ids
    # every lit VSGL above the leaves (its cluster's index past the R² texels) that the near
    # list has room for has some
    head = slice(0, RSM * RSM // 16)
    above = (flux[head].sum(1) > 0) & (lights[head, ids].view(np.uint32) >= RSM * RSM)
    assert above.any() and np.all(refine[head][above] >= 1)
    if placement == "cut" and count == 16:
        assert n > 3 * count


@pytest.mark.parametrize("name", ["cornell_box.json", "sun.json", "family:24", "family:39"])
def test_the_near_list_holds_every_cut_at_few_lights(gpu, name, tmp_path):
    """At 4 lights a cut holds the most VSGLs per --vsgl-count (its normals' test splits every
    crease): up to 10× on the scene family (seed 39, RSM 512²). The near list has room for
    16× (VsglSettings.near_lights), so every VSGL above the leaves gets its sub-lights."""
    import sys

    from vsgl_wgpu.methods.vsgl.settings import VsglSettings

    if name.startswith("family:"):
        sys.path.insert(0, str(SCENES.parent / "tools"))
        import scene_family

        path = scene_family.instance(int(name.split(":")[1])).write(tmp_path / "family.json")
    else:
        path = SCENES / name
    count = 4
    r, _ = render(gpu, load_scene(path), "vsgl", (16, 16), rsm_size=512, count=count)
    n = int(np.frombuffer(r.graph.read_buffer("vsgl.cut").tobytes(), np.uint32)[0])
    # the first view's RSM (a point light's cube faces are R/2): (4R² − 1)/3 clusters
    clusters = r.graph.gpu_buffer(r.graph["rsm.clusters"]).size // CLUSTER.size
    rsm = int(round(np.sqrt((3 * clusters + 1) / 4)))
    assert 4 * count <= n <= VsglSettings(count=count).near_lights(rsm)
    words = VSGL.size // 4
    lights = np.frombuffer(r.graph.read_buffer("vsgl.lights").tobytes(), np.float32).reshape(
        -1, words)[:n]
    refine = lights[:, VSGL.offset("refine") // 4].view(np.uint32)
    above_leaves = lights[:, VSGL.offset("id") // 4].view(np.uint32) >= rsm * rsm
    assert above_leaves.any() and np.all(refine[above_leaves] >= 1)
