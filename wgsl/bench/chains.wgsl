// The arithmetic microbenchmarks' loop: four independent vec4 chains (16 values per invocation
// in flight: enough to hide an op's latency on SIMD lanes), each advanced by `advance` every
// iteration. The including file defines `advance`, the op it measures, mapping [0, 1] into
// itself (no overflow, no denormals); Python counts 16 × (ops per call) per iteration.
#include "bench/loop.wgsl"

@group(0) @binding(0) var<storage, read> params: BenchLoop;
@group(0) @binding(1) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  var a = vec4<f32>(0.1, 0.2, 0.3, 0.4) + f32(gid.x & 255u) * 1e-4;
  var b = a + 0.05;
  var d = a + 0.15;
  var e = a + 0.25;
  let iterations = params.iterations;
  for (var i = 0u; i < iterations; i++) {
    a = advance(a);
    b = advance(b);
    d = advance(d);
    e = advance(e);
  }
  out[gid.x] = dot(a + b + d + e, vec4<f32>(1.0));
}
