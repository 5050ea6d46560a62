// Vertex input shared by the raster passes (G-buffer from the camera, RSM and shadow map from a
// light view):
// de-indexed triangles carrying their face normal and material, and in a second vertex buffer
// their shading normal and UV (vsgl_wgpu/scene/gpu_scene.py).

struct VertexIn {
  @location(0) position: vec3<f32>,
  @location(1) normal: vec3<f32>,
  @location(2) material: u32,
  @location(3) shading_normal: vec3<f32>,
  @location(4) uv: vec2<f32>,
}

struct VertexOut {
  @builtin(position) clip: vec4<f32>,
  @location(0) world: vec3<f32>,
  @location(1) @interpolate(flat) normal: vec3<f32>,
  @location(2) @interpolate(flat) material: u32,
  @location(3) shading_normal: vec3<f32>,  // interpolated, not normalised (smooth_toward does)
  @location(4) uv: vec2<f32>,
}

fn raster_vertex(v: VertexIn, view_proj: mat4x4<f32>) -> VertexOut {
  var out: VertexOut;
  out.clip = view_proj * vec4<f32>(v.position, 1.0);
  out.world = v.position;
  out.normal = v.normal;
  out.material = v.material;
  out.shading_normal = v.shading_normal;
  out.uv = v.uv;
  return out;
}
