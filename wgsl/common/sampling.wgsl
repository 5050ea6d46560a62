// Importance sampling of the CONVENTIONS.md materials and of the spot's emission profile.
// Needs common/brdf.wgsl (Material, ggx_d, ggx_g1, PI) and common/spot.wgsl (spot_falloff).

// Orthonormal frame with n as the third column (Duff et al., "Building an Orthonormal Basis,
// Revisited", JCGT 6(1) 2017).
fn frame_of(n: vec3<f32>) -> mat3x3<f32> {
  let s = select(-1.0, 1.0, n.z >= 0.0);
  let a = -1.0 / (s + n.z);
  let b = n.x * n.y * a;
  return mat3x3<f32>(vec3<f32>(1.0 + s * n.x * n.x * a, s * b, -s * n.x),
                     vec3<f32>(b, s + n.y * n.y * a, -n.y), n);
}

// GGX visible normal in the local frame (z = n) for view v (Heitz, "Sampling the GGX
// Distribution of Visible Normals", JCGT 7(4) 2018, listing 1; isotropic α). Its density is
// D_v(m) = G1(v) max(0, v·m) D(m) / (n·v), with the same Smith G1 as brdf.wgsl.
fn ggx_sample_visible_normal(v: vec3<f32>, alpha: f32, u: vec2<f32>) -> vec3<f32> {
  let vh = normalize(vec3<f32>(alpha * v.x, alpha * v.y, v.z));
  let len2 = vh.x * vh.x + vh.y * vh.y;
  let t1 = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(-vh.y, vh.x, 0.0) * inverseSqrt(len2),
                  len2 > 0.0);
  let t2 = cross(vh, t1);
  let r = sqrt(u.x);
  let phi = 2.0 * PI * u.y;
  let p1 = r * cos(phi);
  let s = 0.5 * (1.0 + vh.z);
  let p2 = (1.0 - s) * sqrt(max(0.0, 1.0 - p1 * p1)) + s * r * sin(phi);
  let nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
  return normalize(vec3<f32>(alpha * nh.x, alpha * nh.y, max(1e-7, nh.z)));
}

// One-sample mixture by diffuse_weight w: cosine-weighted with probability w, else the GGX
// reflection of v about a visible normal. n faces v. The direction may fall below the horizon
// (then bsdf_pdf is 0 and the sample contributes nothing, which keeps the estimator unbiased).
fn bsdf_sample(m: Material, n: vec3<f32>, v: vec3<f32>, u: vec3<f32>) -> vec3<f32> {
  let frame = frame_of(n);
  if (u.z < m.diffuse_weight) {
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    return frame * vec3<f32>(r * cos(phi), r * sin(phi), sqrt(max(0.0, 1.0 - u.x)));
  }
  let v_local = transpose(frame) * v;
  let h = ggx_sample_visible_normal(v_local, m.alpha, u.xy);
  return frame * reflect(-v_local, h);
}

// Solid-angle density of bsdf_sample producing l:
//   w cos θ_l / π + (1 − w) D_v(h) / (4 v·h) = w cos θ_l / π + (1 − w) G1(v) D(h) / (4 n·v).
fn bsdf_pdf(m: Material, n: vec3<f32>, v: vec3<f32>, l: vec3<f32>) -> f32 {
  let n_dot_l = dot(n, l);
  let n_dot_v = dot(n, v);
  if (n_dot_l <= 0.0 || n_dot_v <= 0.0) {
    return 0.0;
  }
  var p = m.diffuse_weight * n_dot_l / PI;
  if (m.diffuse_weight < 1.0) {
    let a2 = m.alpha * m.alpha;
    let h = normalize(l + v);
    p = p + (1.0 - m.diffuse_weight) * ggx_g1(n_dot_v, a2) * ggx_d(max(dot(n, h), 0.0), a2)
          / (4.0 * n_dot_v);
  }
  return p;
}

// Spot emission sampled ∝ falloff(θ) (CONVENTIONS.md profile). With
//   F(θ) = ∫₀^θ falloff(t) sin t dt = 1 − cos θ                                    (θ ≤ β)
//        = 1 + (sin β − sin θ − (γ − θ) cos θ) / (γ − β)                           (β < θ ≤ γ)
// the density is falloff(θ) / (2π F(γ)) (2π F(γ) = Φ / I, CONVENTIONS.md's power into the cone).
fn spot_cdf(theta: f32, cutoff: f32, beam: f32) -> f32 {
  if (theta <= beam) {
    return 1.0 - cos(theta);
  }
  return 1.0 + (sin(beam) - sin(theta) - (cutoff - theta) * cos(theta)) / (cutoff - beam);
}

// Direction of emission for uniforms u: θ by inverting F (exactly inside the beam, safeguarded
// Newton on [β, γ] in the ramp, where F' = falloff · sin θ), φ uniform.
fn spot_sample(axis: vec3<f32>, cutoff: f32, beam: f32, u: vec2<f32>) -> vec3<f32> {
  let f_beam = 1.0 - cos(beam);
  let target_f = u.x * spot_cdf(cutoff, cutoff, beam);
  var cos_theta = 1.0 - target_f;
  if (target_f > f_beam) {
    var lo = beam;
    var hi = cutoff;
    var th = mix(beam, cutoff, (target_f - f_beam) / (spot_cdf(cutoff, cutoff, beam) - f_beam));
    for (var i = 0; i < 16; i++) {
      let g = spot_cdf(th, cutoff, beam) - target_f;
      if (g > 0.0) {
        hi = th;
      } else {
        lo = th;
      }
      let next = th - g / (spot_falloff(cos(th), cutoff, beam) * sin(th));
      th = select(0.5 * (lo + hi), next, next > lo && next < hi);
    }
    cos_theta = cos(th);
  }
  let sin_theta = sqrt(max(0.0, 1.0 - cos_theta * cos_theta));
  let phi = 2.0 * PI * u.y;
  return frame_of(axis) * vec3<f32>(sin_theta * cos(phi), sin_theta * sin(phi), cos_theta);
}

fn spot_pdf(w: vec3<f32>, axis: vec3<f32>, cutoff: f32, beam: f32) -> f32 {
  return spot_falloff(dot(w, axis), cutoff, beam) / (2.0 * PI * spot_cdf(cutoff, cutoff, beam));
}
