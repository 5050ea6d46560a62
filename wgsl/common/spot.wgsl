// The spot light of CONVENTIONS.md: a point light with a profile linear in the angle.

// falloff(θ): 1 inside the beam, (γ − θ)/(γ − β) between beam and cutoff, 0 outside.
fn spot_falloff(cos_theta: f32, cutoff: f32, beam: f32) -> f32 {
  let theta = acos(clamp(cos_theta, -1.0, 1.0));
  return clamp((cutoff - theta) / (cutoff - beam), 0.0, 1.0);
}

// Radiant intensity I(ω) [W/sr] toward world point p.
fn spot_intensity(p: vec3<f32>, light_pos: vec3<f32>, axis: vec3<f32>, intensity: vec3<f32>,
                  cone: vec4<f32>) -> vec3<f32> {
  let w = normalize(p - light_pos);
  return intensity * spot_falloff(dot(w, axis), cone.x, cone.y);
}
