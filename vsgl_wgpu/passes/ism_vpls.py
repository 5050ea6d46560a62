"""ISM VPL selection from the RSM (wgsl/ism_vpls.wgsl): the flux CDF (row prefix sums, then the
prefix over rows) and the inversion of a fixed low-discrepancy set through it."""

from __future__ import annotations

import wgpu

from ..graph import BufferSpec
from ..resources import ISM_CDF, RSM_FLUX, RSM_NORMAL, RSM_POSITION
from .base import ComputePass


def ism_vpl_passes(frame, params: wgpu.GPUBuffer, pattern: wgpu.GPUBuffer, vpls: BufferSpec,
                   rsm_size: int, count: int, importance: bool) -> list[ComputePass]:
    def make(name, entry, invocations):
        return ComputePass(
            name=name, shader="ism_vpls.wgsl", entry_point=entry, frame=frame,
            buffers=(params, pattern), reads=(RSM_POSITION, RSM_NORMAL, RSM_FLUX),
            writes=(ISM_CDF, vpls), invocations=invocations,
        )

    # every pass binds (and declares written) the CDF and the VPLs: one binding order
    passes = []
    if importance:
        passes += [make("ism_cdf_rows", "cdf_rows", rsm_size),
                   make("ism_cdf_total", "cdf_total", 1)]
    passes.append(make("ism_vpls", "select_vpls", count))
    return passes
