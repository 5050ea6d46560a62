// The lights of CONVENTIONS.md (spot, point, directional) as one struct, for a storage buffer
// array<Light> packed by vsgl_wgpu/scene/lights.py (`pack_lights`), and the light each one sends to a
// point: shared by the reference and the raster passes.

#include "common/spot.wgsl"

const LIGHT_SPOT: u32 = 0u;
const LIGHT_POINT: u32 = 1u;
const LIGHT_DIRECTIONAL: u32 = 2u;
const LIGHT_FAR: f32 = 1e30;  // LightAt.dist of a directional light: shadow rays run this far

struct Light {
  position: vec4<f32>,   // xyz: spot, point; w unused
  axis: vec4<f32>,       // spot: unit axis; directional: unit direction of travel
  intensity: vec4<f32>,  // spot: on-axis W/sr; point: W/sr; directional: irradiance W/m²
  cone: vec4<f32>,       // spot: cutoff, beam width (rad), cos(cutoff), 0
  kind: u32, _pad0: u32, _pad1: u32, _pad2: u32,
}

struct LightAt {
  l: vec3<f32>,  // unit direction from the point to the light
  dist: f32,     // distance to the light (LIGHT_FAR for a directional light)
  e: vec3<f32>,  // irradiance on a surface facing the light (times max(0, n·l) for a surface)
}

// Unshadowed: E(x) = e · max(0, n·l), with an occluder test along l up to dist.
fn light_at(light: Light, x: vec3<f32>) -> LightAt {
  if (light.kind == LIGHT_DIRECTIONAL) {
    return LightAt(-light.axis.xyz, LIGHT_FAR, light.intensity.xyz);
  }
  let to_light = light.position.xyz - x;
  let d2 = dot(to_light, to_light);
  let l = to_light * inverseSqrt(d2);
  var e = light.intensity.xyz / d2;
  if (light.kind == LIGHT_SPOT) {
    let cos_theta = dot(-l, light.axis.xyz);
    if (cos_theta > light.cone.z) {
      e *= spot_falloff(cos_theta, light.cone.x, light.cone.y);
    } else {
      e = vec3<f32>(0.0);  // outside the cone, without spot_falloff's atan2
    }
  }
  return LightAt(l, sqrt(d2), e);
}
