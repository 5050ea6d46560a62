// Per-frame constants shared by every pass (packed by name from Python: vsgl_wgpu/core/shaders.py
// reads this struct's layout, so this file is the single definition).
struct Frame {
  view_proj: mat4x4<f32>,        // world -> camera clip (WebGPU depth 0..1)
  light_view_proj: mat4x4<f32>,  // world -> spot clip: perspective over the cone, fov = 2 cutoff
  eye: vec4<f32>,                // camera position
  cam_right: vec4<f32>,          // r * tan(fov_y/2) * W/H   (CONVENTIONS.md pinhole)
  cam_up: vec4<f32>,             // u * tan(fov_y/2)
  cam_forward: vec4<f32>,        // f
  light_pos: vec4<f32>,
  light_axis: vec4<f32>,
  light_intensity: vec4<f32>,    // on-axis radiant intensity, W/sr per channel
  light_cone: vec4<f32>,         // cutoff (rad), beam width (rad), tan(cutoff), RSM texel area
  screen: vec4<f32>,             // W, H, 1/W, 1/H
  rsm: vec4<f32>,                // R, 1/R, 0, 0
  shadow: vec4<f32>,             // normal offset (texels), depth bias (texels), 0, 0
  exposure: f32,
}
