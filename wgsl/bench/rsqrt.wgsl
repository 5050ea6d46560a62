// inverseSqrt throughput (what sqrt, normalize, length and divisions cost): one per call
// (x -> 1/sqrt(x) converges to 1 from [0.1, 1]).
#include "bench/chains.wgsl"

fn advance(x: vec4<f32>) -> vec4<f32> {
  return inverseSqrt(x);
}
