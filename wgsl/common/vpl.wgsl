// Virtual point lights from RSM texels (Keller 1997; Dachsbacher & Stamminger 2005), and the
// radiance one of them sends to a receiver. Needs brdf.wgsl and gbuffer_read.wgsl (Surface).

struct Vpl {
  covered: bool,
  position: vec3<f32>,
  normal: vec3<f32>,     // faces the light
  flux: vec3<f32>,       // albedo · Φ_in [W]: the texel's reflected flux
  shape: Material,       // the reflector's BRDF with albedo 1 (albedo is in `flux`)
  area: f32,             // surface area the texel covers: A·cos³θ·d_l² / cos_p
}

fn read_vpl(rsm_position: texture_2d<f32>, rsm_normal: texture_2d<f32>,
            rsm_flux: texture_2d<f32>, texel: vec2<i32>, f: Frame) -> Vpl {
  var vpl: Vpl;
  let p = textureLoad(rsm_position, texel, 0);
  let n = textureLoad(rsm_normal, texel, 0);
  let flux = textureLoad(rsm_flux, texel, 0);
  vpl.covered = p.w > 0.0 && view_lights(f, p.xyz);  // not an edge-on fragment behind the light
  vpl.position = p.xyz;
  vpl.normal = normalize(n.xyz);
  // stored as flux / texel area in units of f.rsm.z (rsm.wgsl); the product first, so that
  // tiny lights do not leave float32's normal range
  vpl.flux = flux.rgb * (f.light_cone.w * f.rsm.z);
  vpl.shape.albedo = vec3<f32>(1.0);
  vpl.shape.alpha = flux.a;
  vpl.shape.diffuse_weight = n.w;
  let cos_p = max(dot(vpl.normal, light_dir_at(f, p.xyz)), 1e-3);
  if (view_is_ortho(f)) {
    vpl.area = f.light_cone.w / cos_p;  // a world-space texel, projected onto the surface
  } else {
    let to_vpl = p.xyz - f.light_pos.xyz;
    let d2 = dot(to_vpl, to_vpl);
    let cos_axis = dot(to_vpl, f.light_axis.xyz) * inverseSqrt(d2);
    vpl.area = f.light_cone.w * cos_axis * cos_axis * cos_axis * d2 / cos_p;
  }
  return vpl;
}

// Where x falls in the RSM, in texel units (row 0 at the top).
// Receivers outside the light view's frustum (e.g. the ceiling above a spot aimed down) get the
// nearest point of the map, and receivers behind the light's plane (where the projection is
// meaningless) the map's centre: the gathers around it still light them.
fn rsm_coords(f: Frame, x: vec3<f32>) -> vec2<f32> {
  let clip = f.light_view_proj * vec4<f32>(x, 1.0);
  if (clip.w <= 0.0) {
    return vec2<f32>(0.5 * f.rsm.x);
  }
  let ndc = clamp(clip.xy / clip.w, vec2<f32>(-1.0), vec2<f32>(1.0));
  return vec2<f32>(0.5 * ndc.x + 0.5, 0.5 - 0.5 * ndc.y) * f.rsm.x;
}

// Answers to the VPL singularity (REFERENCE.md): the VPL is moved `offset`·sqrt(area) behind its
// surface (along −n_p), and d² is clamped to at least `clamp`·area, i.e. a VPL never lights a
// receiver more strongly than a disc of its own size would (clamp = 1/π is that disc's bound).
struct VplGuard {
  offset: f32,
  clamp: f32,
}

// L(x → v) = f_x(ω, v) · I_p(−ω) · cos_x / d², I_p(ω') = Φ_p · f_p(l_p, ω') · cos_p(ω'), with
// l_p the direction from the VPL to the light (light_dir_at).
fn vpl_radiance(vpl: Vpl, l_p: vec3<f32>, s: Surface, v: vec3<f32>, g: VplGuard)
    -> vec3<f32> {
  let y = vpl.position - vpl.normal * (g.offset * sqrt(vpl.area));
  let to_vpl = y - s.position;
  let d2 = dot(to_vpl, to_vpl);
  let w = to_vpl * inverseSqrt(max(d2, 1e-20));
  let cos_x = dot(s.normal, w);
  let cos_p = -dot(vpl.normal, w);
  if (cos_x <= 0.0 || cos_p <= 0.0) {
    return vec3<f32>(0.0);
  }
  let emit = vpl.flux * brdf_eval(vpl.shape, vpl.normal, l_p, -w) * cos_p;
  return brdf_eval(s.material, s.normal, w, v) * emit * (cos_x / max(d2, g.clamp * vpl.area));
}
