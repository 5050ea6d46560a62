// FMA throughput: four dependent FMAs per call, because one iteration of a lavapipe loop costs
// about as much as 16 FMAs (loop_overhead.wgsl). x -> 0.999 x + 0.001 converges to 1.
#include "bench/chains.wgsl"

fn advance(x: vec4<f32>) -> vec4<f32> {
  let m = vec4<f32>(0.999);
  let c = vec4<f32>(0.001);
  return fma(fma(fma(fma(x, m, c), m, c), m, c), m, c);
}
