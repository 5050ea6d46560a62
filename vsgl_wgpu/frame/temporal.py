"""Temporal accumulation of the indirect image (wgsl/frame/temporal.wgsl): an exponential moving
average over frames, reprojected through the camera's motion, whose blend weight follows how far
the light and the camera moved.

Why: every method's estimate jumps when the light moves a little (the RSM's polar samples slide
onto other texels, an ISM VPL crosses onto another surface, the VSGL cut takes other clusters),
while the true image hardly changes: the flicker of tools/visibility.py. Averaging over N frames
spreads each jump over them.

What it may cost is lag: the average shows the light where it was some frames ago. The blend
weight bounds that. A light that moves by δ per frame, averaged with weight a, lags by δ(1 − a)/a
< δ/a behind its place; a = max(1/N, χ/lag) with χ = δ/r keeps the lag under `lag`·r, a shift
of the lit pattern by that fraction of its own scale, well below the methods' own error
(relMSE ≥ 0.002, i.e. ≥ 4 % RMS, docs/visibility.md). The bound holds whatever N is: N only
caps the average where the motion is slower than lag/N per frame, and there a longer average
takes out more of the jumps (N = 16 → 64: the atrium's 1 cm steps at 64×48, RSM 0.13 % → 0.083 %
and ISM 0.26 % → 0.17 % change per step, tests/test_temporal.py; the lag test 5.4e-4 → 8.1e-4
of its 1.2e-3 bound). r is where the light's flux lands: the
flux-weighted mean of 1/distance over its RSM's texels, inverted (temporal.wgsl lit_motion, on
the GPU each frame, so it sees what the light sees: 13 m for a spot 14 m up in an atrium, a
few centimetres for one beside a wall). A turn of a spot or a directional light by θ radians
counts as χ = θ, a change of intensity by the relative change, and the camera's motion the same
way (its distance to its target as r), since glossy indirect light changes with the view. A
light that stands still converges to its current frame: every method is deterministic, so a
still image is the same with or without the average.

A method whose estimate depends on where the pixel grid lies (Method.pixel_grid: RSM's rotated
pattern and low-resolution pass, interleaved classes of ISM and of VSGL's visibility) changes
under a moving camera by more than the view: its pattern slides over the surfaces. For it the
camera's χ shortens the average by the receiver's glossy share only, diffuse light being the
same from every view, and the reprojected history (Catmull-Rom where its taps lie on the
pixel's plane) is clipped to the mean ± σ of the frame's own estimate over the pixel's 3 × 3
neighbours on the same surface (temporal antialiasing's variance clipping), so that what
reprojection brought from another surface or smeared cannot stay. Measured by
tools/camera_motion.py (docs/camera_motion.md: Cornell box 96², pans of 12 frames and orbits of
16 after a still start; flicker, the change against the frame that panned a whole number of
pixels earlier, shifted by them; relMSE of the last frame against the reference at its view),
following against the camera's motion shortening the average: at 1 px per frame flicker RSM
0.0100 → 0.0081, ISM 0.0093 → 0.0069, VSGL with visibility 0.0044 → 0.0023 (VSGL without it,
off the pixel grid, 0.0023: the metric's floor); at 2.5 px 0.050 → 0.029, 0.041 → 0.025, 0.026
→ 0.020; at 0.4 px 0.0140 → 0.0144, 0.0130 → 0.0103, 0.0081 → 0.0053 (the floor 0.0038).
relMSE 0.95-0.98× the single frame's for RSM and ISM, 1.00-1.01× for VSGL with visibility
(1.05× through the 2°-per-frame orbit). Following VSGL itself lowers only the metric's floor
(0.0023 → 0.0017 at 1 px) and costs 1.02-1.03× the relMSE, so `auto` does not. Clipping to a
3 × 3 neighbourhood twice as wide (stride 2) took RSM's and ISM's flicker down by another 20-30 %
and raised their relMSE by 2-4 % (RSM's orbit above its single frame's): not kept.
scenes/glossy.json, 2.5 px: ISM flicker 0.158 → 0.097, relMSE 0.0192 → 0.0142.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import wgpu

from ..core.graph import Buffer, FrameGraph, Texture
from ..core.passes import WORKGROUP, BufferRange, add_compute
from ..core.settings import setting
from ..core.shaders import struct_layout
from ..scene.loader import Camera, DirectionalLight, SpotLight
from .gbuffer import GBuffer
from .rsm import Rsm

PARAMS_LAYOUT = struct_layout("frame/temporal.wgsl", "TemporalParams")
MOTION_LAYOUT = struct_layout("frame/temporal.wgsl", "ViewMotion")
VIEW_MOTION_BYTES = MOTION_LAYOUT.size


@dataclass(frozen=True)
class TemporalSettings:
    frames: int = setting(64, "temporal: the indirect image is an average of up to this many "
                          "frames, reprojected through camera motion (1: off)", 1, 256)
    lag: float = setting(0.02, "temporal: the average may show a moving light (or camera) at "
                         "most this fraction of its distance to what it lights behind its place; "
                         "faster motion shortens the average", 0.0, 1.0)
    follow_camera: str = setting("auto", "temporal: under a moving camera diffuse pixels keep "
                                 "their reprojected average, clipped to the frame's range: "
                                 "'auto' for methods whose estimate depends on the pixel grid "
                                 "(rotated patterns, interleaving), 'on', or 'off' (the camera's "
                                 "motion shortens every pixel's average)",
                                 choices=("auto", "on", "off"))

    def follows(self, pixel_grid: bool) -> bool:
        return {"on": True, "off": False}.get(self.follow_camera, pixel_grid)


VIEW_MOTION_STRIDE = 256  # one ViewMotion record per light view, at WebGPU's offset alignment


@dataclass(frozen=True)
class TemporalInputs:
    """What the host and the light views give the average each frame."""

    params: wgpu.GPUBuffer  # TemporalParams (uniform), written by the host
    motion: Buffer  # ViewMotion per light view, VIEW_MOTION_STRIDE apart; host and lit_motion
    light_weight: Buffer  # the largest χ/lag of the frame's light views (lit_motion)
    # the workgroup counts (at byte 4) of accumulate_still and accumulate_moving, written by the
    # host (dispatch_args): one of the two gets zero workgroups each frame
    still_dispatch: Buffer
    moving_dispatch: Buffer


@dataclass(frozen=True)
class Temporal:
    inputs: TemporalInputs
    filtered: Texture  # rgba32float: the averaged indirect light, w = frames it holds


def temporal_inputs(g: FrameGraph, views: int) -> TemporalInputs:
    params = g.device.create_buffer(label="temporal.params", size=PARAMS_LAYOUT.size,
                                    usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
    return TemporalInputs(params, g.buffer("temporal.motion", VIEW_MOTION_STRIDE * views),
                          g.buffer("temporal.light_weight", 4),
                          g.buffer("temporal.still_dispatch", 16, indirect=True),
                          g.buffer("temporal.moving_dispatch", 16, indirect=True))


def lit_motion_pass(g: FrameGraph, frame, rsm: Rsm, t: TemporalInputs, view: int) -> None:
    """After light view `view`'s RSM: its χ into the frame's light weight (the first view
    zeroes it)."""
    add_compute(g, "temporal_lit_motion", "frame/temporal.wgsl", {
        "frame": frame, "rsm_position": rsm.position, "rsm_flux": rsm.flux,
        "view_motion": BufferRange(t.motion, view * VIEW_MOTION_STRIDE, VIEW_MOTION_BYTES),
        "light_weight_out": t.light_weight,
    }, entry_point="lit_motion", workgroups=(1, 1, 1),
        clear=(t.light_weight,) if view == 0 else ())


def temporal_pass(g: FrameGraph, frame, t: TemporalInputs, gbuffer: GBuffer,
                  indirect: Texture) -> Temporal:
    size = indirect.size
    filtered = g.texture("temporal.filtered", "rgba32float", size)
    # written by `keep` at the end of the frame, read by the accumulate entries in the next one
    history = g.texture("temporal.history", "rgba32float", size, history=True)
    history_position = g.texture("temporal.history_position", "rgba32float", size, history=True)
    bindings = {
        "frame": frame, "params": t.params, "light_weight": t.light_weight,
        "indirect_in": indirect, "gbuffer_position": gbuffer.position, "history_in": history,
        "history_position": history_position, "filtered_out": filtered,
    }
    # one of the two runs (dispatch_args): a still camera's pass without the moving one's code
    add_compute(g, "temporal", "frame/temporal.wgsl", bindings, entry_point="accumulate_still",
                indirect=t.still_dispatch)
    add_compute(g, "temporal_moving", "frame/temporal.wgsl",
                {**bindings, "gbuffer_normal": gbuffer.normal},
                entry_point="accumulate_moving", indirect=t.moving_dispatch)
    add_compute(g, "temporal_keep", "frame/temporal.wgsl", {
        "filtered_in": filtered, "gbuffer_position": gbuffer.position, "history_out": history,
        "history_position_out": history_position,
    }, entry_point="keep", size=size)
    return Temporal(t, filtered)


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    c = float(np.dot(a, b) / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-30))
    return math.acos(min(max(c, -1.0), 1.0))


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return float(np.abs(a - b).max() / max(np.abs(a).max(), np.abs(b).max(), 1e-30))


def light_motion(before, after) -> tuple[float, float]:
    """(δ, θ) of a light that changed from `before` to `after` (same type): how far it moved
    (world units; a directional light 0) and how far it turned (radians) or changed its
    intensity (relative), whichever is more."""
    theta = _relative(getattr(before, "intensity", getattr(before, "irradiance", 0.0)),
                      getattr(after, "intensity", getattr(after, "irradiance", 0.0)))
    if isinstance(after, DirectionalLight):
        return 0.0, max(theta, _angle(before.direction, after.direction))
    delta = float(np.linalg.norm(after.position - before.position))
    if isinstance(after, SpotLight):
        theta = max(theta, _angle(before.axis, after.axis),
                    math.radians(abs(after.cutoff_deg - before.cutoff_deg)),
                    math.radians(abs(after.beam_width_deg - before.beam_width_deg)))
    return delta, theta


def camera_motion(before: Camera, after: Camera) -> float:
    r = max(float(np.linalg.norm(after.target - after.eye)), 1e-30)
    return max(float(np.linalg.norm(after.eye - before.eye)) / r,
               _angle(before.target - before.eye, after.target - after.eye),
               _angle(before.up, after.up),
               math.radians(abs(after.fov_y_deg - before.fov_y_deg)))


def over_lag(s: TemporalSettings, motion: float) -> float:
    """motion / lag, as float32 takes it (any motion is a reset at lag 0)."""
    if motion <= 0:
        return 0.0
    return min(motion / s.lag, 1e30) if s.lag > 0 else 1e30


def blend_weight(s: TemporalSettings, chi: float) -> float:
    """The smallest blend weight a for motion χ: 1/frames while nothing moves, χ/lag under
    motion, 1 (this frame alone) from χ = lag on (the shader's rule, for the host's part)."""
    if s.frames <= 1:
        return 1.0
    return min(max(1.0 / s.frames, over_lag(s, chi)), 1.0)


def pack_params(s: TemporalSettings, alpha: float, prev_view_proj: np.ndarray,
                follow_camera: bool, out: np.ndarray) -> np.ndarray:
    """`follow_camera`: the method's estimate depends on the pixel grid (Method.pixel_grid)."""
    return PARAMS_LAYOUT.pack({"prev_view_proj": prev_view_proj, "alpha": alpha,
                               "max_frames": float(s.frames),
                               "follow_camera": int(follow_camera)}, out=out)


def dispatch_args(size: tuple[int, int], camera_still: bool) -> tuple[np.ndarray, np.ndarray]:
    """The indirect-dispatch words of accumulate_still and accumulate_moving (8 × 8 workgroups
    over the image; the counts at byte 4): the one for the camera's state covers `size`, the
    other is empty."""
    covering = np.array([0, -(-size[0] // WORKGROUP), -(-size[1] // WORKGROUP), 1], np.uint32)
    empty = np.zeros(4, np.uint32)
    return (covering, empty) if camera_still else (empty, covering)
