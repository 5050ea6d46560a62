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
#include "common/texture.wgsl"

struct RefParams {
  eye: vec4<f32>,              // .w: ray origin offset along the normal (scene units)
  cam_right: vec4<f32>,        // r · tan(fov_y/2) · W/H (CONVENTIONS.md pinhole)
  cam_up: vec4<f32>,           // u · tan(fov_y/2)
  cam_forward: vec4<f32>,      // f
  scene_sphere: vec4<f32>,     // centre, radius R: directional lights emit from a disc of R
  width: u32,
  height: u32,
  seed: u32,
  shading_offset: u32,         // first word of the per-triangle shading records in `surface`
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
// running means of the four images, then their M2 = Σ (x − mean)² at IMAGES·W·H: one buffer,
// because the WebGPU default of 8 storage buffers per stage is used up
@group(0) @binding(3) var<storage, read_write> stats: array<vec4<f32>>;
// albedo texels (common/texture.wgsl), then per scene triangle 16 words: its corners' shading
// normals (3 × 3 f32) and UVs (3 × 2 f32), vsgl_wgpu/scene/gpu_scene.py surface_words
@group(0) @binding(4) var<storage, read> surface: array<u32>;
@group(0) @binding(5) var<storage, read_write> ray_count: atomic<u32>;     // this pass
@group(0) @binding(6) var<storage, read> lights: array<Light>;

var<workgroup> wg_rays: atomic<u32>;
var<private> rays: u32;

fn lift(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
  return p + n * params.eye.w;
}

// A ray origin at p for direction w: lifted along the geometric normal to w's side (so a smooth
// normal's ray below the triangle leaves from below it, as in Mitsuba's spawn_ray).
fn lift_toward(p: vec3<f32>, ng: vec3<f32>, w: vec3<f32>) -> vec3<f32> {
  return lift(p, face_toward(ng, w));
}

// What shading needs at a hit p of triangle `tri`, seen from direction w (toward the viewer):
// the geometric normal facing w, the shading normal (CONVENTIONS.md: interpolated, on that
// side) and the material with its texture read at the interpolated UV (level 0).
struct SurfaceAt {
  ng: vec3<f32>,
  n: vec3<f32>,
  m: Material,
}

fn f32_at(i: u32) -> f32 {
  return bitcast<f32>(surface[i]);
}

fn vec3_at(i: u32) -> vec3<f32> {
  return vec3<f32>(f32_at(i), f32_at(i + 1u), f32_at(i + 2u));
}

// Whether any mesh has smooth normals (set per pipeline, reference.py): without them and
// without textures a hit needs no barycentrics and no shading record (as fast as before both).
override smooth_normals: bool = true;

fn surface_at(tri: BvhTri, p: vec3<f32>, w: vec3<f32>) -> SurfaceAt {
  let ng = tri_normal(tri);
  var m = materials[tri.material];
  if (!smooth_normals && !textured) {
    let g = face_toward(ng, w);
    return SurfaceAt(g, g, m);
  }
  // barycentrics of p: p − v0 = b1 e1 + b2 e2 (normal equations of the 2×2 system)
  let d = p - tri.v0;
  let d11 = dot(tri.e1, tri.e1);
  let d12 = dot(tri.e1, tri.e2);
  let d22 = dot(tri.e2, tri.e2);
  let r1 = dot(d, tri.e1);
  let r2 = dot(d, tri.e2);
  let inv = 1.0 / (d11 * d22 - d12 * d12);
  let b1 = (d22 * r1 - d12 * r2) * inv;
  let b2 = (d11 * r2 - d12 * r1) * inv;
  let b0 = 1.0 - b1 - b2;
  let base = params.shading_offset + 16u * tri.index;
  let ns = b0 * vec3_at(base) + b1 * vec3_at(base + 3u) + b2 * vec3_at(base + 6u);
  let uv = b0 * vec2<f32>(f32_at(base + 9u), f32_at(base + 10u))
         + b1 * vec2<f32>(f32_at(base + 11u), f32_at(base + 12u))
         + b2 * vec2<f32>(f32_at(base + 13u), f32_at(base + 14u));
  m.albedo = albedo_at(m, uv, 0.0);
  return SurfaceAt(face_toward(ng, w), smooth_toward(ns, ng, w), m);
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

// Light that light k reflects at y (shading normal n, geometric ng, both facing w_out) toward
// w_out, and the light strategy's density there. Zero where the light is on the other side of
// the shading normal, and with `shadow_ray` where something lies between y and the light. The
// shading normal gives the BSDF's cosine, the geometric one the area density (cos θ_y).
fn lit(k: u32, y: vec3<f32>, n: vec3<f32>, ng: vec3<f32>, m: Material, w_out: vec3<f32>,
       shadow_ray: bool) -> Lit {
  let light = lights[k];
  let at = light_at(light, y);
  let cos_l = dot(n, at.l);
  let radiance = brdf_eval(m, n, at.l, w_out) * at.e * cos_l;
  if (!any(radiance > vec3<f32>(0.0))) {
    return Lit(vec3<f32>(0.0), 0.0);
  }
  if (shadow_ray) {
    rays += 1u;
    if (bvh_occluded(make_ray(lift_toward(y, ng, at.l), at.l), at.dist)) {
      return Lit(vec3<f32>(0.0), 0.0);
    }
  }
  return Lit(radiance, pass_state.light_pick[k].y * emission_pdf(light, at) * abs(dot(ng, at.l)));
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
  let x = params.eye.xyz + cam.t * d;
  let v = -d;
  let xs = surface_at(bvh_tris[cam.tri], x, v);
  let n = xs.n;
  let m = xs.m;

  for (var k = 0u; k < pass_state.light_count; k++) {
    s.direct += lit(k, x, n, xs.ng, m, v, true).radiance;
  }

  // bsdf strategy: every hit along the ray for novis, the closest one for indirect
  let w = bsdf_sample(m, n, v, vec3<f32>(rand2(rng), rand1(rng)));
  if (dot(n, w) > 0.0) {
    rays += 1u;
    let xo = lift_toward(x, xs.ng, w);
    var it = hits_begin(make_ray(xo, w), T_INF);
    var t_first = T_INF;
    var first = vec3<f32>(0.0);
    loop {
      let h = hits_next(&it);
      if (h.tri == NO_HIT) {
        break;
      }
      let y = xo + h.t * w;
      let ys = surface_at(bvh_tris[h.tri], y, -w);
      let g = dot(ys.ng, -w) / (h.t * h.t);
      var c = vec3<f32>(0.0);
      for (var k = 0u; k < pass_state.light_count; k++) {
        c += connect(n, m, v, w, g, lit(k, y, ys.n, ys.ng, ys.m, -w, true));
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
    let y = lr.o + lh.t * lr.d;
    let to_x = x - y;
    let d2 = dot(to_x, to_x);
    let w_yx = to_x * inverseSqrt(d2);
    let ys = surface_at(bvh_tris[lh.tri], y, w_yx);
    let ly = lit(k, y, ys.n, ys.ng, ys.m, w_yx, false);  // y sees the light: its first hit
    let c = connect(n, m, v, -w_yx, dot(ys.ng, w_yx) / d2, ly);
    if (any(c > vec3<f32>(0.0))) {
      s.novis += c;
      rays += 1u;
      let xo = lift_toward(x, xs.ng, -w_yx);
      if (!bvh_occluded(make_ray(xo, lift(y, ys.ng) - xo), 1.0)) {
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
      let m2_idx = IMAGES * size + idx;
      let old_mean = stats[idx].xyz;
      let delta = mean[j] - old_mean;
      stats[idx] = vec4<f32>(old_mean + delta * (nb / n_all), 0.0);
      stats[m2_idx] = vec4<f32>(stats[m2_idx].xyz + m2[j] + delta * delta * (na * nb / n_all), 0.0);
    }
  }
  atomicAdd(&wg_rays, rays);
  workgroupBarrier();
  if (lid == 0u) {
    atomicAdd(&ray_count, atomicLoad(&wg_rays));
  }
}
