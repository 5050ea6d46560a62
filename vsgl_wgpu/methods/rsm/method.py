"""RSM gather (Dachsbacher & Stamminger 2005): polar-pattern samples of the RSM's VPLs on a
low-resolution grid, screen-space interpolation and refinement of the pixels it cannot fill."""

from __future__ import annotations

from ...core.device import check_loop_iterations
from ...core.graph import FrameGraph, Texture
from ..base import FrameInputs, Method, storage
from .rsm_blur import rsm_blur_pass
from .rsm_gather import rsm_gather_pass, rsm_refine_pass
from .rsm_interpolate import rsm_interpolate_pass
from .settings import RsmSettings

_R = 256  # the sweep's RSM size


def build_rsm(g: FrameGraph, inp: FrameInputs, s: RsmSettings) -> Texture:
    r, gb = inp.rsm.size, inp.gbuffer
    params = storage(inp.device, "rsm.params", s.params_bytes())
    pattern = storage(inp.device, "rsm.pattern", s.pattern_array(r))
    if s.gather == "full":
        check_loop_iterations(inp.loop_cap, r + r * -(-r // 4),  # 4 VPLs per iteration
                              f"the full RSM gather at RSM {r}²",
                              "use --rsm-size 256 or less, or --rsm-gather sampled")
        return rsm_gather_pass(g, inp.frame, params, pattern, gb, inp.rsm, gb.size, full=True)
    w, h = gb.size
    grid = (-(-w // s.k), -(-h // s.k)) if s.k > 1 else (w, h)
    out = rsm_gather_pass(g, inp.frame, params, pattern, gb, inp.rsm, grid, full=False)
    if s.rotated:
        out = rsm_blur_pass(g, inp.frame, params, gb, out)
    if s.k > 1:
        interp = rsm_interpolate_pass(g, inp.frame, params, gb, out)
        rsm_refine_pass(g, inp.frame, params, pattern, gb, inp.rsm, interp.indirect,
                        interp.refine_list)
        out = interp.indirect
    return out


METHOD = Method("rsm", "RSM gather (Dachsbacher & Stamminger 2005)", build_rsm, RsmSettings,
                pixel_grid=lambda s: s.rotated or s.k > 1,
                sweep=tuple(
                    [{"rsm_size": _R, "samples": n, "low_factor": k}
                     for n in (32, 64, 128, 256, 512) for k in (4, 2, 1)]
                    + [{"rsm_size": _R, "samples": n, "low_factor": 2, "pattern": "fixed"}
                       for n in (64, 256)]
                    + [{"rsm_size": r, "samples": 256, "low_factor": 2} for r in (128, 512)]
                    + [{"rsm_size": 64, "gather": "full"}]),  # the convergence limit, coarse map
                sweep_quick=tuple({"rsm_size": _R, "samples": n, "low_factor": k}
                                  for n, k in ((32, 4), (64, 2), (256, 2), (256, 1))),
                temporal=({"rsm_size": _R}, {"rsm_size": _R, "samples": 64, "pattern": "fixed"}),
                colour="#1f77b4")
