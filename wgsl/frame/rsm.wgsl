// Reflective shadow map (Dachsbacher & Stamminger 2005): one view of a light (a spot's cone, a
// point light's cube face, a directional light's orthographic view), each texel a VPL with
// world position, normal and reflected flux.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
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
  let l = light_dir_at(frame, in.world);
  // Flux through the texel = I·falloff(θ)·Ω with Ω = A·cos³θ for a perspective map whose image
  // plane sits at unit distance (A = texel area there), or E·A for an orthographic one (A in the
  // world). Stored divided by A and by the light's flux unit (frame.rsm.z) so that float16 keeps
  // its precision in any scene unit and at any intensity; consumers multiply by
  // frame.light_cone.w · frame.rsm.z (vpl.wgsl). Summed over texels this is the power the light
  // sends onto the surfaces, times albedo (tests/test_rsm.py checks it). Fragments behind the
  // light (view_lights) receive nothing.
  let incident = select(vec3<f32>(0.0), view_flux_density(frame, -l), view_lights(frame, in.world));
  var out: RsmOut;
  out.position = vec4<f32>(in.world, 1.0);
  out.normal = vec4<f32>(face_toward(in.normal, l), m.diffuse_weight);
  out.flux = vec4<f32>(m.albedo * incident, m.alpha);
  return out;
}
