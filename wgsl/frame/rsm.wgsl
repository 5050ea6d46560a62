// Reflective shadow map (Dachsbacher & Stamminger 2005): the spot's view, each texel a VPL with
// world position, normal and reflected flux.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/spot.wgsl"
#include "common/raster.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> materials: array<Material>;

struct RsmOut {
  @location(0) position: vec4<f32>,
  @location(1) normal: vec4<f32>,
  @location(2) flux: vec4<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
  return raster_vertex(v, frame.light_view_proj);
}

@fragment
fn fs_main(in: VertexOut) -> RsmOut {
  let m = materials[in.material];
  let to_p = in.world - frame.light_pos.xyz;
  let cos_theta = dot(normalize(to_p), frame.light_axis.xyz);
  // Flux through the texel = I·falloff(θ)·Ω with Ω = A·cos³θ for a perspective map whose image
  // plane sits at unit distance (A = texel area there). Stored divided by A so that float16
  // keeps its precision; consumers multiply by frame.light_cone.w. Summed over texels this is the
  // power the spot sends onto the surfaces, times albedo (tests/test_rsm.py checks it).
  let incident = frame.light_intensity.rgb
               * spot_falloff(cos_theta, frame.light_cone.x, frame.light_cone.y)
               * cos_theta * cos_theta * cos_theta;
  var out: RsmOut;
  out.position = vec4<f32>(in.world, 1.0);
  out.normal = vec4<f32>(face_toward(in.normal, -to_p), m.diffuse_weight);
  out.flux = vec4<f32>(m.albedo * incident, m.alpha);
  return out;
}
