"""RSM gather: its convergence limit against the reference, the sampled gather's convergence to
that limit, and screen-space interpolation's error against the work it skips."""

import numpy as np
import pytest
from conftest import SCENES, mask_of, render_method

from vsgl_wgpu.scene.loader import load_scene
from vsgl_wgpu.truth.metrics import energy_ratio, noise_relmse, relmse
from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

SIZE = 48


@pytest.fixture(scope="module")
def cornell():
    return load_scene(SCENES / "cornell_box.json")


@pytest.fixture(scope="module")
def reference(gpu, cornell):
    return ReferenceRenderer(gpu, cornell, SIZE, SIZE, ReferenceSettings(spp=256, seed=3)).render()


def render_rsm(gpu, scene, rsm_size=128, size=SIZE, **rsm):
    return render_method(gpu, scene, "rsm", (size, size), rsm_size, **rsm)


def test_full_gather_equals_reference_without_indirect_visibility(gpu, cornell, reference):
    """Every RSM texel a VPL, no clamp: one-bounce light without y→x visibility."""
    r, img = render_rsm(gpu, cornell, gather="full", vpl_clamp=0.0)
    m = mask_of(r)
    ref, var = reference.indirect_novis, reference.variance["indirect_novis"]
    noise = noise_relmse(var, ref, m)
    err = relmse(img.indirect, ref, m)
    # measured at 64², 1024 spp: relMSE 4.93e-4 of which the reference's noise 4.85e-4; energy
    # within 0.1 % at RSM 128² (RSM discretisation). Allow the noise, a 5e-4 bias and 1.5 %.
    assert err <= noise * 1.5 + 5e-4, (err, noise)
    ratio = energy_ratio(img.indirect, ref, m)
    sigma = np.sqrt(var[m].reshape(-1, 3).sum(0)) / ref[m].reshape(-1, 3).sum(0)
    assert np.all(np.abs(ratio - 1) <= 0.015 + 4 * sigma), ratio
    # and the indirect light really is there (and larger than the visibility-aware one)
    assert img.indirect.mean() > 0.1 * img.direct.mean()
    assert reference.indirect[m].mean() < ref[m].mean()


def test_sampled_gather_converges_to_full_gather(gpu, cornell):
    _, full = render_rsm(gpu, cornell, gather="full", vpl_clamp=0.0, rsm_size=64)
    errors = []
    for n in (16, 64, 256, 1024):
        # radius 1.5 map widths: the disc covers the whole map from any pixel
        _, img = render_rsm(gpu, cornell, gather="sampled", samples=n, radius=1.5,
                            low_factor=1, vpl_clamp=0.0, rsm_size=64, pattern="fixed")
        errors.append(relmse(img.indirect, full.indirect))
    assert all(b < a for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] < 0.05 * errors[0], errors


def test_paper_weights_do_not_converge(gpu, cornell):
    """The published ξ1² weights over-weight the rim of the disc: at 1024 samples over the whole
    map they stay further from the full gather than the unbiased ξ1 weights."""
    _, full = render_rsm(gpu, cornell, gather="full", vpl_clamp=0.0, rsm_size=64)
    err = {}
    for w in ("unbiased", "paper"):
        _, img = render_rsm(gpu, cornell, samples=1024, radius=1.5, low_factor=1,
                            vpl_clamp=0.0, rsm_size=64, weights=w, pattern="fixed")
        err[w] = relmse(img.indirect, full.indirect)
    assert err["paper"] > 3 * err["unbiased"], err


def test_interpolation_error_and_skipped_work(gpu, cornell):
    """Interpolation from a W/4 × H/4 gather adds < 2e-3 relMSE against the converged image
    (measured: 1.2e-3 without, 2.2e-3 with, at 1024 samples) while evaluating < 45 % of the
    pixels' gathers (measured: 31 %: the 1/16 grid plus 25 % refined)."""
    size, opts = 96, dict(samples=1024, radius=1.5, pattern="fixed")
    _, full = render_rsm(gpu, cornell, size=size, gather="full")
    _, exact = render_rsm(gpu, cornell, size=size, low_factor=1, **opts)
    r, img = render_rsm(gpu, cornell, size=size, low_factor=4, **opts)
    refined = r.graph.read_texture("rsm_gather.refined")[..., 0] > 0
    count = int(np.frombuffer(r.graph.read_buffer("rsm_gather.refine_list")[:4].tobytes(), np.uint32)[0])
    assert count == refined.sum()
    covered = r.graph.read_texture("gbuffer.position")[..., 3] > 0
    fraction = refined.sum() / covered.sum()
    # gathers done / gathers without interpolation: the low-res grid plus refined pixels
    work = ((size // 4) ** 2 + count) / covered.sum()
    assert fraction < 0.35 and work < 0.45, (fraction, work)
    base = relmse(exact.indirect, full.indirect, covered)
    err = relmse(img.indirect, full.indirect, covered)
    assert err < base + 2e-3, (err, base)
    # refined pixels were evaluated, not interpolated: there the images agree exactly
    assert np.allclose(img.indirect[refined], exact.indirect[refined], rtol=1e-5, atol=1e-7)
