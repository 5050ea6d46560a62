// Arithmetic throughput, one op per pipeline (the override OP, folded when the pipeline is made):
// four independent vec4 chains per invocation (16 values in flight: enough to hide an op's
// latency on SIMD lanes), each advanced every iteration by
//   OP_EXP:     exp(-x)                  1 exp,          [0, 1] into [0.37, 1]
//   OP_SIN_COS: sin(cos(x))              1 sin + 1 cos,  [0, 1] into [0.51, 0.85]
//   OP_ATAN2:   atan2(x, x + 1)          1 atan2 (the add is noise beside it), into [0, 0.47]
//   OP_RSQRT:   inverseSqrt(x)           1 (what sqrt, normalize, length, a division cost)
//   OP_FMA:     4 dependent fma(x, m, c) 4 FMA, unrolled because one iteration of a lavapipe loop
//                                        costs about 16 FMAs (loop_overhead.wgsl)
// so Python counts 16 × (ops per call) per iteration and invocation. No overflow, no denormals.
#include "bench/loop.wgsl"

const OP_EXP: u32 = 0u;
const OP_SIN_COS: u32 = 1u;
const OP_ATAN2: u32 = 2u;
const OP_RSQRT: u32 = 3u;
const OP_FMA: u32 = 4u;
override OP: u32 = OP_EXP;

@group(0) @binding(0) var<storage, read> params: BenchLoop;
@group(0) @binding(1) var<storage, read_write> out: array<f32>;

fn advance(x: vec4<f32>) -> vec4<f32> {
  switch OP {
    case OP_SIN_COS: {
      return sin(cos(x));
    }
    case OP_ATAN2: {
      return atan2(x, x + 1.0);
    }
    case OP_RSQRT: {
      return inverseSqrt(x);
    }
    case OP_FMA: {
      let m = vec4<f32>(0.999);
      let c = vec4<f32>(0.001);
      return fma(fma(fma(fma(x, m, c), m, c), m, c), m, c);
    }
    default: {
      return exp(-x);
    }
  }
}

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
