// Materials of CONVENTIONS.md: Lambert, and GGX with F = 1 and separable Smith G1, mixed by
// diffuse_weight. Two-sided: callers pass the face normal flipped toward the viewer.

const PI: f32 = 3.14159265358979;

struct Material {
  albedo: vec3<f32>,
  alpha: f32,           // GGX α; 0 for Lambertian
  diffuse_weight: f32,  // f = w·albedo/π + (1 − w)·GGX
  _pad0: f32,
  _pad1: f32,
  _pad2: f32,
}

fn ggx_d(n_dot_h: f32, a2: f32) -> f32 {
  let t = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
  return a2 / (PI * t * t);
}

// Smith G1 = 2 / (1 + sqrt(1 + α² tan²θ)), written with cos θ to avoid the tangent.
fn ggx_g1(n_dot_w: f32, a2: f32) -> f32 {
  let c2 = max(n_dot_w * n_dot_w, 1e-12);
  return 2.0 / (1.0 + sqrt(1.0 + a2 * (1.0 - c2) / c2));
}

// f(l, v) with n the shading normal already facing v; zero below either horizon.
fn brdf_eval(m: Material, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
  let n_dot_l = dot(n, l);
  let n_dot_v = dot(n, v);
  if (n_dot_l <= 0.0 || n_dot_v <= 0.0) {
    return vec3<f32>(0.0);
  }
  var f = m.diffuse_weight / PI;
  if (m.diffuse_weight < 1.0) {
    let a2 = m.alpha * m.alpha;
    let h = normalize(l + v);
    let spec = ggx_d(max(dot(n, h), 0.0), a2) * ggx_g1(n_dot_l, a2) * ggx_g1(n_dot_v, a2)
             / (4.0 * n_dot_l * n_dot_v);
    f = f + (1.0 - m.diffuse_weight) * spec;
  }
  return m.albedo * f;
}

// The face normal flipped toward direction w (two-sided shading).
fn face_toward(n: vec3<f32>, w: vec3<f32>) -> vec3<f32> {
  return select(-n, n, dot(n, w) >= 0.0);
}
