// Reflective shadow map (Dachsbacher & Stamminger 2005): one view of a light (a spot's cone, a
// point light's cube face, a directional light's orthographic view), each texel a VPL with
// world position, normal and reflected flux.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/raster.wgsl"
#include "common/texture.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> materials: array<Material>;
@group(0) @binding(2) var<storage, read> surface: array<u32>;  // albedo texels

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
  // derivatives first (uniform control flow): the texel's footprint picks the albedo's level,
  // so a VPL reflects the mean albedo of the surface it stands for
  let duv_dx = dpdx(in.uv);
  let duv_dy = dpdy(in.uv);
  let m = materials[in.material];
  let l = light_dir_at(frame, in.world);
  // Flux through the texel = I·falloff(θ)·Ω with Ω = A·cos³θ for a perspective map whose image
  // plane sits at unit distance (A = texel area there), or E·A for an orthographic one (A in the
  // world). Stored divided by A and by the light's flux unit (frame.rsm.z) so that float16 keeps
  // its precision in any scene unit and at any intensity; consumers multiply by
  // frame.light_cone.w · frame.rsm.z (vpl.wgsl). Summed over texels this is the power the light
  // sends onto the surfaces, times albedo (tests/test_rsm.py checks it). Fragments behind the
  // light (view_lights) receive nothing.
  // Smooth shading: the flux lands on the geometric surface but is reflected as lit at the
  // shading normal's angle (as the reference and Mitsuba shade): × cos θ_s / cos θ_g (1 on flat
  // meshes).
  let incident = select(vec3<f32>(0.0), view_flux_density(frame, -l), view_lights(frame, in.world));
  let n = smooth_toward(in.shading_normal, in.normal, l);
  let tilt = max(dot(n, l), 0.0) / max(dot(face_toward(in.normal, l), l), 1e-4);
  let albedo = albedo_at(m, in.uv, texture_lod(m, duv_dx, duv_dy));
  var out: RsmOut;
  out.position = vec4<f32>(in.world, 1.0);
  out.normal = vec4<f32>(n, m.diffuse_weight);
  out.flux = vec4<f32>(albedo * incident * tilt, m.alpha);
  return out;
}
