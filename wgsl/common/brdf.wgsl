// Materials of CONVENTIONS.md: Lambert, and GGX with F = 1 and separable Smith G1, mixed by
// diffuse_weight. Two-sided: callers pass the face normal flipped toward the viewer.

const PI: f32 = 3.14159265358979;

struct Material {
  albedo: vec3<f32>,
  alpha: f32,           // GGX α; 0 for Lambertian
  diffuse_weight: f32,  // f = w·albedo/π + (1 − w)·GGX
  tex_offset: u32,      // albedo texture (common/texture.wgsl): first word in `surface`,
  tex_width: u32,       // its level-0 size; 0: untextured, albedo is the constant
  tex_height: u32,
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

// Smooth shading (CONVENTIONS.md, "normals": "vertex"): the interpolated normal ns, normalised
// and flipped to the side of the geometric normal ng that faces w. On flat meshes ns = ng.
fn smooth_toward(ns: vec3<f32>, ng: vec3<f32>, w: vec3<f32>) -> vec3<f32> {
  let g = face_toward(ng, w);
  let len = length(ns);
  if (!(len > 1e-6)) {  // opposite corner normals can cancel: fall back to the face
    return g;
  }
  let n = ns / len;
  return select(-n, n, dot(n, g) >= 0.0);
}
