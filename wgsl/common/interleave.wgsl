// Interleaved sampling's invocations class by class (ism_shade.wgsl, vsgl_shade_visible.wgsl):
// pixel class c = (y mod I)·I + (x mod I) sums its own subset of the lights. The dispatch covers
// I × I sub-images of the image, one per class, each padded to whole 8 × 8 workgroups
// (methods/ism/ism_shade.py class_major_size), so that a workgroup's invocations share their
// class and walk one list of lights, loading the same lights and texels of the same maps instead
// of I classes' side by side. Measured on lavapipe, Cornell box (bit-identical images):
// vsgl_shade_visible 0.70× its time at 128², 0.84× at 256², 0.78× at 512²; ism_shade, whose
// classes' VPLs lay in one array at stride I² already, 0.9× at 512², unchanged at 256².

// The pixel of invocation gid (past the image where the padding lies: the caller returns). The
// 8 is the callers' @workgroup_size(8, 8), core/passes.py WORKGROUP.
fn class_pixel(gid: vec2<u32>, size: vec2<u32>, il: u32) -> vec2<u32> {
  let span = ((size + il - 1u) / il + 7u) / 8u * 8u;
  return (gid % span) * il + gid / span;
}

fn pixel_class(px: vec2<u32>, il: u32) -> u32 {
  return (px.y % il) * il + px.x % il;
}
