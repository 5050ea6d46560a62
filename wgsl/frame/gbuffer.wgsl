// G-buffer: what the camera sees, per pixel centre: position, shading normal, albedo (textured
// materials filtered over the pixel's footprint) and α.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/raster.wgsl"
#include "common/texture.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> materials: array<Material>;
@group(0) @binding(2) var<storage, read> surface: array<u32>;  // albedo texels

struct GBufferOut {
  @location(0) position: vec4<f32>,
  @location(1) normal: vec4<f32>,
  @location(2) material: vec4<f32>,
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
  return raster_vertex(v, frame.view_proj);
}

@fragment
fn fs_main(in: VertexOut) -> GBufferOut {
  // derivatives first: WGSL allows them only in uniform control flow
  let duv_dx = dpdx(in.uv);
  let duv_dy = dpdy(in.uv);
  let m = materials[in.material];
  var out: GBufferOut;
  out.position = vec4<f32>(in.world, 1.0);
  // two-sided: the shading normal on the geometric side facing the eye (CONVENTIONS.md,
  // materials); the face normal itself on flat meshes
  let n = smooth_toward(in.shading_normal, in.normal, frame.eye.xyz - in.world);
  out.normal = vec4<f32>(n, m.diffuse_weight);
  out.material = vec4<f32>(albedo_at(m, in.uv, texture_lod(m, duv_dx, duv_dy)), m.alpha);
  return out;
}
