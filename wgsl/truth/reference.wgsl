// Ground-truth reference (CONVENTIONS.md light transport), one progressive pass: every pixel
// takes `pass_state.samples` jittered samples and merges their mean and M2 into the running
// per-pixel statistics of four images (direct, indirect, indirect_novis, total).
//
// Lights: any number of spot, point and directional lights (common/light.wgsl); they add. Per
// sample, with x the first surface seen through a jittered point of the pixel:
// - direct: Σ_k f_x(l_k, v) e_k cos θ_l with an exact shadow ray per light (no sampling).
// - one bounce, L(x→v) = Σ_k ∫ f_x(ω, v) L_k(y→x) cos θ_x dω, L_k the light of light k that y
//   reflects, as integrals over surface points y with dω = g dA, g = cos θ_y / |x − y|². Two
//   strategies, combined per light term by the balance heuristic (Veach 1997, ch. 9), each a
//   single sample:
//     bsdf : ω ~ p_b (bsdf_sample), area density p_b(ω) g at y; it estimates every term k.
//     light: light k picked with probability P_k ∝ its power (reference.py), a ray it emits
//            (emit_ray), whose first hit is y: area density P_k p_k,A(y) with
//            p_k,A(y) = emission_pdf · cos θ_y (only points light k sees, where L_k ≠ 0); it
//            estimates term k only.
//   Both give the MIS-weighted estimate  f_x cos θ_x L_k(y→x) g / (p_b g + P_k p_k,A)  (connect).
//   indirect: the bsdf ray's closest hit, the light sample times the x–y visibility.
//   indirect_novis (no y → x visibility, as RSM/VSGL): every hit along the bsdf ray is a y of
//   the bsdf strategy with the same density p_b(ω) g, and the light sample without x–y
//   visibility. Light → y visibility is kept in both (shadow ray, or the light ray's first hit).
// Per sample novis ≥ indirect term by term, so the images keep that order (up to rounding).

#include "common/brdf.wgsl"
#include "common/light.wgsl"
#include "common/random.wgsl"
#include "common/bvh.wgsl"
#include "common/sampling.wgsl"

struct RefParams {
  eye: vec4<f32>,              // .w: ray origin offset along the normal (scene units)
  cam_right: vec4<f32>,        // r · tan(fov_y/2) · W/H (CONVENTIONS.md pinhole)
  cam_up: vec4<f32>,           // u · tan(fov_y/2)
  cam_forward: vec4<f32>,      // f
  scene_sphere: vec4<f32>,     // centre, radius R: directional lights emit from a disc of R
  width: u32,
  height: u32,
  seed: u32,
  _pad: u32,
}

// A storage buffer rather than a uniform because lavapipe bakes uniforms that drive loops into
// the shader and recompiles when they change (WGPU_NOTES.md): the first three words change
// every pass, the light count and the light choice are written once (reference.py). One buffer
// for both: the WebGPU default of 8 storage buffers per stage is used up.
struct PassState {
  index: u32,
  samples_before: u32,  // samples already merged into the statistics
  samples: u32,         // samples per pixel in this pass
  light_count: u32,
  light_pick: array<vec2<f32>>,  // per light: (P of it or one before it, P_k), P_k ∝ power
}

const IMAGES: u32 = 4u;  // direct, indirect, indirect_novis, total: image k at k·W·H

@group(0) @binding(0) var<uniform> params: RefParams;
@group(0) @binding(1) var<storage, read> materials: array<Material>;
@group(0) @binding(2) var<storage, read> pass_state: PassState;
@group(0) @binding(3) var<storage, read_write> stat_mean: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> stat_m2: array<vec4<f32>>;  // Σ (x − mean)²
@group(0) @binding(5) var<storage, read_write> ray_count: atomic<u32>;     // this pass
@group(0) @binding(6) var<storage, read> lights: array<Light>;

var<workgroup> wg_rays: atomic<u32>;
var<private> rays: u32;

fn lift(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
  return p + n * params.eye.w;
}

// Light k picked for uniform u: the first whose cumulative probability exceeds u (the last
// light with P_k > 0 has exactly 1, so u < 1 always finds one).
fn pick_light(u: f32) -> u32 {
  var k = 0u;
  while (k + 1u < pass_state.light_count && u >= pass_state.light_pick[k].x) {
    k++;
  }
  return k;
}

// The light strategy's ray from a light: spot, ω ∝ falloff; point, ω uniform; directional,
// from a uniform point of the disc of radius R perpendicular to it, centred on the scene's
// bounding sphere and started 2R before its centre, clear of every surface.
fn emit_ray(light: Light, u: vec2<f32>) -> Ray {
  switch light.kind {
    case LIGHT_SPOT: {
      return make_ray(light.position.xyz, spot_sample(light.axis.xyz, light.cone.x, light.cone.y, u));
    }
    case LIGHT_POINT: {
      let z = 1.0 - 2.0 * u.x;
      let r = sqrt(max(0.0, 1.0 - z * z));
      let phi = 2.0 * PI * u.y;
      return make_ray(light.position.xyz, vec3<f32>(r * cos(phi), r * sin(phi), z));
    }
    default: {
      let radius = params.scene_sphere.w;
      let r = radius * sqrt(u.x);
      let phi = 2.0 * PI * u.y;
      let o = params.scene_sphere.xyz
            + frame_of(light.axis.xyz) * vec3<f32>(r * cos(phi), r * sin(phi), -2.0 * radius);
      return make_ray(o, light.axis.xyz);
    }
  }
}

// emit_ray's density per unit area perpendicular to the ray where it reaches a point seen as
// `at` (p_k,A = this × cos θ_y): solid-angle density / d², or uniform on the disc.
fn emission_pdf(light: Light, at: LightAt) -> f32 {
  switch light.kind {
    case LIGHT_SPOT: {
      return spot_pdf(-at.l, light.axis.xyz, light.cone.x, light.cone.y) / (at.dist * at.dist);
    }
    case LIGHT_POINT: {
      return 1.0 / (4.0 * PI * at.dist * at.dist);
    }
    default: {
      let radius = params.scene_sphere.w;
      return 1.0 / (PI * radius * radius);
    }
  }
}

struct Lit {
  radiance: vec3<f32>,  // L_k(y → w_out)
  pdf_area: f32,        // P_k p_k,A(y): area density of the light strategy's term k at y
}

// Light that light k reflects at y (normal n facing w_out) toward w_out, and the light
// strategy's density there. Zero where the light is on the other side of the two-sided surface,
// and with `shadow_ray` where something lies between y and the light.
fn lit(k: u32, y: vec3<f32>, n: vec3<f32>, m: Material, w_out: vec3<f32>, shadow_ray: bool) -> Lit {
  let light = lights[k];
  let at = light_at(light, y);
  let cos_l = dot(n, at.l);
  let radiance = brdf_eval(m, n, at.l, w_out) * at.e * cos_l;
  if (!any(radiance > vec3<f32>(0.0))) {
    return Lit(vec3<f32>(0.0), 0.0);
  }
  if (shadow_ray) {
    rays += 1u;
    if (bvh_occluded(make_ray(lift(y, n), at.l), at.dist)) {
      return Lit(vec3<f32>(0.0), 0.0);
    }
  }
  return Lit(radiance, pass_state.light_pick[k].y * emission_pdf(light, at) * cos_l);
}

// Balance-heuristic estimate for a y in direction w from x (see the header).
fn connect(n: vec3<f32>, m: Material, v: vec3<f32>, w: vec3<f32>, g: f32, y: Lit) -> vec3<f32> {
  let denom = bsdf_pdf(m, n, v, w) * g + y.pdf_area;
  if (!(denom > 0.0) || !(g < T_INF)) {
    return vec3<f32>(0.0);
  }
  return brdf_eval(m, n, w, v) * dot(n, w) * y.radiance * (g / denom);
}

struct Sample {
  direct: vec3<f32>,
  indirect: vec3<f32>,
  novis: vec3<f32>,
}

fn trace_sample(pixel: vec2<f32>, rng: ptr<function, Rng>) -> Sample {
  var s = Sample(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
  let uv = (pixel + rand2(rng)) / vec2<f32>(f32(params.width), f32(params.height));
  let d = normalize(params.cam_forward.xyz + (2.0 * uv.x - 1.0) * params.cam_right.xyz
                    + (1.0 - 2.0 * uv.y) * params.cam_up.xyz);
  rays += 1u;
  let cam = bvh_trace(make_ray(params.eye.xyz, d), T_INF, false);
  if (cam.tri == NO_HIT) {
    return s;  // black background
  }
  let xt = bvh_tris[cam.tri];
  let x = params.eye.xyz + cam.t * d;
  let v = -d;
  let n = face_toward(tri_normal(xt), v);
  let m = materials[xt.material];
  let xo = lift(x, n);

  for (var k = 0u; k < pass_state.light_count; k++) {
    s.direct += lit(k, x, n, m, v, true).radiance;
  }

  // bsdf strategy: every hit along the ray for novis, the closest one for indirect
  let w = bsdf_sample(m, n, v, vec3<f32>(rand2(rng), rand1(rng)));
  if (dot(n, w) > 0.0) {
    rays += 1u;
    var it = hits_begin(make_ray(xo, w), T_INF);
    var t_first = T_INF;
    var first = vec3<f32>(0.0);
    loop {
      let h = hits_next(&it);
      if (h.tri == NO_HIT) {
        break;
      }
      let yt = bvh_tris[h.tri];
      let y = xo + h.t * w;
      let ny = face_toward(tri_normal(yt), -w);
      let my = materials[yt.material];
      let g = dot(ny, -w) / (h.t * h.t);
      var c = vec3<f32>(0.0);
      for (var k = 0u; k < pass_state.light_count; k++) {
        c += connect(n, m, v, w, g, lit(k, y, ny, my, -w, true));
      }
      s.novis += c;
      if (h.t < t_first) {
        t_first = h.t;
        first = c;
      }
    }
    s.indirect += first;
  }

  // light strategy: y is the first hit of a ray from a light picked by power, connected to x
  let k = pick_light(rand1(rng));
  let lr = emit_ray(lights[k], rand2(rng));
  rays += 1u;
  let lh = bvh_trace(lr, T_INF, false);
  if (lh.tri != NO_HIT) {
    let yt = bvh_tris[lh.tri];
    let y = lr.o + lh.t * lr.d;
    let to_x = x - y;
    let d2 = dot(to_x, to_x);
    let w_yx = to_x * inverseSqrt(d2);
    let ny = face_toward(tri_normal(yt), w_yx);
    let ly = lit(k, y, ny, materials[yt.material], w_yx, false);  // y sees the light: its first hit
    let c = connect(n, m, v, -w_yx, dot(ny, w_yx) / d2, ly);
    if (any(c > vec3<f32>(0.0))) {
      s.novis += c;
      rays += 1u;
      if (!bvh_occluded(make_ray(xo, lift(y, ny) - xo), 1.0)) {
        s.indirect += c;
      }
    }
  }
  return s;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
  if (lid == 0u) {  // lavapipe does not zero workgroup memory between workgroups (WGPU_NOTES.md)
    atomicStore(&wg_rays, 0u);
  }
  workgroupBarrier();
  rays = 0u;
  if (gid.x < params.width && gid.y < params.height) {
    let pixel = gid.y * params.width + gid.x;
    var rng = rng_seed(pixel, pass_state.index, params.seed);
    // Welford within the pass (mean and M2 per image), then Chan et al.'s pairwise merge into
    // the running statistics: each pass adds its own mean, so f32 sums never grow with spp.
    var mean: array<vec3<f32>, IMAGES>;
    var m2: array<vec3<f32>, IMAGES>;
    for (var i = 0u; i < pass_state.samples; i++) {
      let s = trace_sample(vec2<f32>(gid.xy), &rng);
      let x = array<vec3<f32>, IMAGES>(s.direct, s.indirect, s.novis, s.direct + s.indirect);
      let k = 1.0 / f32(i + 1u);
      for (var j = 0u; j < IMAGES; j++) {
        let delta = x[j] - mean[j];
        mean[j] += delta * k;
        m2[j] += delta * (x[j] - mean[j]);
      }
    }
    let na = f32(pass_state.samples_before);
    let nb = f32(pass_state.samples);
    let n_all = na + nb;
    let size = params.width * params.height;
    for (var j = 0u; j < IMAGES; j++) {
      let idx = j * size + pixel;
      let old_mean = stat_mean[idx].xyz;
      let delta = mean[j] - old_mean;
      stat_mean[idx] = vec4<f32>(old_mean + delta * (nb / n_all), 0.0);
      stat_m2[idx] = vec4<f32>(stat_m2[idx].xyz + m2[j] + delta * delta * (na * nb / n_all), 0.0);
    }
  }
  atomicAdd(&wg_rays, rays);
  workgroupBarrier();
  if (lid == 0u) {
    atomicAdd(&ray_count, atomicLoad(&wg_rays));
  }
}
