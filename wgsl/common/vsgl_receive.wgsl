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

// How far the VSGL's VPLs stand in front of the receiver's tangent plane, relative to how far
// its isotropic Gaussian puts them, at most 1. Near the plane a receiver's cosine grows with
// the height of what lights it, and the paper's Gaussian spreads σ along every direction: a
// cluster on a floor lights the floor around it from σ above it (a glossy floor's highlight
// 2.3× the reference's in a generated room, tests/test_vsgl.py), one on a wall's face lights
// the other face through the wall. With m the signed distance of the mean in front of the
// plane and σ_n² = nᵀCn the VPLs' spread along the receiver's normal n, the expected height
// above the plane of N(m, s²) is h(m, s) = m Φ(m/s) + s φ(m/s), and the ratio is
// h(m, σ_n)/h(m, σ): 1 far in front, σ_n/σ on the cluster's own plane, → 0 behind it. h as a
// softplus, s·ln(1 + e^{km/s})/k with k = ln 2 / φ(0) = 1.7376, exact at m = 0 and in front
// (the tails behind differ, where both are small). σ_n ≥ σ/100 keeps float rounding of C (a
// cancellation against |μ|²) from deciding coplanar receivers.
const RAMP_K: f32 = 1.7376;

// h(m, s)·k (the ratio drops k); e^{−|y|} kept out of denormals
fn height4(m: vec4<f32>, s: vec4<f32>) -> vec4<f32> {
  let y = RAMP_K * m / s;
  return s * max(y, vec4<f32>(0.0)) + s * log(1.0 + exp(-min(abs(y), vec4<f32>(80.0))));
}

fn in_front4(m: vec4<f32>, spread_n: vec4<f32>, inv_variance: f32) -> vec4<f32> {
  let sigma = vec4<f32>(inverseSqrt(inv_variance));
  let sigma_n = sqrt(max(spread_n, vec4<f32>(1e-4 / inv_variance)));
  return min(height4(m, sigma_n) / height4(m, sigma), vec4<f32>(1.0));
}

fn in_front(l: Vsgl, s: Surface) -> f32 {
  let n = s.normal;
  return in_front4(vec4<f32>(dot(l.mean - s.position, n)), vec4<f32>(spread_along(l, n)),
                   l.inv_variance).x;
}

// The share of an SG lobe's VPLs that face the receiver. A lobe is not clipped to its
// reflectors' hemisphere: a glossy box's face mirroring the sun down onto a floor lit the
// floor behind the face as well (a generated room's glossy floor, 2.3× the reference's,
// tests/test_vsgl.py). VPL i faces x where x stands in front of its plane, so with m the
// receiver's height above the lobe's mean plane and σ_e² its VPLs' spread along the lobe
// normal the share is about Φ(m/σ_e), Φ(t) ≈ 1/(1 + e^{−t(1.5976 + 0.070566t²)}) (|error|
// < 1.4e-4; the argument clamped so that e^{−g} neither overflows nor goes denormal); σ_e ≥
// σ/100 as in in_front4.
fn facing_share(l: Vsgl, s: Surface) -> f32 {
  if (dot(l.lobe_normal, l.lobe_normal) == 0.0) {
    return 1.0;
  }
  let t = dot(s.position - l.mean, l.lobe_normal)
        * inverseSqrt(max(l.lobe_spread, 1e-4 / l.inv_variance));
  return 1.0 / (1.0 + exp(-clamp(t * (1.5976 + 0.070566 * t * t), -80.0, 40.0)));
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
  return l.glossy * (foreshortening(l, g.axis) * facing_share(l, s)
                    * receive(lit, s, ndf, n_dot_v, glossy));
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

// One pair of lobes, without in_front(): the caller applies it once for all its pairs.
fn unclipped_pair(l: Vsgl, r: Receiver, kind: u32) -> vec3<f32> {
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

fn pair(l: Vsgl, r: Receiver, kind: u32) -> vec3<f32> {
  return unclipped_pair(l, r, kind) * in_front(l, r.s);
}

// Every pair of lobes of VSGL l at one receiver: the light loops of the one-pixel kernels
// (vsgl_shade.wgsl shade_pixels, vsgl_shade_visible.wgsl). The diffuse pair is the face-on one
// where foreshortening() is 1.
fn vsgl_light(l: Vsgl, r: Receiver) -> vec3<f32> {
  var c = unclipped_pair(l, r, PAIR_DIFFUSE_FORESHORTENED);
  if (r.s.material.diffuse_weight < 1.0) {
    c += unclipped_pair(l, r, PAIR_GLOSSY_RECEIVER);
  }
  if (params.glossy != 0u) {
    c += unclipped_pair(l, r, PAIR_LOBE);
  }
  return c * in_front(l, r.s);
}

