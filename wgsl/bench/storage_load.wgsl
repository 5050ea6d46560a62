// A light loop's loads: every invocation walks the same storage array (the address is the same in
// every lane), 4 floats per iteration. Lavapipe loads storage buffers lane by lane (WGPU_NOTES.md),
// so this is its cost per float of a loop over lights or VSGLs.
#include "bench/loop.wgsl"

@group(0) @binding(0) var<storage, read> params: BenchLoop;
@group(0) @binding(1) var<storage, read> data: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  var sum = vec4<f32>(0.0);
  let iterations = params.iterations;
  for (var i = 0u; i < iterations; i++) {
    sum += data[i];  // iterations ≤ arrayLength(&data)
  }
  out[gid.x] = dot(sum, vec4<f32>(1.0));
}
