// What every loop microbenchmark reads: its loop count and address spread from a storage buffer,
// because lavapipe bakes uniform values that drive loops into the shader and the compiler folds
// constant loops (WGPU_NOTES.md). Shaders copy the count into a `let` before the loop: a storage
// load in the loop condition is repeated every iteration (loop_bound_load.wgsl measures it).
struct BenchLoop {
  iterations: u32,  // per invocation; lavapipe stops every loop past 65535 in total (Gpu.loop_cap)
  slots: u32,       // atomics: distinct counters the invocations spread over (1: all contend)
  stride: u32,      // atomics: words between two counters (16: one 64-byte cache line each)
  _pad: u32,
}
