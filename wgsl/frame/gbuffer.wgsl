// G-buffer: what the camera sees, per pixel centre.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/raster.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> materials: array<Material>;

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
  let m = materials[in.material];
  var out: GBufferOut;
  out.position = vec4<f32>(in.world, 1.0);
  // two-sided: the face normal flipped toward the eye (CONVENTIONS.md, materials)
  out.normal = vec4<f32>(face_toward(in.normal, frame.eye.xyz - in.world), m.diffuse_weight);
  out.material = vec4<f32>(m.albedo, m.alpha);
  return out;
}
