// Deterministic random numbers: a PCG32 stream (RXS-M-XS output) per invocation, started from a
// hash of (pixel, pass, seed) so that a fixed seed reproduces an image bit for bit.
// Jarzynski & Olano, "Hash Functions for GPU Rendering", JCGT 9(3) 2020: `pcg` is their
// recommended 1-D hash and the same permutation is applied to the LCG state below.

fn pcg_hash(v: u32) -> u32 {
  let s = v * 747796405u + 2891336453u;
  let w = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
  return (w >> 22u) ^ w;
}

struct Rng {
  state: u32,
}

fn rng_seed(pixel: u32, pass_index: u32, seed: u32) -> Rng {
  return Rng(pcg_hash(pixel ^ pcg_hash(pass_index ^ pcg_hash(seed))));
}

// Uniform in [0, 1): the top 24 bits, so 1.0 is never returned.
fn rand1(rng: ptr<function, Rng>) -> f32 {
  let old = (*rng).state;
  (*rng).state = old * 747796405u + 2891336453u;
  let w = ((old >> ((old >> 28u) + 4u)) ^ old) * 277803737u;
  return f32(((w >> 22u) ^ w) >> 8u) * (1.0 / 16777216.0);
}

fn rand2(rng: ptr<function, Rng>) -> vec2<f32> {
  let a = rand1(rng);
  return vec2<f32>(a, rand1(rng));
}
