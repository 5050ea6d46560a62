"""Imperfect shadow maps: one ISM against the exact paraboloid depth map of its VPL (ray traced in
numpy, Möller–Trumbore over every triangle), receiver-VPL visibility against exact segment tests,
the convergence limit against the reference's indirect light with visibility, VPL selection
(energy, stability), the light-leak scene against RSM and VSGL, and blocked receiver–VPL pairs of
a room-scale family instance (tools/scene_family.py). PNGs go to out/ism/."""

import sys

import numpy as np
import pytest
from conftest import ROOT, SCENES, mask_of, render_method

from vsgl_wgpu.frame.renderer import Renderer, RenderSettings
from vsgl_wgpu.methods.ism.settings import IsmSettings, basis, paraboloid_directions, scene_area
from vsgl_wgpu.scene.loader import SpotLight, load_scene
from vsgl_wgpu.truth.metrics import energy_ratio, noise_relmse, relmse
from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

sys.path.insert(0, str(ROOT / "tools"))
import scene_family  # noqa: E402

OUT = ROOT / "out" / "ism"
SIZE = 48
EMPTY = 0xFFFFFFFF


@pytest.fixture(scope="module")
def cornell():
    return load_scene(SCENES / "cornell_box.json")


@pytest.fixture(scope="module")
def cornell_ref(gpu, cornell):
    return ReferenceRenderer(gpu, cornell, SIZE, SIZE, ReferenceSettings(spp=256, seed=7)).render()


def render(gpu, scene, method="ism", size=(SIZE, SIZE), rsm_size=32, **kw):
    return render_method(gpu, scene, method, size, rsm_size, **kw)


def ism_state(r):
    """(VPLs (N, 16) float32, level-0 depth tiles (N, T, T) uint32) of an ISM renderer."""
    s, rsm = r.settings.ism, r.settings.rsm_size
    n, t = s.vpl_count(rsm), s.tile
    vpls = np.frombuffer(r.graph.read_buffer("ism.vpls").tobytes(), np.float32).reshape(n, 16)
    depth = np.frombuffer(r.graph.read_buffer("ism.depth").tobytes(), np.uint32).reshape(n, -1)
    return vpls, depth[:, : t * t].reshape(n, t, t)


def first_hits(origins, dirs, tris, t_min=1e-5, t_max=None):
    """Distance to the first triangle along each ray (inf: none); with t_max, whether anything
    lies strictly between t_min and t_max instead."""
    v0, e1, e2 = tris[:, 0], tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    out = []
    for i in range(0, len(dirs), 2048):
        o, d = origins[i:i + 2048, None], dirs[i:i + 2048, None]
        p = np.cross(d, e2[None])
        det = np.sum(e1[None] * p, -1)
        inv = 1 / np.where(np.abs(det) < 1e-12, 1e-12, det)
        s = o - v0[None]
        u = np.sum(s * p, -1) * inv
        q = np.cross(s, e1[None])
        v = np.sum(d * q, -1) * inv
        t = np.sum(e2[None] * q, -1) * inv
        ok = (np.abs(det) > 1e-12) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > t_min)
        if t_max is None:
            out.append(np.where(ok, t, np.inf).min(1))
        else:
            out.append((ok & (t < t_max[i:i + 2048, None] - t_min)).any(1))
    return np.concatenate(out)


def tone(x, exposure=6.0):
    return (np.clip(x * exposure, 0, 1) ** (1 / 2.2) * 255).astype(np.uint8)


def write_png(name, img):
    import imageio.v3 as iio
    OUT.mkdir(parents=True, exist_ok=True)
    iio.imwrite(OUT / name, img)


def depth_agreement(r, scene, vpl_ids, rel=0.1):
    """Over the texels inside the unit disc of the given VPLs' maps, against the ray-traced
    paraboloid map: the fraction of surface texels (exact hit) within `rel` of the exact depth,
    the fraction of them left empty (holes), and the fraction of open texels (no hit: the
    Cornell box's open front) left empty."""
    vpls, tiles = ism_state(r)
    tris = scene.triangles.astype(np.float64)
    close = holes = hits = kept_open = opened = 0
    for i in vpl_ids:
        dirs, inside = paraboloid_directions(tiles.shape[1], vpls[i, 4:7])
        exact = first_hits(np.repeat(vpls[i:i + 1, :3].astype(np.float64), inside.sum(), 0),
                           dirs[inside], tris)
        t = tiles[i][inside]
        d = np.where(t == EMPTY, np.inf, t.view(np.float32))
        hit = np.isfinite(exact)
        close += (hit & np.isfinite(d) & (np.abs(d - np.where(hit, exact, 0)) <= rel * exact)).sum()
        holes += (hit & np.isinf(d)).sum()
        hits += hit.sum()
        kept_open += (~hit & np.isinf(d)).sum()
        opened += (~hit).sum()
    return close / hits, holes / hits, kept_open / opened


def test_ism_against_ray_traced_paraboloid_map(gpu, cornell):
    """8 VPLs (flux-sampled, T = 64, 8192 points each, 2 pull-push levels), surface texels within
    10 % of the exact depth. Measured: raw splats 86.3 % (8.0 % of the surface texels empty),
    after pull-push 93.4 % (0.4 % empty); of the open texels (no surface) 96.2 % stay empty in
    the raw splats, 78.6 % after pull-push (the fill reaches into 4×4 blocks that hold a splat).
    The misses are depth edges (splats bleed 1-2 texels over them) and atomicMin's front-most
    bias on slanted surfaces."""
    opts = dict(vpls=64, tile=64, points_per_vpl=8192, pull_levels=2)
    raw, _ = render(gpu, cornell, **{**opts, "pull_levels": 0})
    full, _ = render(gpu, cornell, **opts)
    ids = range(0, 64, 8)
    before, holes_before, open_before = depth_agreement(raw, cornell, ids)
    after, holes_after, open_after = depth_agreement(full, cornell, ids)
    print(f"surface texels within 10 %: raw {before:.3f} (holes {holes_before:.3f}, open kept "
          f"{open_before:.3f}), pull-push {after:.3f} (holes {holes_after:.3f}, open kept "
          f"{open_after:.3f})")
    assert holes_before > 0.05 and holes_after < 0.01, (holes_before, holes_after)
    assert after > before + 0.05 and after > 0.87, (before, after)
    assert open_before > 0.93 and open_after > 0.7, (open_before, open_after)
    # the atlas as a picture: 8×8 tiles of 64², near = bright
    _, tiles = ism_state(full)
    d = np.where(tiles == EMPTY, np.nan, tiles.view(np.float32))
    img = np.nan_to_num(1 - d / np.nanmax(d), nan=0.0)
    atlas = img.reshape(8, 8, 64, 64).transpose(0, 2, 1, 3).reshape(512, 512)
    write_png("atlas.png", (atlas * 255).astype(np.uint8))


def replay_visibility(tiles, vi, y, n, x, nx, s: IsmSettings, area: float):
    """ism_visibility of ism_lookup.wgsl in numpy on read-back level-0 tiles: per pair k, VPL
    vi[k] at y (normal n), receiver x (normal nx); each texel of the 2×2 filter lit where its
    depth is at least x's plane's depth along the texel's direction, clamped to
    [d − F, d] (d = |x − y|, F half a texel's footprint and a splat), less bias·d; a texel that
    shows x's own plane more than F in front of x is left out of the filter."""
    t = tiles.shape[1]
    frame = np.stack([basis(k) for k in n])
    local = np.einsum("kij,kj->ki", frame, x - y)
    d = np.linalg.norm(local, axis=1)
    np_ = np.einsum("kij,kj->ki", frame, nx)
    h = np.sum(np_ * local, 1)
    v = local / d[:, None]
    near = d * (1 + v[:, 2]) / t + s.splat_scale * s.point_radius(area)
    tol = s.bias * d
    f = (v[:, :2] / (1 + v[:, 2:3]) * 0.5 + 0.5) * t - 0.5
    q, a = np.floor(f).astype(int), f - np.floor(f)

    def texel(o):
        c = np.clip(q + o, 0, t - 1)
        stored = tiles[vi, c[:, 1], c[:, 0]]
        depth = stored.view(np.float32).astype(np.float64)
        uv = (c + 0.5) / t * 2 - 1
        r2 = np.sum(uv * uv, 1)
        w = np.concatenate([2 * uv, (1 - r2)[:, None]], 1) / (1 + r2)[:, None]
        den = np.sum(np_ * w, 1)
        meets = h * den > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            plane = np.where(meets, np.minimum(h / den, d), d)
        lit = (stored == EMPTY) | (np.maximum(plane, d - near) <= depth + tol)
        own = ~lit & meets & (np.abs(depth - plane) <= tol)
        return lit.astype(float), (~own).astype(float)

    weights = ((1 - a[:, 0]) * (1 - a[:, 1]), a[:, 0] * (1 - a[:, 1]), (1 - a[:, 0]) * a[:, 1],
               a[:, 0] * a[:, 1])
    texels = [texel(o) for o in ([0, 0], [1, 0], [0, 1], [1, 1])]
    lit = sum(wk * tk[0] for wk, tk in zip(weights, texels))
    counted = sum(wk * tk[1] for wk, tk in zip(weights, texels))
    with np.errstate(divide="ignore", invalid="ignore"):
        vis = np.where(counted > 1e-6, lit / counted, 1.0)
    return np.where(v[:, 2] > 0, vis, 0.0)


def facing_pairs(r, count, seed=0, receivers=None):
    """Of `count` random (VPL, receiver pixel) pairs of an ISM renderer, those that face each
    other: VPL ids, y, n, x, nx, distance and unit direction y → x. `receivers(position,
    normal)`: which covered pixels may be drawn (default all)."""
    vpls, _ = ism_state(r)
    pos = r.graph.read_texture("gbuffer.position").reshape(-1, 4).astype(np.float64)
    nrm = r.graph.read_texture("gbuffer.normal").reshape(-1, 4)[:, :3].astype(np.float64)
    rng = np.random.default_rng(seed)
    vi = rng.choice(np.nonzero(vpls[:, 3] > 0)[0], count)
    pixels = pos[:, 3] > 0
    if receivers is not None:
        pixels &= receivers(pos[:, :3], nrm)
    pi = rng.choice(np.nonzero(pixels)[0], count)
    y, n = vpls[vi, :3].astype(np.float64), vpls[vi, 4:7].astype(np.float64)
    x, nx = pos[pi, :3], nrm[pi] / np.linalg.norm(nrm[pi], axis=1)[:, None]
    d = np.linalg.norm(x - y, axis=1)
    w = (x - y) / d[:, None]
    keep = (np.sum(n * w, 1) > 0) & (np.sum(nx * w, 1) < 0)
    return tuple(a[keep] for a in (vi, y, n, x, nx, d, w))


def test_visibility_agrees_with_exact_segments(gpu, cornell):
    """Every RSM texel a VPL (32²), T = 64, 8192 points per VPL: 12000 random (receiver pixel,
    VPL) pairs facing each other, ISM visibility (the shader's test, replayed in numpy on the
    read-back maps) against exact segment tests. Measured: 73.9 % visible exactly, 70.8 % by the
    ISM; wrongly occluded 3.4 % (mostly lookups beside the blocks' silhouettes, which splats
    widen), wrongly lit 0.5 % (with round splats: 70.7 %, 3.6 %, 0.6 %; before holes on depth
    edges took the surface behind: 70.4 %, 3.8 %, 0.5 %; with uniform random points and a bound of a whole texel: 70.8 %,
    3.7 %, 0.9 %; before texels of the receiver's own plane were left out of the filter: 68.6 %,
    5.2 %, 0.9 %). (With the normal offset that the receiver-plane test replaced,
    6.7 % and 1.1 %; with the slope-scaled depth bias before it, 2.8 % and 1.0 %, but a
    tolerance that grows as tan φ also let 55 % of the light through a 10 cm wall at room scale,
    test_room_scale_wall_does_not_leak.)"""
    s = IsmSettings(selection="texels", tile=64, points_per_vpl=8192, interleave=1)
    r = Renderer(gpu, cornell, SIZE, SIZE, "ism", RenderSettings(rsm_size=32, ism=s))
    r.frame()
    _, tiles = ism_state(r)
    vi, y, n, x, nx, d, w = (a[:12000] for a in facing_pairs(r, 20000))
    vis = replay_visibility(tiles, vi, y, n, x, nx, s, scene_area(cornell.triangles))
    exact = ~first_hits(y, w, cornell.triangles.astype(np.float64), t_min=1e-4, t_max=d)
    wrong_dark = np.mean((vis < 0.5) & exact)
    wrong_lit = np.mean((vis >= 0.5) & ~exact)
    print(f"visible: exact {exact.mean():.3f}, ISM {vis.mean():.3f}; "
          f"wrongly occluded {wrong_dark:.3f}, wrongly lit {wrong_lit:.3f}")
    assert wrong_dark < 0.07 and wrong_lit < 0.02, (wrong_dark, wrong_lit)
    assert abs(vis.mean() - exact.mean()) < 0.07


def transfer_errors(gpu, scene, size, count, receivers):
    """ISM at the defaults without interleave, its visibility replayed on the read-back maps for
    `count` random facing (VPL, receiver) pairs whose receivers pass `receivers(position,
    normal)`, against exact segments, weighted by the unshadowed transfer cos·cos/d²
    (d² ≥ 1e-4): (pairs, blocked pairs, the share of the visible pairs' light darkened, the
    share of the blocked pairs' light let through)."""
    r = Renderer(gpu, scene, *size, "ism", RenderSettings(ism=IsmSettings(interleave=1)))
    r.frame()
    _, tiles = ism_state(r)
    vi, y, n, x, nx, d, w = facing_pairs(r, count, receivers=receivers)
    blocked = first_hits(y, w, scene.triangles.astype(np.float64), t_min=1e-4, t_max=d)
    transfer = np.sum(n * w, 1) * -np.sum(nx * w, 1) / np.maximum(d**2, 1e-4)
    vis = replay_visibility(tiles, vi, y, n, x, nx, r.settings.ism, scene_area(scene.triangles))
    dark = float((transfer * (1 - vis))[~blocked].sum() / transfer[~blocked].sum())
    lit = float((transfer * vis)[blocked].sum() / transfer[blocked].sum())
    return len(d), int(blocked.sum()), dark, lit


def test_visibility_at_the_foot_of_faces(gpu, cornell):
    """Receivers on the upright faces of the Cornell box (walls, blocks) within 1 cm of the
    floor, where ISM's light is 0.58× the reference's (docs/contacts.md): ISM visibility at the
    defaults (replayed on the read-back maps) against exact segments, weighted by the unshadowed
    transfer cos·cos/d² (d² ≥ 1e-4). Measured (96×72, 7935 facing pairs): the maps darken 1.5 %
    of the visible pairs' light and let 1.4 % of the blocked pairs' through (1.7 % and 1.7 % with
    round splats, 1.9 % and 1.5 % before holes on depth edges took the surface behind), so the
    dark foot of
    a face is the VPLs' near field (their count and the d² clamp), not the lookup; and the
    lookup's 2×2 filter reaching the floor past a crease receiver costs about half of that 1.9 %
    (taking each occluding texel's plane, from the ray-traced normal, along x's own direction:
    1.0 %, but blocked pairs let through 3.0 %)."""
    pairs, blocked, dark, lit = transfer_errors(
        gpu, cornell, (96, 72), 20000, lambda p, nrm: (np.abs(nrm[:, 1]) < 0.3) & (p[:, 1] < 0.01))
    print(f"{pairs} pairs at the foot of faces: visible pairs' light darkened {dark:.4f}, "
          f"blocked pairs' let through {lit:.4f}")
    assert pairs > 4000 and blocked > 400
    assert dark < 0.03 and lit < 0.03, (dark, lit)


def test_holes_on_depth_edges_take_the_surface_behind(gpu, cornell):
    """Receivers low on the Cornell box's side walls, many of them seen past a block's edge:
    ISM visibility at the defaults (replayed on the read-back maps, 64², 37374 facing pairs)
    against exact segments, weighted by the unshadowed transfer. A hole that pull-push filled
    with the front surface beside a silhouette widened it (ism_pull_push.wgsl): the visible
    pairs' light darkened 4.6 %, 3.1 % since such holes take the surface behind, while the
    blocked pairs' let through stayed 1.5 %. Round splats of the disc's area, √cos β of its
    radius every way, also widened the blocks' silhouettes seen obliquely: 3.07 % → 2.26 % and
    1.51 % → 1.34 % with splats that are the disc's ellipse (ism_splat.wgsl)."""
    top = cornell.bounds[1][1]
    pairs, blocked, dark, lit = transfer_errors(
        gpu, cornell, (64, 64), 60000,
        lambda p, nrm: (np.abs(nrm[:, 0]) > 0.9) & (p[:, 1] < 0.35 * top))
    print(f"{pairs} pairs low on the side walls: visible pairs' light darkened {dark:.4f}, "
          f"blocked pairs' let through {lit:.4f}")
    assert pairs > 20000 and blocked > 8000
    assert dark < 0.027 and lit < 0.02, (dark, lit)


def blocked_light_let_through(gpu, tmp_path, seed):
    """Family instance `seed` at 48×36, ISM defaults: over (receiver, VPL) pairs whose segment is
    blocked, weighted by the unshadowed transfer cos·cos/d², the share the ISM lets through (the
    leak without the reference's noise); and how many pairs were blocked."""
    scene = load_scene(scene_family.instance(seed).write(tmp_path / f"family{seed}.json"))
    r = Renderer(gpu, scene, 48, 36, "ism", RenderSettings())
    r.frame()
    _, tiles = ism_state(r)
    vi, y, n, x, nx, d, w = facing_pairs(r, 40000)
    blocked = first_hits(y, w, scene.triangles.astype(np.float64), t_min=1e-4, t_max=d)
    transfer = np.sum(n * w, 1) * -np.sum(nx * w, 1) / d**2
    vis = replay_visibility(tiles, vi, y, n, x, nx, r.settings.ism, scene_area(scene.triangles))
    leak = float((transfer * vis)[blocked].sum() / transfer[blocked].sum())
    print(f"seed {seed}: {blocked.sum()} blocked pairs of {len(d)}: ISM lets {leak:.3f} of their "
          "light through")
    return leak, int(blocked.sum())


def test_grazing_receivers_behind_a_door_jamb(gpu, tmp_path):
    """Scene family instance 13 (tools/scene_family.py): three rooms 1.2 m deep in a row 18 m
    long, 10.5 cm walls, VPLs 8-11 m from the camera's room, most receivers seen at grazing
    incidence through a door (at 64 spp the reference misses the faint light of a sunlit window
    jamb and calls part of the room unlit: against a 1024-spp reference no method leaks there,
    so the blocked pairs measure it). Measured over 638 blocked pairs: 0.131 with the normal
    offset (the lookup lifted 0.3-0.7 m sideways past the jamb), 0.027 with the receiver-plane
    test, 0.028 since texels of the receiver's own plane are left out of the filter, 0.026 with
    stratified points and the half-texel bound."""
    leak, blocked = blocked_light_let_through(gpu, tmp_path, 13)
    assert blocked > 400
    assert leak < 0.10, leak


def test_receivers_beside_a_partition_crossed_along_a_wall(gpu, tmp_path):
    """Scene family instance 12: two rooms 10.5 m long, 3.7 cm walls, a spot in the other room;
    the camera's room is lit only through the partition, along its side walls and floor at
    grazing incidence (cos 0.05-0.25 at the receiver, the partition 0.06-0.7 m in front of it,
    6-9 m from the VPLs). Measured over 17781 blocked pairs: 0.123 let through with uniform random
    points and a bound of a whole texel's footprint (the partition inside it was not seen), 0.087
    with stratified points (sample_points) and half a texel (ism_lookup.wgsl)."""
    leak, blocked = blocked_light_let_through(gpu, tmp_path, 12)
    assert blocked > 10000
    assert leak < 0.10, leak


def test_convergence_limit_equals_reference_with_visibility(gpu, cornell, cornell_ref):
    """Every RSM texel (32²) a VPL, T = 64, 8192 points per VPL, no interleave, no clamp: the
    reference's indirect light WITH y → x visibility. Measured at 48², 256 spp: relMSE 2.4e-3
    of which the reference's noise 2.1e-3, energy 0.99; against the reference without
    visibility relMSE 1.7e-2. With an infinite bias it is the RSM full gather exactly
    (relMSE < 1e-6). Defaults (256 flux-sampled VPLs, RSM 64², T = 64, 8192 points per VPL,
    4×4 interleave + blur): relMSE 8.0e-3, energy 0.97-0.99."""
    opts = dict(selection="texels", tile=64, points_per_vpl=8192, interleave=1, vpl_clamp=0.0)
    r, img = render(gpu, cornell, **opts)
    m = mask_of(r)
    ref, var = cornell_ref.indirect, cornell_ref.variance["indirect"]
    err, noise = relmse(img.indirect, ref, m), noise_relmse(var, ref, m)
    err_novis = relmse(img.indirect, cornell_ref.indirect_novis, m)
    ratio = energy_ratio(img.indirect, ref, m)
    print(f"ISM limit: relMSE {err:.2e} (noise {noise:.1e}) energy {ratio.round(3)}; "
          f"against no visibility {err_novis:.2e}")
    assert err < noise + 2e-3, (err, noise)
    assert np.all(np.abs(ratio - 1) < 0.03), ratio
    assert err_novis > 2 * err
    _, nobias = render(gpu, cornell, **{**opts, "bias": 1.0, "tile": 16, "points_per_vpl": 64})
    _, full = render(gpu, cornell, "rsm", gather="full", vpl_clamp=0.0)
    assert relmse(nobias.indirect, full.indirect, m) < 1e-6
    # default settings (256 flux-sampled VPLs, T = 32, 4×4 interleave + blur) stay close
    r2, img2 = render(gpu, cornell, rsm_size=64)
    e2 = relmse(img2.indirect, ref, m)
    print(f"ISM default: relMSE {e2:.2e}, energy {energy_ratio(img2.indirect, ref, m).round(3)}")
    assert e2 < noise + 1e-2, e2
    write_png("cornell_indirect.png", np.kron(np.concatenate(
        [tone(img2.indirect), tone(img.indirect), tone(ref), tone(cornell_ref.indirect_novis)],
        1), np.ones((4, 4, 1), np.uint8)))


def test_vpl_selection_energy_and_stability(gpu, cornell):
    """Flux-sampled VPLs carry the RSM's total flux (each the same W/N, W = Σ Φ.r + Φ.g + Φ.b); moving the spot's target by 2 mm
    moves the VPLs continuously (measured: median 1.9 mm, 95th percentile 8.5 mm; fixed random
    numbers inverted through a continuously changing CDF, no resampling)."""
    r, _ = render(gpu, cornell, rsm_size=64, vpls=256)
    vpls, _ = ism_state(r)
    flux = r.graph.read_texture("rsm.flux").astype(np.float64)
    covered = r.graph.read_texture("rsm.position")[..., 3] > 0
    a = r.views[0].texel_flux(64)  # the RSM stores flux / texel area, in a flux unit
    total = (flux[..., :3][covered].sum(0)) * a
    # importance by Φ.r + Φ.g + Φ.b: that sum is exact, each channel an estimate (measured ±1.3 %)
    assert vpls[:, 8:11].sum() == pytest.approx(total.sum(), rel=2e-3)
    assert np.allclose(vpls[:, 8:11].sum(0), total, rtol=0.03), (vpls[:, 8:11].sum(0), total)
    lum = vpls[:, 8:11].sum(1)
    assert np.allclose(lum, lum.mean(), rtol=2e-3)
    light = cornell.light
    moved = SpotLight(position=light.position, target=np.asarray(light.target) + [0.002, 0, 0],
                      intensity=light.intensity, cutoff_deg=light.cutoff_deg,
                      beam_width_deg=light.beam_width_deg)
    r.set_light(moved)
    r.frame()
    vpls2, _ = ism_state(r)
    r.set_light(light)
    shift = np.linalg.norm(vpls2[:, :3] - vpls[:, :3], axis=1)
    print(f"VPL shift for a 2 mm target move: median {np.median(shift) * 1e3:.2f} mm, "
          f"95th {np.percentile(shift, 95) * 1e3:.2f} mm")
    assert np.median(shift) < 0.005 and np.percentile(shift, 95) < 0.02


def test_light_leak_cut_against_rsm_and_vsgl(gpu):
    """scenes/light_leak.json at 64×48, RSM 64²: room B's (x > 0.05) mean indirect light over the
    reference's. Measured: RSM full gather 15.3×, VSGL 15.2×, ISM (defaults) 1.39×: the leak
    (excess over the reference) falls 36×. With the normal offset that the receiver-plane test
    replaced 1.63× (22.8×); at T = 32 with 2048 points per VPL 6.8×: the lift grew with the texel
    footprint (4/T rad) and the point radius, and a 5 cm wall is thin against them in a 4 m
    room."""
    scene = load_scene(SCENES / "light_leak.json")
    size = (64, 48)
    ref = ReferenceRenderer(gpu, scene, *size, ReferenceSettings(spp=128, seed=4)).render()
    r, rsm = render(gpu, scene, "rsm", size, rsm_size=64, gather="full")
    pos = r.graph.read_texture("gbuffer.position")
    b = mask_of(r) & (pos[..., 0] > 0.05) & (pos[..., 3] > 0)
    vs = Renderer(gpu, scene, *size, "vsgl", RenderSettings(rsm_size=64))
    vs.frame()
    _, ism = render(gpu, scene, "ism", size, rsm_size=64)
    room = {k: float(v.mean(-1)[b].mean()) for k, v in
            (("reference", ref.indirect), ("rsm", rsm.indirect), ("vsgl", vs.images().indirect),
             ("ism", ism.indirect))}
    over = {k: room[k] / room["reference"] for k in room}
    cut = (room["rsm"] - room["reference"]) / max(room["ism"] - room["reference"], 1e-9)
    print("room B / reference:", {k: round(v, 2) for k, v in over.items()}, f"leak cut {cut:.1f}×")
    assert over["rsm"] > 5 and over["vsgl"] > 5
    assert room["ism"] < 0.2 * room["rsm"] and room["ism"] < 0.2 * room["vsgl"]
    assert over["ism"] < 1.5
    write_png("light_leak_indirect.png", np.kron(np.concatenate(
        [tone(rsm.indirect, 20), tone(ism.indirect, 20), tone(ref.indirect, 20)], 1),
        np.ones((4, 4, 1), np.uint8)))


def test_cli_flags_exist():
    import argparse

    from vsgl_wgpu.core import settings as settings_mod
    p = argparse.ArgumentParser()
    settings_mod.add_arguments(p, RenderSettings)
    args = p.parse_args(["--ism-vpls", "128", "--ism-tile", "16", "--ism-interleave", "1"])
    s = settings_mod.from_arguments(args, RenderSettings).ism
    assert (s.vpls, s.tile, s.interleave) == (128, 16, 1)


def test_interleave_leaves_no_lattice_on_flat_faces(gpu, cornell):
    """The 4×4 interleave's blur reconstructs each class's sub-image bilinearly (rsm_blur.wgsl
    `tent`): taking each at its nearest cell (`box`) left a visible lattice on every face, each
    class holding 16 of the 256 VPLs. On the Cornell box's flat faces at 128² the light's RMS
    over its 9×9 mean (metrics.ripple) was 1.86× VSGL's (0.0575 against 0.0309; VSGL has no
    interleave and no VPLs), with the tent 1.39× (0.0431). ISM without the interleave: 0.0533,
    its single VPLs' flames, which the blur takes out too."""
    from vsgl_wgpu.truth.metrics import ripple

    def measured(method):
        r, img = render_method(gpu, cornell, method, (128, 128), 256)
        normal = r.graph.read_texture(r.gbuffer.normal)
        covered = r.graph.read_texture(r.gbuffer.position)[..., 3] > 0
        return ripple(img.indirect, normal, covered)

    floor, ism = measured("vsgl"), measured("ism")
    assert ism < 1.6 * floor, (ism, floor)
