"""ISM atlas passes against numpy models of their definitions: the splat (ism_splat.wgsl: every
VPL's point window, culled, projected and splatted as a disc by atomicMin) and the pull-push
(ism_pull_push.wgsl), on the Cornell box at small sizes, from the points and VPLs the GPU used;
and the point cloud those windows come from (settings.py sample_points), which covers a plane
evenly."""

import numpy as np
import pytest
from conftest import SCENES, render_method
from test_ism import EMPTY, ism_state

from vsgl_wgpu.methods.ism.settings import basis, sample_points, scene_area
from vsgl_wgpu.scene.loader import load_scene

# the model's margin on the splat's decisions (texels; world units relative to the depth): the
# GPU's f32 rounding may fall on either side of a decision this close
EPS = 1e-4


@pytest.fixture(scope="module")
def cornell():
    return load_scene(SCENES / "cornell_box.json")


def render(gpu, scene, **kw):
    opts = dict(vpls=16, points=4096, points_per_vpl=1024, interleave=1) | kw
    r, _ = render_method(gpu, scene, "ism", (16, 16), 32, **opts)
    return r


def pcg_hash(v):
    """pcg_hash of random.wgsl on uint32."""
    v = np.asarray(v, np.uint32)
    with np.errstate(over="ignore"):
        s = v * np.uint32(747796405) + np.uint32(2891336453)
        w = ((s >> ((s >> np.uint32(28)) + np.uint32(4))) ^ s) * np.uint32(277803737)
    return (w >> np.uint32(22)) ^ w


def depth_gradient(v, n, d, t):
    """ism_depth_gradient of ism_params.wgsl: ∂(distance to the plane through d·v with normal
    n)/∂(texel coordinates), per row."""
    uv = v[:, :2] / (1 + v[:, 2:3])
    s = 1 + np.sum(uv * uv, 1, keepdims=True)
    dn = (2 * s * n[:, :2] - 4 * uv * (np.sum(n[:, :2] * uv, 1, keepdims=True) + n[:, 2:3])) / s**2
    nv = np.sum(n * v, 1, keepdims=True)
    den = np.where(nv >= 0, np.maximum(nv, 1e-3), np.minimum(nv, -1e-3))
    return -d[:, None] * (2 / t) * dn / den


def plane_depth(f, t, n, h, d, reach):
    """The splat's depth in texel f (ism_splat.wgsl): its disc's plane n·p = h along the texel's
    direction, within d ± reach (d + reach where the direction never meets the plane)."""
    uv = f / t * 2 - 1
    r2 = np.sum(uv * uv, 1)
    w = np.concatenate([2 * uv, (1 - r2)[:, None]], 1) / (1 + r2)[:, None]
    den = np.sum(n * w, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(h * den > 0, np.clip(h / den, d - reach, d + reach), d + reach)


def ellipse_distance(off, e, major, minor):
    """Signed distance in texels (to first order) of offsets `off` from the boundary of the
    ellipse with semi-axis `minor` along unit `e` and `major` across it; negative inside. An
    ellipse of no width (a disc seen edge-on) holds nothing but its centre, which the caller
    adds."""
    along = np.sum(off * e, 1)
    across2 = np.maximum(np.sum(off * off, 1) - along * along, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = along * along / (minor * minor) + across2 / (major * major) - 1.0
        slope = 2.0 * np.sqrt(along * along / minor ** 4 + across2 / major ** 4)
        dist = np.where(slope > 0, g / slope, -np.inf)
    return np.where(minor > 0, dist, np.inf)


def splat_bounds(r):
    """Per level-0 texel of every tile, (N, T, T) float64: the front-most depth of the points
    whose splat ellipse surely covers it (lo) and of those that may cover it within EPS (hi);
    inf: none."""
    s = r.settings.ism
    n, t, m, p_count = s.vpl_count(r.settings.rsm_size), s.tile, s.points_per_vpl, s.points
    pr = np.float32(s.point_radius(scene_area(r.scene.triangles)))
    pts = np.frombuffer(r.graph.read_buffer("ism.points").tobytes(), np.float32)
    pts = pts.reshape(-1, 2, 4)[:, :, :3].astype(np.float64)
    vpls = np.frombuffer(r.graph.read_buffer("ism.vpls").tobytes(), np.float32).reshape(n, 16)
    windows = vpls.view(np.uint32)[:, 12]
    lo, hi = np.full((2, n, t * t), np.inf)
    for i in np.nonzero(vpls[:, 3] > 0)[0]:
        start = int(pcg_hash(windows[i] ^ pcg_hash(s.seed))) % p_count
        j = (start + np.arange(m)) % p_count
        b = basis(vpls[i, 4:7].astype(np.float64))
        local = (pts[j, 0] - vpls[i, :3]) @ b.T
        d = np.linalg.norm(local, axis=1)
        v = local / d[:, None]
        z_margin = 1e-5 * d  # f32 rounding of the projection, relative
        sure_kept = local[:, 2] >= 0.5 * pr + z_margin
        maybe_kept = local[:, 2] >= 0.5 * pr - z_margin
        nl = pts[j, 1] @ b.T
        cos_b = np.abs(np.sum(nl * v, 1))
        c = (v[:, :2] / (1 + v[:, 2:3]) * 0.5 + 0.5) * t
        # the disc's ellipse: `major` texels across, cos β × that along the depth gradient
        major = np.minimum(s.splat_scale * t * pr / (2 * d * (1 + v[:, 2])), s.splat_max)
        minor = major * cos_b
        h = np.sum(nl * local, 1)
        grad = depth_gradient(v, nl, d, t)
        slope = np.linalg.norm(grad, axis=1)
        e = np.where(slope[:, None] > 0, grad / np.maximum(slope, 1e-300)[:, None], [1.0, 0.0])
        reach = np.minimum(slope * np.maximum(minor, 0.7072) + s.splat_scale * pr, 0.5 * d)
        centre = np.floor(c)
        centre_sure = np.all(np.floor(c - EPS) == np.floor(c + EPS), 1)
        for dy in range(-int(s.splat_max) - 1, int(s.splat_max) + 2):
            for dx in range(-int(s.splat_max) - 1, int(s.splat_max) + 2):
                q = centre + [dx, dy]
                dist = ellipse_distance(q + 0.5 - c, e, major, minor)
                inside = np.all((q >= 0) & (q < t), 1)
                at_centre = (dx, dy) == (0, 0)
                sure = inside & sure_kept & ((at_centre & centre_sure) | (dist < -EPS))
                # where c lies within EPS of a texel edge the GPU's centre may be either texel
                maybe_centre = np.all((q == np.floor(c - EPS)) | (q == np.floor(c + EPS)), 1)
                maybe = inside & maybe_kept & (maybe_centre | (dist <= EPS))
                idx = (q[:, 1] * t + q[:, 0]).astype(np.int64)
                dq = plane_depth(q + 0.5, t, nl, h, d, reach)
                np.minimum.at(lo[i], idx[sure], dq[sure])
                np.minimum.at(hi[i], idx[maybe], dq[maybe])
    return lo.reshape(n, t, t), hi.reshape(n, t, t)


@pytest.mark.parametrize("tile, points", [(16, 4096), (32, 3001), (128, 4096)])
def test_splat_is_the_disc_definition(gpu, cornell, tile, points):
    """Level 0 of every tile (raw splats, no pull-push) against the splat's definition replayed
    in float64 on the GPU's own points and VPLs: a texel holds the front-most depth (within
    1e-5 relative) of the planes of the points whose disc covers it, each along the texel's own
    direction, EMPTY where none does. Decisions within
    EPS of their boundary accept either outcome. T = 128 spans 4 bands of 32 rows (the
    workgroup holds 16 KiB, 4096 words, of a tile at a time); 3001 points: windows that wrap
    around the cloud's end."""
    r = render(gpu, cornell, tile=tile, points=points, pull_levels=0)
    _, tiles = ism_state(r)
    lo, hi = splat_bounds(r)
    g = np.where(tiles == EMPTY, np.inf, tiles.view(np.float32).astype(np.float64))
    bad = ~((g >= hi * (1 - 1e-5)) & (g <= lo * (1 + 1e-5)))
    print(f"T = {tile}: {np.isfinite(lo).mean():.3f} of the texels surely covered, "
          f"{(lo != hi).mean():.4f} undecided; {bad.sum()} off the definition")
    assert np.isfinite(lo).mean() > 0.2 and (lo != hi).mean() < 0.01
    assert not bad.any(), np.argwhere(bad)[:10]


def pull_push_model(level0, levels, pull_slope, push_slope):
    """ism_pull_push.wgsl in float32, operation for operation: (N, T, T) uint32 raw splats →
    level 0 after pull-push (an empty texel on a depth edge takes the back surface's depth)."""
    t = level0.shape[1]
    f32 = np.float32

    def depth(u):
        return np.where(u == EMPTY, f32(np.nan), u.view(np.float32))

    def reach(level, slope):
        return f32(1) + f32(slope) * (f32(2**level) * f32(4) / f32(t))

    def mean_in(c, weights, lo, hi):
        """add_in's weighted mean of the depths of `c` within [lo, hi], summed in order."""
        total, wsum = np.zeros(c[0].shape, f32), np.zeros(c[0].shape, f32)
        with np.errstate(invalid="ignore"):
            for w, ck in zip(weights, c):
                d = depth(ck)
                ok = (ck != EMPTY) & (d >= lo) & (d <= hi)
                total = np.where(ok, total + f32(w) * d, total)
                wsum = np.where(ok, wsum + f32(w), wsum)
            return (total / wsum).astype(f32)

    pyramid = [level0]
    for level in range(1, levels + 1):
        fine = pyramid[-1]
        c = [fine[:, a::2, b::2] for a, b in ((0, 0), (0, 1), (1, 0), (1, 1))]
        front = np.minimum.reduce(c)
        mean = mean_in(c, (1, 1, 1, 1), f32(0), depth(front) * reach(level, pull_slope))
        pyramid.append(np.where(front == EMPTY, EMPTY, mean.view(np.uint32)))
    for level in range(levels, 0, -1):
        coarse, fine = pyramid[level], pyramid[level - 1].copy()
        size = coarse.shape[1]
        padded = np.pad(coarse, ((0, 0), (1, 1), (1, 1)), constant_values=EMPTY)
        fy, fx = np.mgrid[0:2 * size, 0:2 * size]
        py, px = fy // 2 + 1, fx // 2 + 1
        sy, sx = np.where(fy & 1, 1, -1), np.where(fx & 1, 1, -1)
        c = [padded[:, py, px], padded[:, py, px + sx], padded[:, py + sy, px],
             padded[:, py + sy, px + sx]]
        k = reach(level, pull_slope)
        f = depth(np.minimum.reduce(c))
        with np.errstate(invalid="ignore"):
            # an empty texel on a depth edge: the depths near the back-most one
            back = np.fmax.reduce([depth(ck) for ck in c])
            edge = (fine == EMPTY) & (back > f * k)
            lo = np.where(edge, (back / k).astype(f32), f32(0))
            hi = np.where(edge, back, f * k)
            interp = mean_in(c, (9, 3, 3, 1), lo, hi)
            behind = (push_slope > 0) & ~(depth(fine) <= interp * reach(level, push_slope))
        fill = (c[0] != EMPTY) & ((fine == EMPTY) | behind)
        fine[fill] = interp.view(np.uint32)[fill]
        pyramid[level - 1] = fine
    return pyramid[0]


@pytest.mark.parametrize("opts", [dict(tile=32, pull_levels=2), dict(tile=64, pull_levels=3),
                                  dict(tile=32, pull_levels=2, push_threshold=4.0)])
def test_pull_push_is_the_pyramid_definition(gpu, cornell, opts):
    """Level 0 after pull-push against ism_pull_push.wgsl's definition replayed in float32 on
    the GPU's raw splats (the same frame with pull_levels 0). The same empty texels everywhere;
    the depths bit-identical on lavapipe (IEEE f32, no fused multiply-adds: the previous
    two-dispatch pull and push agreed bit for bit too), within 4 ulp on other devices."""
    raw = ism_state(render(gpu, cornell, **{**opts, "pull_levels": 0}))[1]
    r = render(gpu, cornell, **opts)
    s = r.settings.ism
    got = ism_state(r)[1]
    want = pull_push_model(raw, s.levels, s.pull_threshold, s.push_threshold)
    filled = (raw == EMPTY) & (want != EMPTY)
    print(f"{opts}: {filled.mean():.3f} of the texels filled, {(got != want).sum()} differ")
    assert filled.mean() > 0.01
    assert np.array_equal(got == EMPTY, want == EMPTY)
    ulps = np.abs(got.astype(np.int64) - want.astype(np.int64))
    assert ulps.max() <= (0 if gpu.is_cpu else 4), ulps.max()


def test_points_cover_a_plane():
    """sample_points (no GPU): any window of M consecutive points of the cloud is an even area
    sample. On a 1 m² quad (two triangles), the share of the plane farther than a splat's radius
    (splat_scale × the equal-area disc's, √(A / (π M))) from every point of the window, against
    e^(−splat_scale²) for uniform random points (0.21 at 1.25, 0.11 at 1.5). Measured: 0.09 and
    0.02 (0.14 and 0.04 for a window that wraps past the cloud's end). Also: inside the triangles
    and area-proportional."""
    tris = np.array([[[0, 0, 0], [1, 0, 0], [1, 1, 0]], [[0, 0, 0], [1, 1, 0], [0, 1, 0]]], float)
    cloud, m = 16384, 1024
    s = sample_points(tris, cloud, seed=1)
    b = np.stack([s[:, 1].view(np.float32), s[:, 2].view(np.float32)], 1).astype(np.float64)
    assert (b >= 0).all() and (b.sum(1) <= 1).all()
    assert abs(np.mean(s[:, 0] == 0) - 0.5) < 0.01
    v = tris[s[:, 0]]
    p = ((1 - b.sum(1))[:, None] * v[:, 0] + b[:, :1] * v[:, 1] + b[:, 1:] * v[:, 2])[:, :2]
    grid = np.stack(np.meshgrid(*[np.linspace(0.005, 0.995, 100)] * 2), -1).reshape(-1, 2)
    for start, bound_125, bound_15 in ((0, 0.12, 0.035), (5000, 0.12, 0.035), (cloud - 300, 0.17, 0.06)):
        window = p[(start + np.arange(m)) % cloud]
        gap = np.sqrt(((grid[:, None] - window[None]) ** 2).sum(-1)).min(1)
        r = np.sqrt(1 / (np.pi * m))
        uncovered = [(gap > k * r).mean() for k in (1.25, 1.5)]
        print(f"window at {start}: uncovered {uncovered[0]:.3f} at 1.25, {uncovered[1]:.3f} at 1.5")
        assert uncovered[0] < bound_125 and uncovered[1] < bound_15, uncovered
