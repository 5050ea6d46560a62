// A pixel's footprint on a receiver's plane: where the camera rays through points of the pixel
// meet the plane through the surface point the pixel's centre sees. The reference averages every
// pixel over its area (CONVENTIONS.md); the raster passes average over this footprint. Needs
// frame.wgsl.

// The point where the camera ray through screen position `sub` (in pixels) meets the plane
// through x of normal n; w = 0 where the ray is nearly parallel to the plane or meets it behind
// the eye.
fn screen_plane_point(f: Frame, sub: vec2<f32>, x: vec3<f32>, n: vec3<f32>) -> vec4<f32> {
  let uv = sub * f.screen.zw;
  let d = f.cam_forward.xyz + (2.0 * uv.x - 1.0) * f.cam_right.xyz
        + (1.0 - 2.0 * uv.y) * f.cam_up.xyz;
  let dn = dot(d, n);
  if (abs(dn) <= 1e-6 * length(d)) {
    return vec4<f32>(x, 0.0);
  }
  let t = dot(x - f.eye.xyz, n) / dn;
  return vec4<f32>(f.eye.xyz + d * t, select(0.0, 1.0, t > 0.0));
}

// Solid angle of triangle (o + a, o + a + e1, o + a + e2) seen from o, a the vector from o to its
// first corner (Van Oosterom & Strackee 1983), unsigned. a·(b × c) is taken as a·(e1 × e2), the
// same number without the cancellation of crossing two nearly parallel long vectors.
fn triangle_solid_angle(a: vec3<f32>, e1: vec3<f32>, e2: vec3<f32>) -> f32 {
  let b = a + e1;
  let c = a + e2;
  let la = length(a);
  let lb = length(b);
  let lc = length(c);
  let num = dot(a, cross(e1, e2));
  let den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
  return abs(2.0 * atan2(num, den));
}
