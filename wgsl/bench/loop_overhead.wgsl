// What one loop iteration costs by itself (counter, compare, branch; on lavapipe also its loop
// limiter and lane masks): an integer add per iteration, nothing else.
#include "bench/loop.wgsl"

@group(0) @binding(0) var<storage, read> params: BenchLoop;
@group(0) @binding(1) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  var sum = gid.x;
  let iterations = params.iterations;
  for (var i = 0u; i < iterations; i++) {
    sum = sum * 1664525u + i;
  }
  out[gid.x] = sum;
}
