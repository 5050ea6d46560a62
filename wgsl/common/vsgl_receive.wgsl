// A VSGL's light at a receiver (Tokuyoshi 2015), shared by the VSGL shading kernels
// (vsgl_shade.wgsl, vsgl_shade_visible.wgsl). Reads the including shader's `frame`, `params:
// VsglParams` and G-buffer textures (gbuffer_position, gbuffer_normal, gbuffer_material).
// Needs brdf.wgsl, gbuffer_read.wgsl, sg.wgsl and vsgl.wgsl.

// ∫ L(ω) f(ω → v) cos θ dω / albedo for an incident SG L, split by the receiver's lobes: the
// diffuse part by the clamped cosine, the glossy part against the warped NDF SG (GGX with F = 1,
// Smith G1 at the product's axis).
fn receive_diffuse(g: SG, s: Surface) -> f32 {
  return s.material.diffuse_weight / PI * sg_clamped_cosine(g, s.normal);
}

fn receive_glossy(g: SG, s: Surface, ndf: SG, n_dot_v: f32) -> f32 {
  let prod = sg_product(g, ndf);
  let n_dot_l = dot(s.normal, prod.axis);
  if (n_dot_l <= 0.0) {
    return 0.0;
  }
  let a2 = s.material.alpha * s.material.alpha;
  return (1.0 - s.material.diffuse_weight) * sg_integral(prod)
       * ggx_g1(n_dot_l, a2) * ggx_g1(n_dot_v, a2) / (4.0 * n_dot_v);
}

fn receive(g: SG, s: Surface, ndf: SG, n_dot_v: f32, glossy: bool) -> f32 {
  var f = receive_diffuse(g, s);
  if (glossy) {
    f += receive_glossy(g, s, ndf, n_dot_v);
  }
  return f;
}

// The spatial Gaussian of VSGL l seen from s: an SG toward its centre with sharpness d²/σ².
fn spatial_sg(l: Vsgl, s: Surface) -> SG {
  let to = l.mean - s.position;
  let d2 = dot(to, to);
  let lambda = d2 * l.inv_variance;
  return SG(to * inverseSqrt(d2), min(lambda, SG_MAX_SHARPNESS), vsgl_delta_scale(lambda));
}

// The seed document's 1/|ω·n| (`foreshortening`), 1 otherwise (the author's face-on Gaussian).
fn foreshortening(l: Vsgl, wc: vec3<f32>) -> f32 {
  if (params.foreshortening == 0u) {
    return 1.0;
  }
  let n = select(l.axis, normalize(l.normal), dot(l.normal, l.normal) > 0.0);
  return 1.0 / max(abs(dot(wc, n)), 0.05);
}

// The diffuse part of VSGL l's emission, a clamped cosine about its mean normal evaluated
// toward the receiver, times the spatial SG: the incident light of the receiver integrals.
fn diffuse_scale(l: Vsgl, g: SG) -> vec3<f32> {
  return l.diffuse * (max(-dot(g.axis, l.normal), 0.0) * foreshortening(l, g.axis));
}

// The SG-lobe part: the lobe multiplies the spatial SG as a function of ω (an SG product), not
// evaluated at ω_c only, since a sharp lobe varies across a cluster seen at a wide angle.
fn vsgl_lobe(l: Vsgl, s: Surface, ndf: SG, n_dot_v: f32, glossy: bool) -> vec3<f32> {
  let g = spatial_sg(l, s);
  let lit = sg_product(g, SG(-l.axis, l.sharpness, 1.0));
  return l.glossy * (foreshortening(l, g.axis) * receive(lit, s, ndf, n_dot_v, glossy));
}

struct Receiver {
  s: Surface,
  ndf: SG,  // the GGX NDF as an SG warped about the reflection direction
  n_dot_v: f32,
}

fn receiver(px: vec2<u32>) -> Receiver {
  let s = read_surface(gbuffer_position, gbuffer_normal, gbuffer_material, vec2<i32>(px));
  let v = normalize(frame.eye.xyz - s.position);
  let n_dot_v = max(dot(s.normal, v), 1e-4);
  let a2 = max(s.material.alpha * s.material.alpha, 1e-6);
  let ndf = SG(reflect(-v, s.normal), min((2.0 / a2) / (4.0 * n_dot_v), SG_MAX_SHARPNESS),
               1.0 / (PI * a2));
  return Receiver(s, ndf, n_dot_v);
}

// The light loops other than the face-on diffuse one, per pixel: which pair of lobes.
const PAIR_DIFFUSE_FORESHORTENED: u32 = 0u;  // diffuse clusters with 1/|ω·n|, any receiver
const PAIR_GLOSSY_RECEIVER: u32 = 1u;        // diffuse clusters, the receiver's GGX lobe
const PAIR_LOBE: u32 = 2u;                   // the clusters' SG lobes, both receiver lobes

fn pair(l: Vsgl, r: Receiver, kind: u32) -> vec3<f32> {
  let glossy = r.s.material.diffuse_weight < 1.0;
  if (kind == PAIR_LOBE) {
    return vsgl_lobe(l, r.s, r.ndf, r.n_dot_v, glossy);
  }
  let g = spatial_sg(l, r.s);
  if (kind == PAIR_DIFFUSE_FORESHORTENED) {
    return diffuse_scale(l, g) * receive_diffuse(g, r.s);
  }
  return diffuse_scale(l, g) * select(0.0, receive_glossy(g, r.s, r.ndf, r.n_dot_v), glossy);
}

// Every pair of lobes of VSGL l at one receiver: the light loops of the one-pixel kernels
// (vsgl_shade.wgsl shade_pixels, vsgl_shade_visible.wgsl). The diffuse pair is the face-on one
// where foreshortening() is 1.
fn vsgl_light(l: Vsgl, r: Receiver) -> vec3<f32> {
  var c = pair(l, r, PAIR_DIFFUSE_FORESHORTENED);
  if (r.s.material.diffuse_weight < 1.0) {
    c += pair(l, r, PAIR_GLOSSY_RECEIVER);
  }
  if (params.glossy != 0u) {
    c += pair(l, r, PAIR_LOBE);
  }
  return c;
}

