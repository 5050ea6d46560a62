// Storage-buffer bandwidth: one vec4 read and one written per invocation (bytes = 32 × n).

@group(0) @binding(0) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> dst: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (gid.x < arrayLength(&dst)) {
    dst[gid.x] = src[gid.x];
  }
}
