// Direct light of one light view → visible surface → eye: L = f(l, v) · E · cos θ · V, with E the
// light's irradiance facing it (common/light.wgsl, CONVENTIONS.md) and V the shadow map's.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/shadow.wgsl"
#include "common/gbuffer_read.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(2) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(3) var gbuffer_material: texture_2d<f32>;
@group(0) @binding(4) var shadow_map: texture_2d<f32>;  // frame/shadow_map.wgsl
@group(0) @binding(5) var direct_out: texture_storage_2d<rgba32float, write>;

// Footprints at least this × their distance from the light are integrated (pixel_irradiance),
// on FOOTPRINT_GRID² patches whose central half around the light's foot point is split again,
// each level half the last's side, at most FOOTPRINT_LEVELS times (the finest patch: 1/16384 of
// the pixel); the foot point stays at least 1.5 patches inside the split region, so that the
// peak of cos θ / d² and a spot's cone around it fall on patches smaller than their distance to
// it. The peak is as wide as the light's height h above the plane, and every patch lies at least
// h from the light, so splitting stops once the patches near the foot point are h/4 or smaller
// (`footprint_levels`): a footprint a few times h needs 2-3 levels, not 12 (at 80×60, the
// Cornell box's ceiling pixels around the spot cost 34 ms of lavapipe time with 12 everywhere).
const NEAR_FOOTPRINT: f32 = 0.1;
const FOOTPRINT_GRID: i32 = 8;
const FOOTPRINT_LEVELS: i32 = 12;

// Levels until a level's patches (size / GRID / 2^level) are ≤ h / 4; at least one.
fn footprint_levels(size: f32, h: f32) -> i32 {
  let need = ceil(log2(size / (f32(FOOTPRINT_GRID) * 0.25 * max(h, 1e-30))));
  return clamp(i32(need) + 1, 1, FOOTPRINT_LEVELS);
}

fn bilerp(c: array<vec3<f32>, 4>, uv: vec2<f32>) -> vec3<f32> {
  return mix(mix(c[0], c[1], uv.x), mix(c[3], c[2], uv.x), uv.y);
}

// I·profile times the solid angle of the footprint's patch [lo, lo + step] (bilinear coordinates).
fn patch_flux(light: Light, c: array<vec3<f32>, 4>, lo: vec2<f32>, step: f32) -> vec3<f32> {
  let p00 = bilerp(c, lo);
  let e1 = bilerp(c, lo + vec2<f32>(step, 0.0)) - p00;
  let e2 = bilerp(c, lo + vec2<f32>(step, step)) - p00;
  let e3 = bilerp(c, lo + vec2<f32>(0.0, step)) - p00;
  let a = p00 - light.position.xyz;
  let omega = triangle_solid_angle(a, e1, e2) + triangle_solid_angle(a, e2, e3);
  let mid = light_at(light, p00 + 0.5 * e2);  // the patch's centre
  return mid.e * (mid.dist * mid.dist) * omega;
}

// The light's irradiance at the receiver, averaged over the pixel's footprint on its plane
// (common/footprint.wgsl) where the light is near: what the reference's pixel area average sees.
// A point sample at the pixel's centre misses the peak of cos θ / d² when the light is within a
// few footprints of the surface: the peak is as wide as that distance and holds a finite flux
// (a point light 1 mm under the Cornell box's ceiling lit the image 45 % too dark at 32², 1 cm
// 56 % too bright). ∫ cos θ / d² dA over a planar patch is the solid angle it subtends at the
// light, so a point light's mean is exact; a spot's profile is taken at each patch's centre, on
// patches refined around the light's foot point on the plane, where the solid angle gathers.
// Elsewhere, and where a corner's ray misses the plane, the centre's value (a directional
// light's is constant over the plane).
fn pixel_irradiance(light: Light, px: vec2<i32>, s: Surface, la: LightAt) -> vec3<f32> {
  let centre = la.e * max(dot(s.normal, la.l), 0.0);
  if (view_is_ortho(frame)) {
    return centre;
  }
  var c: array<vec3<f32>, 4>;  // corners around the pixel: (0,0) (1,0) (1,1) (0,1)
  for (var k = 0; k < 4; k++) {
    let corner = vec2<f32>(f32((k ^ (k >> 1u)) & 1), f32(k >> 1u));
    let p = screen_plane_point(frame, vec2<f32>(px) + corner, s.position, s.normal);
    if (p.w == 0.0) {
      return centre;
    }
    c[k] = p.xyz;
  }
  let area = 0.5 * length(cross(c[2] - c[0], c[3] - c[1]));
  let size = max(distance(c[2], c[0]), distance(c[3], c[1]));
  if (size < NEAR_FOOTPRINT * la.dist || area <= 0.0) {
    return centre;
  }
  // the light's foot point in the footprint's coordinates (as a parallelogram), clamped into it
  let o = light.position.xyz;
  let q = o - s.normal * dot(o - s.position, s.normal) - c[0];
  let eu = c[1] - c[0];
  let ev = c[3] - c[0];
  let m = mat2x2<f32>(dot(eu, eu), dot(eu, ev), dot(eu, ev), dot(ev, ev));
  let det = determinant(m);
  var foot = vec2<f32>(0.5);
  if (det > 0.0) {
    let b = vec2<f32>(dot(eu, q), dot(ev, q));
    foot = clamp(vec2<f32>(m[1].y * b.x - m[1].x * b.y, m[0].x * b.y - m[0].y * b.x) / det,
                 vec2<f32>(0.0), vec2<f32>(1.0));
  }
  let levels = footprint_levels(size, abs(dot(o - s.position, s.normal)));
  var sum = vec3<f32>(0.0);
  var lo = vec2<f32>(0.0);
  var side = 1.0;
  let g = f32(FOOTPRINT_GRID);
  for (var level = 0; level < levels; level++) {
    let step = side / g;
    // the half × half patches centred nearest the foot point: the next level's region
    let half = FOOTPRINT_GRID / 2;
    let inner = clamp(vec2<i32>(round((foot - lo) / step)) - half / 2, vec2<i32>(0),
                      vec2<i32>(FOOTPRINT_GRID - half));
    let last = level == levels - 1;
    for (var j = 0; j < FOOTPRINT_GRID; j++) {
      for (var i = 0; i < FOOTPRINT_GRID; i++) {
        let split = vec2<i32>(i, j) - inner;
        if (!last && all(split >= vec2<i32>(0)) && all(split < vec2<i32>(half))) {
          continue;  // split at the next level
        }
        sum += patch_flux(light, c, lo + vec2<f32>(f32(i), f32(j)) * step, step);
      }
    }
    lo += vec2<f32>(inner) * step;
    side = f32(half) * step;
  }
  return sum / area;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(direct_out);
  if (any(gid.xy >= size)) {
    return;
  }
  let px = vec2<i32>(gid.xy);
  let s = read_surface(gbuffer_position, gbuffer_normal, gbuffer_material, px);
  var radiance = vec3<f32>(0.0);
  if (s.covered) {
    let light = frame_light(frame);
    let la = light_at(light, s.position);
    let v = normalize(frame.eye.xyz - s.position);
    let cos_l = dot(s.normal, la.l);
    if (cos_l > 0.0 && view_owns(frame, -la.l)) {
      let vis = pixel_shadow(shadow_map, frame, px, s.position, s.normal);
      radiance = brdf_eval(s.material, s.normal, la.l, v) * pixel_irradiance(light, px, s, la) * vis;
    }
  }
  textureStore(direct_out, px, vec4<f32>(radiance, 1.0));
}
