// The spot light of CONVENTIONS.md: a point light with a profile linear in the angle.

// falloff(θ): 1 inside the beam, (γ − θ)/(γ − β) between beam and cutoff, 0 outside.
// θ by atan2(sin, cos): lavapipe's acos() is off by up to 1.6e-4 rad (biased, mean −2.5e-5),
// atan2 by 3e-6 (measured with vsgl_wgpu/core/kernel.py against numpy, 2000 angles in 0–89°).
fn spot_falloff(cos_theta: f32, cutoff: f32, beam: f32) -> f32 {
  let c = clamp(cos_theta, -1.0, 1.0);
  let theta = atan2(sqrt(max(1.0 - c * c, 0.0)), c);
  return clamp((cutoff - theta) / (cutoff - beam), 0.0, 1.0);
}
