// One G-buffer texel as a surface: position, normal facing the eye, material
// (position.w = 1 where covered; normal.w = diffuse weight; material = albedo, GGX α).

struct Surface {
  covered: bool,
  position: vec3<f32>,
  normal: vec3<f32>,
  material: Material,
}

fn read_surface(position: texture_2d<f32>, normal: texture_2d<f32>, material: texture_2d<f32>,
                px: vec2<i32>) -> Surface {
  var s: Surface;
  let p = textureLoad(position, px, 0);
  let n = textureLoad(normal, px, 0);
  let m = textureLoad(material, px, 0);
  s.covered = p.w > 0.0;
  s.position = p.xyz;
  s.normal = normalize(n.xyz);
  s.material.albedo = m.rgb;
  s.material.alpha = m.a;
  s.material.diffuse_weight = n.w;
  return s;
}
