"""ISM VPL selection from the RSM (wgsl/ism/ism_vpls.wgsl): the flux CDF (row prefix sums, then the
prefix over rows) and the inversion of a fixed low-discrepancy set through it."""

from __future__ import annotations

from dataclasses import dataclass

from ...core.graph import Buffer, FrameGraph
from ...core.passes import add_compute
from ...frame.rsm import Rsm

VPL_BYTES = 64  # struct IsmVpl
ROW_TOTALS = 4096  # the CDF's second part: prefix sums of up to this many row totals


@dataclass(frozen=True)
class IsmVpls:
    vpls: Buffer  # struct IsmVpl × count
    cdf: Buffer   # the flux CDF they were sampled from: [R² row prefix sums | row totals]


def ism_vpl_passes(g: FrameGraph, frame, params, pattern, rsm: Rsm, count: int,
                   importance: bool) -> IsmVpls:
    """The `count` VPLs (struct IsmVpl), importance-sampled from the flux or one per texel."""
    r = rsm.size
    cdf = g.buffer("ism.cdf", 4 * (r * r + ROW_TOTALS))  # [R² row prefix sums | row totals]
    vpls = g.buffer("ism.vpls", VPL_BYTES * count)
    if importance:
        add_compute(g, "ism_cdf_rows", "ism/ism_vpls.wgsl", {
            "params": params, "rsm_position": rsm.position, "rsm_flux": rsm.flux, "cdf": cdf,
        }, entry_point="cdf_rows", invocations=r)
        add_compute(g, "ism_cdf_total", "ism/ism_vpls.wgsl", {"params": params, "cdf": cdf},
                    entry_point="cdf_total", invocations=1)
    add_compute(g, "ism_vpls", "ism/ism_vpls.wgsl", {
        "frame": frame, "params": params, "pattern": pattern, "rsm_position": rsm.position,
        "rsm_normal": rsm.normal, "rsm_flux": rsm.flux, "cdf": cdf, "vpls": vpls,
    }, entry_point="select_vpls", invocations=count)
    return IsmVpls(vpls, cdf)
