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

from vsgl_wgpu.scene.loader import load_scene  # noqa: E402
from vsgl_wgpu.truth.metrics import contact_band  # noqa: E402


@pytest.fixture(scope="module")
def measured(gpu):
    scene = load_scene(Path(__file__).resolve().parent.parent / "scenes" / "cornell_box.json")
    out, band, _ = contacts.measure(gpu, scene, 96, 256, 4)
    print("contacts (band, outside):", {k: tuple(round(x, 4) for x in v) for k, v in out.items()})
    return out, band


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
    (0.0016); with stratified points (ism/settings.py sample_points) 0.0082 (0.0015)."""
    (band, outside) = measured[0]["ism"]
    assert band < 0.0084 and outside < 0.0020, (band, outside)


def test_vsgl_visibility_at_contacts(measured):
    """Measured: before the blur's class filling 0.0078 (outside 0.0033), after 0.0072 (0.0031);
    since the shadow ratio (vsgl_shadow_ratio.wgsl: the classes' visibility is blurred, not
    their light) 0.0032 (0.0010); with stratified points 0.0030 (0.0009)."""
    (band, outside) = measured[0]["vsgl+ism"]
    assert band < 0.0045 and outside < 0.0016, (band, outside)


def test_vsgl_at_contacts(measured):
    """The paper's VSGL (no interleave, so no blur) against the reference without visibility:
    measured 0.0028 (outside 0.0014) before and after; 0.0017 (0.0005) since the clusters'
    second moments (the cut's flatness test, the VSGL's plane)."""
    (band, outside) = measured[0]["vsgl"]
    assert band < 0.0035 and outside < 0.0018, (band, outside)
