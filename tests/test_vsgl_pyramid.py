"""The RSM mip pyramid (rsm_mips.wgsl) against a numpy reduction of its leaves, and the VSGL cut
(vsgl_build.wgsl: cut_mark, cut_scan, cut_build) against its definition evaluated in numpy on the
pyramid read back: acceptable with no acceptable ancestor, in cluster-index order."""

import numpy as np
import pytest
from conftest import SCENES, render_method

from vsgl_wgpu.methods.vsgl.rsm_mips import CLUSTER, mip_levels
from vsgl_wgpu.methods.vsgl.vsgl_build import ABOVE_CUT, NOT_IN_CUT, VSGL
from vsgl_wgpu.scene.loader import load_scene


def field(layout, name: str, n: int = 1):
    """A struct field's words (cluster.wgsl, vsgl.wgsl): an index, or a slice for a vector."""
    i = layout.offset(name) // 4
    return i if n == 1 else slice(i, i + n)


FLUX_D, FLUX_G = field(CLUSTER, "flux_diffuse", 3), field(CLUSTER, "flux_glossy", 3)
SUM_WN, SUM_WGN = field(CLUSTER, "sum_wn", 3), [field(CLUSTER, f"sum_wgn_{k}") for k in "xyz"]
SUM_WY, SUM_WYY = field(CLUSTER, "sum_wy", 3), field(CLUSTER, "sum_wyy", 3)
SUM_WYY_XY, SUM_WYY_YZ, SUM_WYY_ZX = (field(CLUSTER, f"sum_wyy_{k}") for k in ("xy", "yz", "zx"))
VSGL_ID = field(VSGL, "id")
COHERENT = np.float32(0.95)  # vsgl_build.wgsl
FLAT = 0.1


def weights(c: np.ndarray):
    """S_w and Σ w n of each cluster (cluster.wgsl cluster_w: the fluxes' r + g + b, in float32
    as the GPU sums them)."""
    w = (c[:, FLUX_D].sum(1, dtype=np.float32) + c[:, FLUX_G].sum(1, dtype=np.float32))
    return w, c[:, SUM_WN].astype(np.float64) + c[:, SUM_WGN].astype(np.float64)


def levels_of(flat: np.ndarray, r: int) -> list[np.ndarray]:
    """A per-cluster array of the pyramid split into its levels, each (n, n, ...)."""
    out, offset = [], 0
    for lvl in range(mip_levels(r)):
        n = r >> lvl
        out.append(flat[offset: offset + n * n].reshape(n, n, *flat.shape[1:]))
        offset += n * n
    return out


def rsm_size(clusters: np.ndarray) -> int:
    """R from the pyramid's R² + R²/4 + ... + 1 = (4R² − 1)/3 clusters."""
    return int(round(np.sqrt((3 * len(clusters) + 1) / 4)))


def quad_sum(c: np.ndarray) -> np.ndarray:
    """Each 2×2 block's clusters summed in the pyramid's order, ((c00 + c10) + c01) + c11."""
    return ((c[0::2, 0::2] + c[0::2, 1::2]) + c[1::2, 0::2]) + c[1::2, 1::2]


def pyramids(r):
    """(clusters (N, words) float32, cut (N,) uint32 slots, VSGL ids, VSGL count) per light view."""
    names = sorted(n for n in r.graph.buffers if n.startswith("rsm.clusters"))
    for name in names:
        suffix = name[len("rsm.clusters"):]
        cut = np.frombuffer(r.graph.read_buffer("vsgl.cut" + suffix).tobytes(), np.uint32)
        lights = np.frombuffer(r.graph.read_buffer("vsgl.lights" + suffix).tobytes(), np.uint32)
        clusters = np.frombuffer(r.graph.read_buffer(name).tobytes(), np.float32).reshape(
            -1, CLUSTER.size // 4)
        yield clusters, cut[4:], lights.reshape(-1, VSGL.size // 4)[:, VSGL_ID], int(cut[0])


CASES = [("cornell_box", 64, 64, "cosine"), ("two_lights", 64, 256, "cosine"),
         ("glossy", 128, 1024, "sg")]


@pytest.fixture(scope="module", params=CASES, ids=[c[0] for c in CASES])
def frame(gpu, request):
    name, rsm, count, lobes = request.param
    r, _ = render_method(gpu, load_scene(SCENES / f"{name}.json"), "vsgl", (16, 16), rsm,
                         count=count, lobes=lobes)
    return r, count


def test_pyramid_is_the_sum_of_its_leaves(frame):
    """Every level equals the 2×2 sums of the level below, all the way from the leaves, as numpy
    sums them in float32 in the same order (measured: bit for bit on lavapipe; the bound allows
    a driver that flushes denormals), and a float64 sum of the leaves within float32's
    summation bound (levels × 2⁻²⁴ × the sum of the magnitudes)."""
    r, _ = frame
    for clusters, *_ in pyramids(r):
        levels = levels_of(clusters, rsm_size(clusters))  # its padding sums zeros
        leaves = levels[0]
        assert np.count_nonzero(weights(clusters[: rsm_size(clusters) ** 2])[0] > 0) > 100
        ours, exact, magnitude = leaves, leaves.astype(np.float64), np.abs(leaves.astype(np.float64))
        for lvl in range(1, len(levels)):
            ours, exact, magnitude = quad_sum(ours), quad_sum(exact), quad_sum(magnitude)
            np.testing.assert_allclose(levels[lvl], ours, rtol=1e-6,
                                       atol=1e-7 * np.abs(ours).max(), err_msg=f"level {lvl}")
            bound = 2 * lvl * 2.0**-24 * magnitude + 1e-37
            assert np.all(np.abs(levels[lvl] - exact) <= bound), f"level {lvl}"


def _flat(c: np.ndarray):
    """vsgl_build.wgsl `flat` in float64: the VPLs' spread along their mean normal at most FLAT/2
    of the trace of their covariance; and where that is within float32 rounding of the bound
    (the GPU's spread cancels against (n·μ)², ~|y|² × 2⁻²⁴)."""
    w, wn = weights(c)
    c, w = c.astype(np.float64), w.astype(np.float64)
    n = wn / np.maximum(np.linalg.norm(wn, axis=1), 1e-300)[:, None]
    rw = 1 / np.where(w > 0, w, 1)
    mu = c[:, SUM_WY] * rw[:, None]
    s = np.zeros((len(c), 3, 3))
    s[:, [0, 1, 2], [0, 1, 2]] = c[:, SUM_WYY]
    s[:, 0, 1] = s[:, 1, 0] = c[:, SUM_WYY_XY]
    s[:, 1, 2] = s[:, 2, 1] = c[:, SUM_WYY_YZ]
    s[:, 2, 0] = s[:, 0, 2] = c[:, SUM_WYY_ZX]
    raw = np.einsum("ni,nij,nj->n", n, s, n) * rw
    along = raw - np.einsum("ni,ni->n", n, mu) ** 2
    trace = c[:, SUM_WYY].sum(1) * rw - np.einsum("ni,ni->n", mu, mu)
    bound = FLAT * 0.5 * trace
    flat = (w <= 0) | (along <= bound)
    near = (w > 0) & (np.abs(along - bound) <= 1e-6 * (raw + c[:, SUM_WYY].sum(1) * rw))
    return flat, near


def test_cut_is_its_definition(frame):
    """In the cut: lit, acceptable (a leaf; or at most T = 2 S_w(root)/N of the flux with every
    VPL's normal within COHERENT of their mean and the VPLs about one plane, or at most T/8), no
    acceptable ancestor; ABOVE_CUT: no acceptable cluster on the path to the root; slots
    coarsest first (vsgl_build.wgsl cut_build), each VSGL the cluster of its slot. Decisions within 1e-5 of a bound may go either way (the GPU's length
    and numpy's differ in the last bit)."""
    r, count = frame
    for clusters, slots, ids, n_lights in pyramids(r):
        size = rsm_size(clusters)
        w, wn = weights(clusters)
        threshold = np.float32(2) * w[-1] / np.float32(count)
        spread = np.linalg.norm(wn, axis=1)
        aligned = (w <= 0) | (spread >= COHERENT * w)
        ties = (w > 0) & (np.abs(spread - COHERENT * w) <= 1e-5 * w)
        ties |= (np.abs(w - threshold) <= 1e-5 * threshold)
        ties |= (np.abs(8 * w - threshold) <= 1e-5 * threshold)
        flat, near = _flat(clusters)
        is_leaf = np.arange(len(w)) < size * size
        ties |= near & aligned & ~is_leaf
        acceptable = is_leaf | ((w <= threshold) & ((aligned & flat) | (w <= threshold / 8)))
        # an acceptable ancestor, level by level from the top
        acc = levels_of(acceptable, size)
        above = [np.zeros_like(a) for a in acc]
        for lvl in range(len(acc) - 2, -1, -1):
            parent = acc[lvl + 1] | above[lvl + 1]
            above[lvl] = np.repeat(np.repeat(parent, 2, 0), 2, 1)
        covered = np.concatenate([a.reshape(-1) for a in above])
        in_cut = (w > 0) & acceptable & ~covered
        gpu_in = slots < ABOVE_CUT
        assert np.count_nonzero(ties) < len(w) // 100
        assert not np.any((gpu_in != in_cut) & ~ties), np.nonzero(gpu_in != in_cut)
        assert n_lights == np.count_nonzero(gpu_in) and n_lights > count // 2
        members = np.nonzero(gpu_in)[0]
        # coarsest first: the reverse of cluster-index order, whose levels run from the leaves up
        assert np.array_equal(slots[members], np.arange(n_lights)[::-1])
        assert np.array_equal(ids[:n_lights], members[::-1])
        open_path = ~acceptable & ~covered
        assert not np.any(((slots == ABOVE_CUT) != open_path) & ~ties)
        assert np.all((slots == NOT_IN_CUT) == ~gpu_in & (slots != ABOVE_CUT))
