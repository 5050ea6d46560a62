"""Failure cases of the methods, each a small scene in scenes/ and its figure against a stated
bound (measured values in the docstrings: lavapipe, the sizes below, reference 256 spp).

- light_leak.json: RSM and VSGL have no y → x visibility, so room B (behind the wall) gets the
  light of room A's floor through the wall; ISM's imperfect shadow maps cut it.
- vpl_corner.json: VPL singularities along the creases of a corner; the d² clamp removes the
  spikes and, clamped too hard, the energy next to the creases.
- glossy_receiver.json: a near-mirror floor reflects a lit wall; sampled RSM VPLs show as
  spikes in the reflection, VSGL's Gaussian lights stay smooth.
- thin_geometry.json: 1 cm slats in a coarse RSM: their flux (the red bleed) is lost.
"""

import numpy as np
import pytest
from conftest import SCENES

from vsgl_wgpu.apps import budget
from vsgl_wgpu.frame.renderer import Renderer
from vsgl_wgpu.methods.registry import METHODS
from vsgl_wgpu.scene.loader import load_scene
from vsgl_wgpu.truth.metrics import relmse, silhouette_mask
from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

SPP = 256


class Case:
    def __init__(self, gpu, name, w, h):
        self.gpu, self.w, self.h = gpu, w, h
        self.scene = load_scene(SCENES / f"{name}.json")
        self.ref = ReferenceRenderer(gpu, self.scene, w, h, ReferenceSettings(spp=SPP, seed=2)).render()
        r = self._renderer("direct", {})
        self.pos = r.graph.read_texture("gbuffer.position")
        self.mask = silhouette_mask(self.pos, r.graph.read_texture("gbuffer.normal"))

    def _renderer(self, method, config):
        r = Renderer(self.gpu, self.scene, self.w, self.h, method, budget.render_settings(method, config))
        r.frame()
        return r

    def indirect(self, method, **config):
        return self._renderer(method, config).images().indirect


@pytest.fixture(scope="module")
def leak(gpu):
    return Case(gpu, "light_leak", 64, 48)


@pytest.fixture(scope="module")
def corner(gpu):
    return Case(gpu, "vpl_corner", 96, 72)


@pytest.fixture(scope="module")
def glossy(gpu):
    return Case(gpu, "glossy_receiver", 64, 48)


@pytest.fixture(scope="module")
def thin(gpu):
    return Case(gpu, "thin_geometry", 64, 48)


def room_b(c):
    return c.mask & (c.pos[..., 0] > 0.05) & (c.pos[..., 3] > 0)


@pytest.mark.parametrize("method", ["rsm", "vsgl"])
def test_light_leaks_through_the_wall_without_indirect_visibility(leak, method):
    """Room B's mean indirect light: measured rsm 16.8×, vsgl 14.8× the reference's; against
    the reference without y → x visibility 1.11× and 0.98× (the leak is the missing visibility,
    not an energy error). Bounds: > 5× the reference, within 25 % of the no-visibility one."""
    b = room_b(leak)
    t = leak.indirect(method, rsm_size=256).mean(-1)[b].mean()
    assert t > 5 * leak.ref.indirect.mean(-1)[b].mean()
    assert t == pytest.approx(leak.ref.indirect_novis.mean(-1)[b].mean(), rel=0.25)


@pytest.mark.skipif("ism" not in METHODS, reason="ISM not in METHODS yet")
def test_ism_cuts_the_leak(leak):
    """ISM's approximate visibility: measured room B at 6.2× the reference (0.37× RSM's leak);
    bound: at most 0.6× RSM's. Still far from the reference's 1× — see the sweep's sheet."""
    b = room_b(leak)
    ism = leak.indirect("ism", rsm_size=256).mean(-1)[b].mean()
    rsm = leak.indirect("rsm", rsm_size=256).mean(-1)[b].mean()
    assert ism < 0.6 * rsm


def near_crease(c, dist=0.08):
    """Unmasked pixels within `dist` of one of the corner's three creases (x=-1, y=0, z=-1)."""
    p = c.pos
    d = np.sort(np.stack([np.abs(p[..., 0] + 1), np.abs(p[..., 1]), np.abs(p[..., 2] + 1)], -1), -1)[..., 1]
    return c.mask & (d < dist), c.mask & (d >= dist)


def test_vpl_clamp_trades_spikes_against_energy(corner):
    """RSM full gather at R = 32 (texels ≈ 6 cm), pixels within 8 cm of a crease: brightest
    pixel / the reference's brightest there, and mean energy / the reference's.
    Measured: clamp 0: spike 1.31, energy 1.01; clamp 0.3 (default): 1.19, 1.01; clamp 3: 0.75,
    0.74 (whole image 0.98). Bounds: unclamped spikes > 1.2; the default lowers the spike and
    keeps the energy within 3 %; a hard clamp removes the spike (< 0.9) and ≥ 15 % of the
    energy near the creases, ≥ 1 % of the image's."""
    near, _ = near_crease(corner)
    r = corner.ref.indirect.mean(-1)

    def figures(clamp):
        t = corner.indirect("rsm", rsm_size=32, gather="full", vpl_clamp=clamp).mean(-1)
        return (t[near].max() / r[near].max(), t[near].mean() / r[near].mean(),
                t[corner.mask].mean() / r[corner.mask].mean())

    spike0, energy0, _ = figures(0.0)
    spike_d, energy_d, _ = figures(0.3)
    spike3, energy3, whole3 = figures(3.0)
    assert spike0 > 1.2 and abs(energy0 - 1) < 0.03
    assert spike_d < spike0 and abs(energy_d - 1) < 0.03
    assert spike3 < 0.9 and energy3 < 0.85 and whole3 < 0.99


def glossy_floor(c):
    floor = c.mask & (np.abs(c.pos[..., 1]) < 1e-3) & (c.pos[..., 3] > 0)
    r = c.ref.indirect_novis.mean(-1)
    return floor & (r > 0.2 * r[floor].max())  # the wall's reflection


def test_glossy_receiver_vpl_spikes_against_vsgl(glossy):
    """The reflection of the lit wall in the floor (reference ≥ 20 % of its peak): relMSE against
    the reference, and the 99th percentile of method/reference (spikes). Measured: RSM
    (256 samples, rotated + blur) relMSE 0.011, p99 1.35; RSM with one fixed pattern p99 4.6;
    VSGL 256 relMSE 0.0027, p99 1.29. Bounds: VSGL's relMSE < half RSM's; the fixed pattern's
    spikes p99 > 2.5, VSGL's < 1.6."""
    hot = glossy_floor(glossy)
    assert hot.sum() > 100
    r = glossy.ref.indirect_novis

    def figures(method, **kw):
        t = glossy.indirect(method, rsm_size=256, **kw)
        return relmse(t, r, hot), np.percentile(t.mean(-1)[hot] / r.mean(-1)[hot], 99)

    e_rsm, _ = figures("rsm")
    _, p99_fixed = figures("rsm", pattern="fixed")
    e_vsgl, p99_vsgl = figures("vsgl", count=256)
    assert e_vsgl < 0.5 * e_rsm
    assert p99_fixed > 2.5 and p99_vsgl < 1.6


def test_glossy_receiver_with_vsgl_visibility(glossy):
    """Nothing stands between the wall and the floor, so VSGL with ISM visibility must give the
    reflection VSGL gives without it. Measured (VSGL 256, reflection pixels, against the
    reference): before the shadow ratio and the ISM lookup's own-plane rule, with visibility
    relMSE 0.132, energy 0.88 of VSGL's, p99 of method/reference 3.18 (4×4 blotches: the
    interleave left each pixel a sixteenth of the VSGLs; the lookup's footprint bound took the
    floor's own splats seen at 17° for occluders); after: 0.0060, 0.996, 1.25 (VSGL alone
    relMSE 0.0052, p99 1.30). Bounds: relMSE < 2× VSGL's, energy within 3 % of VSGL's, p99 < 1.6
    (VSGL's own bound in test_glossy_receiver_vpl_spikes_against_vsgl)."""
    hot = glossy_floor(glossy)
    r = glossy.ref.indirect_novis
    plain = glossy.indirect("vsgl", rsm_size=256, count=256)
    seen = glossy.indirect("vsgl", rsm_size=256, count=256, visibility="ism")
    e_plain, e_seen = relmse(plain, r, hot), relmse(seen, r, hot)
    energy = seen.mean(-1)[hot].mean() / plain.mean(-1)[hot].mean()
    p99 = np.percentile(seen.mean(-1)[hot] / r.mean(-1)[hot], 99)
    p99_plain = np.percentile(plain.mean(-1)[hot] / r.mean(-1)[hot], 99)
    print(f"VSGL relMSE {e_plain:.4f} p99 {p99_plain:.2f}; with ISM visibility {e_seen:.4f}, "
          f"energy {energy:.3f}, p99 {p99:.2f}")
    assert e_seen < 2 * e_plain
    assert abs(energy - 1) < 0.03
    assert p99 < 1.6


def test_thin_geometry_in_a_coarse_rsm(thin):
    """Red bleed (R − G of the indirect light) on the floor in front of 1 cm red slats, against
    the reference without visibility. RSM full gather (every texel a VPL) measured: R = 16:
    0.06, 32: 0.36, 64: 1.18, 128: 1.00. Bounds: R = 16 loses more than half, R = 128 within
    10 %."""
    p = thin.pos
    rec = thin.mask & (np.abs(p[..., 1]) < 1e-3) & (p[..., 2] > -0.29) & (np.abs(p[..., 0]) < 0.35)

    def bleed(x):
        return (x[..., 0] - x[..., 1])[rec].mean()

    ref = bleed(thin.ref.indirect_novis)
    assert ref > 0
    coarse = bleed(thin.indirect("rsm", rsm_size=16, gather="full")) / ref
    fine = bleed(thin.indirect("rsm", rsm_size=128, gather="full")) / ref
    assert coarse < 0.5
    assert fine == pytest.approx(1.0, abs=0.1)
