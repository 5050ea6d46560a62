// Storage-buffer atomics throughput: each invocation runs `iterations` atomicAdd (atomic_add)
// or atomicMin (atomic_min) on counter (invocation mod slots) × stride; slots = 1 is every lane
// on one address (a counter), slots = invocations with a 64-byte stride is no contention.
#include "bench/loop.wgsl"

@group(0) @binding(0) var<storage, read> params: BenchLoop;
@group(0) @binding(1) var<storage, read_write> counters: array<atomic<u32>>;

fn slot(gid: vec3<u32>) -> u32 {
  return (gid.x % params.slots) * params.stride;
}

@compute @workgroup_size(64)
fn atomic_add(@builtin(global_invocation_id) gid: vec3<u32>) {
  let s = slot(gid);
  let iterations = params.iterations;
  for (var i = 0u; i < iterations; i++) {
    atomicAdd(&counters[s], 1u);
  }
}

@compute @workgroup_size(64)
fn atomic_min(@builtin(global_invocation_id) gid: vec3<u32>) {
  let s = slot(gid);
  // a falling value, so that every atomicMin stores (a splat's nearer depth)
  let iterations = params.iterations;
  for (var i = 0u; i < iterations; i++) {
    atomicMin(&counters[s], 0xffffffffu - i * 64u - (gid.x & 63u));
  }
}
