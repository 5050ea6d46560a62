// A virtual spherical Gaussian light (Tokuyoshi 2015): a cluster of VPLs as a spatial Gaussian
// around its flux-weighted mean, emitting through one SG lobe. Needs sg.wgsl.
struct Vsgl {
  mean: vec3<f32>,       // μ = S_y / S_w (world space)
  inv_variance: f32,     // 1/σ², σ² = tr C / 2 (C below): per axis of the (planar) cluster
  axis: vec3<f32>,       // ξ = S_a / |S_a|: the SG lobe
  sharpness: f32,        // λ from r̄ = |S_a| / Σ w_g
  glossy: vec3<f32>,     // S_Φg / ∫G(λ) / (2πσ²): the SG lobe's radiance scale, RGB
  id: u32,               // stable across frames (its cluster, or its fis sample): a VSGL's
                         // own point window and interleave class (vsgl_shade_visible.wgsl)
  normal: vec3<f32>,     // Σ w_d n / Σ w_d, NOT normalised: Σ Φ_i/π max(0, n_i·ω) =
                         // S_Φd/π (n̄·ω) wherever every VPL faces ω (shrinks as normals spread)
  face_spread: f32,      // 1; 0 for a cluster on a convex crease (vsgl_build.wgsl convex): its
                         // VPLs seen as lying in every receiver's plane (spread_along4)
  diffuse: vec3<f32>,    // S_Φd / π / (2πσ²): the clamped cosine's radiance scale, RGB
  refine: u32,           // its sub-lights in the near list (vsgl_shade.wgsl near_weight4): the
                         // non-empty clusters two levels down (one above the leaves), ≤ 16
  // The VPLs' plane: p̂ = Σ w n / |Σ w n| (0 if they face every way) and the spread of their
  // positions along it, t = p̂ᵀCp̂, C = S_yy/S_w − μμᵀ. The isotropic Gaussian has σ² along
  // every direction; a cluster on a wall has almost none along the wall's normal
  // (vsgl_receive.wgsl in_front, facing_share).
  plane: vec3<f32>,
  thickness: f32,
  lobe_plane: vec3<f32>,  // the same for the VPLs of the SG lobe only: Σ w_g n normalised
  lobe_thickness: f32,    // (0 without a lobe), the side the lobe emits to (facing_share)
}

// nᵀCn for four receiver normals (components side by side), C taken as the VPLs' plane: t
// along p̂, the rest of tr C = 2σ² spread evenly within the plane (four floats to load per
// VSGL, against six for C itself; the plane is what in_front needs). 0 on a convex crease: the
// receivers near its mean lie on its faces, and every VPL of a convex solid's surface lies on
// or behind such a receiver's plane, so only those the mean stands in front of see it
// (in_front's ratio then rises from 0 at m = 0 as the mean's height does).
fn spread_along4(l: Vsgl, nx: vec4<f32>, ny: vec4<f32>, nz: vec4<f32>) -> vec4<f32> {
  let c = nx * l.plane.x + ny * l.plane.y + nz * l.plane.z;
  let c2 = c * c;
  let within = max(1.0 / l.inv_variance - 0.5 * l.thickness, 0.0);
  return l.face_spread * (within * (1.0 - c2) + l.thickness * c2);
}

struct VsglParams {
  count: u32,           // level and fis placements: the VSGLs to build; cut: the target N
  level: u32,           // level placement: the RSM mip level they are built from
  foreshortening: u32,  // 1: divide by |ω·n| (the seed document's formula); 0: face-on (code)
  lobes: u32,           // 1: diffuse VPLs as SG lobes too (the paper); 0: as clamped cosines
  clusters: u32,        // cut placement: clusters in the whole pyramid
  levels: u32,          // levels in the pyramid (R, R/2, ..., 1)
  glossy: u32,          // 1 if any VSGL can have an SG lobe (glossy reflectors, or lobes = 1)
  fis_kernel: u32,      // fis placement: 0 kernels by their PDF integral (Tokuyoshi 2016),
                        // 1 by the PDF at their centre (filtered importance sampling)
  fis_box: u32,         // fis placement: 1 the kernel is the cluster holding its centre, 0 a
                        // bilinear tent over four (as texture filtering gives)
  near_budget: u32,     // loop iterations a near-field invocation may spend on its VSGLs and
                        // their sub-lights (lavapipe's loop cap less its list's; 2³²−1 elsewhere)
  _pad1: u32,
  _pad2: u32,
}

// The amplitude of a spatial SG of sharpness λ = d²/σ² once λ is clamped to SG_MAX_SHARPNESS:
// λ_max/λ keeps its integral 2π/λ, so that a cluster far smaller than its distance (VPLs within
// a fraction of a millimetre of a spot that grazes a ceiling) shades as the point light it is;
// with amplitude 1 it shaded 13× the reference's indirect light (tests/test_vsgl.py).
fn vsgl_delta_scale(lambda: f32) -> f32 {
  return select(1.0, SG_MAX_SHARPNESS / lambda, lambda > SG_MAX_SHARPNESS);
}

fn vsgl_delta_scale4(lambda: vec4<f32>) -> vec4<f32> {
  return select(vec4<f32>(1.0), SG_MAX_SHARPNESS / lambda, lambda > vec4<f32>(SG_MAX_SHARPNESS));
}

// |Σ w n| / Σ w at which a cluster's VPLs face one way: normals within ~18° of their mean
// (vsgl_build.wgsl aligned; vsgl_shade.wgsl, a sub-light's own patch)
const COHERENT: f32 = 0.95;

// The near list holds NEAR_SUBLIGHTS slots per VSGL: its sub-lights (Vsgl.refine of them).
const NEAR_SUBLIGHTS: u32 = 16u;

// The VSGL list's header, written by the build: how many VSGLs the shading loops over.
const VSGL_CUT_HEADER: u32 = 4u;

// The interleave classes' VSGL slots (vsgl_visibility_classes.wgsl, read by
// vsgl_shade_visible.wgsl): I² ≤ 16 counts, then 16 offsets into the slots that follow.
const VSGL_CLASS_COUNTS: u32 = 0u;
const VSGL_CLASS_OFFSETS: u32 = 16u;
const VSGL_CLASS_SLOTS: u32 = 32u;
