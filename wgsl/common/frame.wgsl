// Per-frame constants shared by every pass (packed by name from Python: vsgl_wgpu/core/shaders.py
// reads this struct's layout, so this file is the single definition). The light fields describe
// one raster view of one light (vsgl_wgpu/frame/uniforms.py): a spot's cone, one cube face of a
// point light, or a directional light's orthographic view; each view has its own Frame.
#include "common/light.wgsl"

struct Frame {
  view_proj: mat4x4<f32>,        // world -> camera clip (WebGPU depth 0..1)
  light_view_proj: mat4x4<f32>,  // world -> the light view's clip space
  eye: vec4<f32>,                // camera position
  cam_right: vec4<f32>,          // r * tan(fov_y/2) * W/H   (CONVENTIONS.md pinhole)
  cam_up: vec4<f32>,             // u * tan(fov_y/2)
  cam_forward: vec4<f32>,        // f
  light_pos: vec4<f32>,          // perspective: the light; orthographic: the near plane's centre
  light_axis: vec4<f32>,         // the view's direction (spot axis, cube face, direction of travel)
  light_intensity: vec4<f32>,    // W/sr (spot on-axis, point) or W/m² (directional)
  light_cone: vec4<f32>,         // spot cutoff, beam width (rad); tan(half fov) or half side; texel area
  light_kind: vec4<u32>,         // LIGHT_SPOT, LIGHT_POINT (a cube face) or LIGHT_DIRECTIONAL
  screen: vec4<f32>,             // W, H, 1/W, 1/H
  rsm: vec4<f32>,                // R, 1/R, flux unit of the RSM's flux texture (rsm.wgsl), 0
  shadow: vec4<f32>,             // normal offset, depth bias (shadow-map texels), rays per pixel side, 0
  exposure: f32,
}

fn view_is_ortho(f: Frame) -> bool {
  return f.light_kind.x == LIGHT_DIRECTIONAL;
}

// The light of this view as common/light.wgsl's struct (for light_at).
fn frame_light(f: Frame) -> Light {
  return Light(f.light_pos, f.light_axis, f.light_intensity,
               vec4<f32>(f.light_cone.x, f.light_cone.y, cos(f.light_cone.x), 0.0),
               f.light_kind.x, 0u, 0u, 0u);
}

// Unit direction from y toward the light.
fn light_dir_at(f: Frame, y: vec3<f32>) -> vec3<f32> {
  if (view_is_ortho(f)) {
    return -f.light_axis.xyz;
  }
  return normalize(f.light_pos.xyz - y);
}

// Whether y may receive this view's light: a perspective view lights only what lies in front of
// the light. A surface whose plane holds the light is rasterised edge-on, and its fragments'
// interpolated positions fall on both sides of the light and on it: there the direction to the
// light was NaN and the VPL's area negative, which made the RSM gather NaN.
fn view_lights(f: Frame, y: vec3<f32>) -> bool {
  return view_is_ortho(f) || dot(y - f.light_pos.xyz, f.light_axis.xyz) > 0.0;
}

// Distance from the light along its ray through y (orthographic: depth from the near plane):
// what a shadow map compares.
fn light_distance(f: Frame, y: vec3<f32>) -> f32 {
  if (view_is_ortho(f)) {
    return dot(y - f.light_pos.xyz, f.light_axis.xyz);
  }
  return distance(y, f.light_pos.xyz);
}

// Whether this view lights direction w (from the light): a cube face only its own frustum, the
// directions whose dominant axis is the face's, so the six faces partition the sphere.
fn view_owns(f: Frame, w: vec3<f32>) -> bool {
  if (f.light_kind.x != LIGHT_POINT) {
    return true;
  }
  let a = abs(w);
  return dot(w, f.light_axis.xyz) >= max(a.x, max(a.y, a.z));
}

// The light's flux through RSM texels toward w (unit, from the light), per texel area (rsm.wgsl):
// perspective I·profile(θ)·cos³θ (the texel's solid angle is A·cos³θ), orthographic E; in units
// of f.rsm.z (the light's brightest channel), so that it lies in [0, 1] for any scene unit and
// intensity (float16 storage).
fn view_flux_density(f: Frame, w: vec3<f32>) -> vec3<f32> {
  let unit = f.light_intensity.rgb / f.rsm.z;
  if (view_is_ortho(f)) {
    return unit;
  }
  let c = dot(w, f.light_axis.xyz);
  var profile = 1.0;
  if (f.light_kind.x == LIGHT_SPOT) {
    profile = spot_falloff(c, f.light_cone.x, f.light_cone.y);
  }
  return unit * profile * c * c * c;
}

// World size at y of one texel of a map of side `size` over this view (perspective: at y's
// depth along the axis).
fn view_texel_world(f: Frame, y: vec3<f32>, size: f32) -> f32 {
  let t = 2.0 * f.light_cone.z / size;
  if (view_is_ortho(f)) {
    return t;
  }
  return t * max(dot(y - f.light_pos.xyz, f.light_axis.xyz), 1e-6);
}
