// Shadow map of one light view (vsgl_wgpu/frame/shadow.py): per texel the distance from the light
// to the nearest surface along the view's rays (light_distance), at a resolution of its own,
// sized from the receivers' footprint on screen, so that the RSM beside it can stay small.
#include "common/frame.wgsl"
#include "common/raster.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
  return raster_vertex(v, frame.light_view_proj);
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
  return vec4<f32>(light_distance(frame, in.world), 0.0, 0.0, 1.0);
}
