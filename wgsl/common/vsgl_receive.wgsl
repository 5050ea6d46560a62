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
// cluster on a floor lights what stands on it from σ behind its faces (the Cornell blocks'
// faces 1.19× the reference, tests/test_vsgl.py), one on a wall's face lights the other face
// through the wall, one under a table its top. With m the signed distance of the mean in front
// of the plane and σ_n² = nᵀCn the VPLs' spread along the receiver's normal n, the expected
// height above the plane of N(m, s²), h = m Φ(m/s) + s φ(m/s), gives the ratio
// h(m, σ_n)/h(m, σ): 1 far in front, σ_n/σ on the cluster's own plane, → 0 behind it. h as
// (m + √(m² + c²s²))/2 with c = 2φ(0): exact at m = 0, → m in front and → 0 behind (as
// c²s²/(4|m|), not as fast: where both heights are small), within 0.06 s elsewhere; two square
// roots and divisions, a fifth of the softplus's time on lavapipe. σ_n ≥ σ/100 keeps float
// rounding of C (a cancellation against |μ|²) from deciding coplanar receivers.
const HEIGHT_C2: f32 = 0.63662;  // (2φ(0))² = 2/π

// 2h(m, s), written without cancellation on either side: m + q, or c²s²/(q − m) behind
fn height4(m: vec4<f32>, s2: vec4<f32>) -> vec4<f32> {
  let a2 = HEIGHT_C2 * s2;
  let q = sqrt(m * m + a2);
  return select(a2 / (q - m), m + q, m > vec4<f32>(0.0));
}

fn in_front4(m: vec4<f32>, spread_n: vec4<f32>, inv_variance: f32) -> vec4<f32> {
  let variance = 1.0 / inv_variance;
  let ratio = height4(m, max(spread_n, vec4<f32>(1e-4 * variance)))
            / height4(m, vec4<f32>(variance));
  return min(ratio, vec4<f32>(1.0));
}

fn in_front(l: Vsgl, s: Surface) -> f32 {
  let n = s.normal;
  return in_front4(vec4<f32>(dot(l.mean - s.position, n)),
                   spread_along4(l, vec4<f32>(n.x), vec4<f32>(n.y), vec4<f32>(n.z)),
                   l.inv_variance).x;
}

// The share of an SG lobe's VPLs that face the receiver. A lobe is not clipped to its
// reflectors' hemisphere: a glossy panel mirroring the sun down onto a floor lit the floor
// behind it as well (1.37× the per-texel limit, tests/test_vsgl.py). VPL i faces x where x
// stands in front of its plane, so with m the receiver's height above the lobe's VPLs' mean
// plane and t their spread along its normal the share is about Φ(m/√t), Φ(z) ≈ 1/(1 + e^{−z(1.5976 +
// 0.070566z²)}) (|error| < 1.4e-4; the argument clamped so that e^{−g} neither overflows nor
// goes denormal); √t ≥ σ/100 as in in_front4.
fn facing_share(l: Vsgl, s: Surface) -> f32 {
  if (dot(l.lobe_plane, l.lobe_plane) == 0.0) {
    return 1.0;
  }
  let z = dot(s.position - l.mean, l.lobe_plane)
        * inverseSqrt(max(l.lobe_thickness, 1e-4 / l.inv_variance));
  return 1.0 / (1.0 + exp(-clamp(z * (1.5976 + 0.070566 * z * z), -80.0, 40.0)));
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

