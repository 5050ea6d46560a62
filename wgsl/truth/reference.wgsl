// Ground-truth reference (CONVENTIONS.md light transport), one progressive pass: every pixel
// takes `pass_state.samples` jittered samples and merges their mean and M2 into the running
// per-pixel statistics of four images (direct, indirect, indirect_novis, total).
//
// Per sample, with x the first surface seen through a jittered point of the pixel:
// - direct: f_x(l, v) I(ω) cos θ_l / d² with an exact shadow ray (a point light: no sampling).
// - one bounce, L(x→v) = ∫ f_x(ω, v) L_direct(y→x) cos θ_x dω, as an integral over surface
//   points y with dω = g dA, g = cos θ_y / |x − y|². Two strategies, combined by the balance
//   heuristic (Veach 1997, ch. 9), each a single sample:
//     bsdf : ω ~ p_b (bsdf_sample), area density p_b(ω) g at y;
//     light: a ray from the spot with ω_l ~ falloff, its first hit is y, area density
//            p_l,A(y) = p_ω(ω_l) cos θ_l / d_l² (only points the spot sees, where L_direct ≠ 0).
//   Both give the MIS-weighted estimate  f_x cos θ_x L_direct(y→x) g / (p_b g + p_l,A)  (connect).
//   indirect: the bsdf ray's closest hit, the light sample times the x–y visibility.
//   indirect_novis (no y → x visibility, as RSM/VSGL): every hit along the bsdf ray is a y of
//   the bsdf strategy with the same density p_b(ω) g, and the light sample without x–y
//   visibility. Spot → y visibility is kept in both (shadow ray, or the light ray's first hit).
// Per sample novis ≥ indirect term by term, so the images keep that order (up to rounding).

#include "common/brdf.wgsl"
#include "common/spot.wgsl"
#include "common/random.wgsl"
#include "common/bvh.wgsl"
#include "common/sampling.wgsl"

struct RefParams {
  eye: vec4<f32>,              // .w: ray origin offset along the normal (scene units)
  cam_right: vec4<f32>,        // r · tan(fov_y/2) · W/H (CONVENTIONS.md pinhole)
  cam_up: vec4<f32>,           // u · tan(fov_y/2)
  cam_forward: vec4<f32>,      // f
  light_pos: vec4<f32>,
  light_axis: vec4<f32>,
  light_intensity: vec4<f32>,  // on-axis W/sr per channel
  light_cone: vec4<f32>,       // cutoff, beam width (rad), 0, 0
  width: u32,
  height: u32,
  seed: u32,
  _pad: u32,
}

// Changes every pass; a storage buffer rather than a uniform because lavapipe bakes uniforms
// that drive loops into the shader and recompiles when they change (WGPU_NOTES.md).
struct PassState {
  index: u32,
  samples_before: u32,  // samples already merged into the statistics
  samples: u32,         // samples per pixel in this pass
  _pad: u32,
}

const IMAGES: u32 = 4u;  // direct, indirect, indirect_novis, total: image k at k·W·H

@group(0) @binding(0) var<uniform> params: RefParams;
@group(0) @binding(1) var<storage, read> materials: array<Material>;
@group(0) @binding(2) var<storage, read> pass_state: PassState;
@group(0) @binding(3) var<storage, read_write> stat_mean: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> stat_m2: array<vec4<f32>>;  // Σ (x − mean)²
@group(0) @binding(5) var<storage, read_write> ray_count: atomic<u32>;     // this pass

var<workgroup> wg_rays: atomic<u32>;
var<private> rays: u32;

fn shadowed(p: vec3<f32>, q: vec3<f32>) -> bool {
  rays += 1u;
  return bvh_occluded(make_ray(p, q - p), 1.0);
}

fn lift(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
  return p + n * params.eye.w;
}

struct Lit {
  radiance: vec3<f32>,  // L_direct(y → w_out) without the spot → y visibility
  pdf_area: f32,        // p_l,A(y): area density of the light strategy at y
}

// Light the spot reflects at y (normal n facing w_out) toward w_out, and the light
// strategy's density there. Zero where the spot is on the other side of the two-sided surface.
fn lit(y: vec3<f32>, n: vec3<f32>, m: Material, w_out: vec3<f32>) -> Lit {
  let to_light = params.light_pos.xyz - y;
  let d2 = dot(to_light, to_light);
  let l = to_light * inverseSqrt(d2);
  let cos_l = dot(n, l);
  if (cos_l <= 0.0) {
    return Lit(vec3<f32>(0.0), 0.0);
  }
  let axis = params.light_axis.xyz;
  let cone = params.light_cone;
  let intensity = spot_intensity(y, params.light_pos.xyz, axis, params.light_intensity.xyz, cone);
  return Lit(brdf_eval(m, n, l, w_out) * intensity * (cos_l / d2),
             spot_pdf(-l, axis, cone.x, cone.y) * cos_l / d2);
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
  let light = params.light_pos.xyz;

  let lx = lit(x, n, m, v);
  if (any(lx.radiance > vec3<f32>(0.0)) && !shadowed(xo, light)) {
    s.direct = lx.radiance;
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
      let ly = lit(y, ny, materials[yt.material], -w);
      var c = vec3<f32>(0.0);
      if (any(ly.radiance > vec3<f32>(0.0)) && !shadowed(lift(y, ny), light)) {
        c = connect(n, m, v, w, dot(ny, -w) / (h.t * h.t), ly);
      }
      s.novis += c;
      if (h.t < t_first) {
        t_first = h.t;
        first = c;
      }
    }
    s.indirect += first;
  }

  // light strategy: y is the spot ray's first hit, connected to x
  let wl = spot_sample(params.light_axis.xyz, params.light_cone.x, params.light_cone.y, rand2(rng));
  rays += 1u;
  let lh = bvh_trace(make_ray(light, wl), T_INF, false);
  if (lh.tri != NO_HIT) {
    let yt = bvh_tris[lh.tri];
    let y = light + lh.t * wl;
    let to_x = x - y;
    let d2 = dot(to_x, to_x);
    let w_yx = to_x * inverseSqrt(d2);
    let ny = face_toward(tri_normal(yt), w_yx);
    let c = connect(n, m, v, -w_yx, dot(ny, w_yx) / d2, lit(y, ny, materials[yt.material], w_yx));
    if (any(c > vec3<f32>(0.0))) {
      s.novis += c;
      if (!shadowed(xo, lift(y, ny))) {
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
