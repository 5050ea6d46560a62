// VSGL shading with y → x visibility (an extension: Tokuyoshi 2015 lists the missing visibility
// as a limitation). Every VSGL has an imperfect shadow map splatted from the scene's shared
// point cloud at its mean, facing its mean normal (vsgl_visibility_vpls.wgsl, then the ISM
// splat and pull-push passes); each pixel–VSGL pair is the analytic light of vsgl_receive.wgsl
// times the ISM lookup of ism_lookup.wgsl (receiver-plane test, 2×2 percentage-closer filter).
// One pixel per invocation: the per-pair lookup indexes each light's own tile, so the block
// layout of vsgl_shade.wgsl (one light load shared by 32 pixels) buys little here.
// Interleaved sampling as in ism_shade.wgsl: pixel class c = (y mod I)·I + (x mod I) sums the
// VSGLs whose stable id hashes to c (mod I²; their slots from vsgl_visibility_classes.wgsl),
// weighted by N / (their count), with and without their visibility; the geometry-aware blur
// (rsm_blur.wgsl) averages the I² classes of both, and vsgl_shadow_ratio.wgsl scales every
// VSGL's unshadowed light (vsgl_shade.wgsl) by their ratio. By id, not by slot: a cut's slots
// shift as the light moves, and classes by slot flickered 0.067 per 1 mm step of the Cornell
// box's spot against 0.010 by id (metrics.flicker_steps). On lavapipe a pair costs ~20× the
// block kernel's (Vsgl loads lane by lane, measured: Cornell box 128², 1 187 ms against 35 ms
// for all pairs), hence I = 4. Staging each batch of the class's VSGLs in workgroup memory, as
// vsgl_shade.wgsl's shade_pixels does, made the pass 1.7× slower on lavapipe (its barriers;
// bit-identical), so the lights are read from the storage buffer.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/gbuffer_read.wgsl"
#include "common/sg.wgsl"
#include "common/vsgl.wgsl"
#include "common/vsgl_receive.wgsl"
#include "common/ism_params.wgsl"
#include "common/ism_lookup.wgsl"
#include "common/interleave.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: VsglParams;
@group(0) @binding(2) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(3) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(4) var gbuffer_material: texture_2d<f32>;
@group(0) @binding(5) var<storage, read> vsgls: array<Vsgl>;
@group(0) @binding(6) var<storage, read> cut: array<u32>;  // cut[0]: how many VSGLs
@group(0) @binding(7) var<storage, read> ism: IsmParams;    // the tiles: one per VSGL
@group(0) @binding(8) var<storage, read> tiles: array<IsmVpl>;
@group(0) @binding(9) var<storage, read> depth: array<u32>;
@group(0) @binding(10) var indirect_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(11) var unshadowed_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(12) var<storage, read> classes: array<u32>;  // counts, offsets, slots

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(indirect_out);
  let il = ism.interleave;
  let px = class_pixel(gid.xy, size, il);
  if (any(px >= size)) {
    return;
  }
  let r = receiver(px);
  var radiance = vec3<f32>(0.0);
  var unshadowed = vec3<f32>(0.0);
  if (r.s.covered) {
    // lights past the atlas (a cut longer than its capacity) are shaded unoccluded
    let count = cut[0];
    let shadowed = min(count, ism.vpl_count);
    let cls = pixel_class(px, il);
    let k = ism_lookup_settings();
    let in_class = classes[VSGL_CLASS_COUNTS + cls];
    let first = classes[VSGL_CLASS_OFFSETS + cls];
    for (var m = 0u; m < in_class; m++) {
      let j = classes[first + m];
      var c = vsgl_light(vsgls[j], r);
      unshadowed += c;
      if (j < shadowed && any(c > vec3<f32>(0.0))) {
        // the two fields, not the 16-word IsmVpl: loads are lane by lane on lavapipe
        c *= ism_visibility(k, j, tiles[j].position, tiles[j].normal, r.s.position, r.s.normal);
      }
      radiance += c;
    }
    let scale = f32(count) / f32(max(in_class, 1u)) * r.s.material.albedo;
    radiance *= scale;
    unshadowed *= scale;
  }
  textureStore(indirect_out, vec2<i32>(px), vec4<f32>(radiance, 1.0));
  textureStore(unshadowed_out, vec2<i32>(px), vec4<f32>(unshadowed, 1.0));
}
