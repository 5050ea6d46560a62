// VSGL visibility, the shading's interleave classes: the slots of the VSGLs whose stable id
// hashes to class c (mod I²), in slot order, so that vsgl_shade_visible.wgsl loops over its
// pixel's class alone. Testing every VSGL's id per pixel instead was ~80 % of that pass on
// lavapipe at I = 4 (glossy_receiver 64×48: 47 ms against 8.6 ms for a loop over a class's
// slots). One invocation per class, two dispatches: the counts, then each class's slots at the
// sum of the counts before it; in slot order, so the shading sums in the same order as before.
// The layout of `classes`: VSGL_CLASS_* in vsgl.wgsl.
#include "common/random.wgsl"
#include "common/brdf.wgsl"
#include "common/sg.wgsl"
#include "common/vsgl.wgsl"
#include "common/ism_params.wgsl"

@group(0) @binding(0) var<storage, read> ism: IsmParams;
@group(0) @binding(1) var<storage, read> vsgls: array<Vsgl>;
@group(0) @binding(2) var<storage, read> cut: array<u32>;  // cut[0]: how many VSGLs
@group(0) @binding(3) var<storage, read_write> classes: array<u32>;

@compute @workgroup_size(16)
fn count_classes(@builtin(local_invocation_index) c: u32) {
  let stride = ism.interleave * ism.interleave;
  var n = 0u;
  if (c < stride) {
    let count = cut[0];
    for (var j = 0u; j < count; j++) {
      n += select(0u, 1u, pcg_hash(vsgls[j].id) % stride == c);
    }
  }
  classes[VSGL_CLASS_COUNTS + c] = n;
}

@compute @workgroup_size(16)
fn place_classes(@builtin(local_invocation_index) c: u32) {
  let stride = ism.interleave * ism.interleave;
  if (c >= stride) {
    return;
  }
  var at = VSGL_CLASS_SLOTS;
  for (var k = 0u; k < c; k++) {
    at += classes[VSGL_CLASS_COUNTS + k];
  }
  classes[VSGL_CLASS_OFFSETS + c] = at;
  let count = cut[0];
  for (var j = 0u; j < count; j++) {
    if (pcg_hash(vsgls[j].id) % stride == c) {
      classes[at] = j;
      at++;
    }
  }
}
