// VSGL shading (Tokuyoshi 2015): indirect light at each pixel from every VSGL, analytically.
//
// Seen from x, a VSGL is a spatial Gaussian at distance d: the incident radiance is an SG toward
// its centre ω_c with sharpness d²/σ², scaled by the emission evaluated toward x (REFERENCE.md,
// the author's code), here a clamped cosine for the diffuse part and an SG lobe for the rest:
//   L_i(ω) = [S_Φd/π max(0, −n̄·ω_c) + S_Φg G(−ω_c; ξ, λ)/∫G] / (2πσ²) · G(ω; ω_c, d²/σ²)
// (face-on; `foreshortening` = 1 divides by |ω_c·n|, the seed document's variant).
// Diffuse receivers integrate it against the clamped cosine (Hill's fit); glossy receivers
// against the GGX NDF as an SG warped to the reflection direction (sharpness 2/α², amplitude
// 1/(πα²); warp λ/(4 n·v)), with Smith G1 at the product's axis and F = 1.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/gbuffer_read.wgsl"
#include "common/sg.wgsl"
#include "common/vsgl.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: VsglParams;
@group(0) @binding(2) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(3) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(4) var gbuffer_material: texture_2d<f32>;
@group(0) @binding(5) var<storage, read> vsgls: array<Vsgl>;
@group(0) @binding(6) var<storage, read> cut: array<u32>;  // cut[0]: how many VSGLs
@group(0) @binding(7) var indirect_out: texture_storage_2d<rgba32float, write>;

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
  return SG(to * inverseSqrt(d2), min(d2 * l.inv_variance, SG_MAX_SHARPNESS), 1.0);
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

// Every invocation reads the same VSGL at a time (a uniform index): one broadcast load on GPUs,
// and 25 % faster on lavapipe than staging tiles of them in workgroup memory (measured).
@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(indirect_out);
  if (any(gid.xy >= size)) {
    return;
  }
  let px = vec2<i32>(gid.xy);
  let s = read_surface(gbuffer_position, gbuffer_normal, gbuffer_material, px);
  let v = normalize(frame.eye.xyz - s.position);
  let n_dot_v = max(dot(s.normal, v), 1e-4);
  let a2 = max(s.material.alpha * s.material.alpha, 1e-6);
  let ndf = SG(reflect(-v, s.normal), min((2.0 / a2) / (4.0 * n_dot_v), SG_MAX_SHARPNESS),
               1.0 / (PI * a2));
  var radiance = vec3<f32>(0.0);
  let count = cut[0];
  if (s.covered) {
    // One small loop per pair of lobes, so that the common case (diffuse clusters, diffuse
    // receiver) never carries the others' code: on lavapipe an untaken branch inside the light
    // loop still cost a third of its time (measured). The branches outside are uniform per
    // scene (params.glossy) or coherent per surface.
    let glossy = s.material.diffuse_weight < 1.0;
    for (var j = 0u; j < count; j++) {
      let l = vsgls[j];
      let g = spatial_sg(l, s);
      radiance += diffuse_scale(l, g) * receive_diffuse(g, s);
    }
    if (glossy) {
      for (var j = 0u; j < count; j++) {
        let l = vsgls[j];
        let g = spatial_sg(l, s);
        radiance += diffuse_scale(l, g) * receive_glossy(g, s, ndf, n_dot_v);
      }
    }
    if (params.glossy != 0u) {
      for (var j = 0u; j < count; j++) {
        radiance += vsgl_lobe(vsgls[j], s, ndf, n_dot_v, glossy);
      }
    }
  }
  radiance *= s.material.albedo;
  textureStore(indirect_out, px, vec4<f32>(radiance, 1.0));
}
