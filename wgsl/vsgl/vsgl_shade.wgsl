// VSGL shading (Tokuyoshi 2015): indirect light at each pixel from every VSGL, analytically.
//
// Seen from x, a VSGL is a spatial Gaussian at distance d: the incident radiance is an SG toward
// its centre ω_c with sharpness d²/σ², scaled by the emission evaluated toward x (REFERENCE.md,
// the author's code), here a clamped cosine for the diffuse part and an SG lobe for the rest:
//   L_i(ω) = [S_Φd/π max(0, −n̄·ω_c) + S_Φg G(−ω_c; ξ, λ)/∫G] / (2πσ²) · G(ω; ω_c, d²/σ²)
// (face-on; `foreshortening` = 1 divides by |ω_c·n|, the seed document's variant).
// Diffuse receivers integrate it against the clamped cosine (Hill's fit); glossy receivers
// against the GGX NDF as an SG warped to the reflection direction (sharpness 2/α², amplitude
// 1/(πα²); warp λ/(4 n·v)), with Smith G1 at the product's axis and F = 1.
//
// Two shapes of the same sums (RenderSettings.kernel_shape, Gpu.kernel_shape): `shade_blocks`
// for CPU adapters, a block of pixels per invocation, and `shade_pixels` for GPUs, one pixel per
// invocation with the VSGLs staged in workgroup memory. On lavapipe shade_pixels took 40× the
// time of shade_blocks (Cornell box, 256², 588 VSGLs: 11.7 s against 0.29 s) and 14× on the
// glossy scene (all three pairs of lobes; 12.6 s against 0.90 s), measured on 2 shared cores.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/gbuffer_read.wgsl"
#include "common/sg.wgsl"
#include "common/vsgl.wgsl"
#include "common/vsgl_receive.wgsl"
#include "common/vpl.wgsl"
#include "common/patch.wgsl"
#include "common/cluster_tree.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: VsglParams;
@group(0) @binding(2) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(3) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(4) var gbuffer_material: texture_2d<f32>;
@group(0) @binding(5) var<storage, read> vsgls: array<Vsgl>;
@group(0) @binding(6) var<storage, read> cut: array<u32>;  // cut[0]: how many VSGLs
@group(0) @binding(7) var indirect_out: texture_storage_2d<rgba32float, write>;
// the near-field passes (near_blocks, near_pixels): the VSGLs' sub-lights, and the light loops'
// image they correct
@group(0) @binding(8) var<storage, read> near: array<Vsgl>;  // NEAR_SUBLIGHTS per VSGL
@group(0) @binding(9) var shaded: texture_2d<f32>;
// and the RSM, whose texels the sub-lights' own near fields read
@group(0) @binding(10) var rsm_position: texture_2d<f32>;
@group(0) @binding(11) var rsm_normal: texture_2d<f32>;
@group(0) @binding(12) var rsm_flux: texture_2d<f32>;
// and the cluster pyramid, whose clusters the sub-lights' own sub-lights are
@group(0) @binding(13) var<storage, read> clusters: array<Cluster>;

// Each invocation shades a block of BLOCK_X × BLOCK_Y pixels, so that one load of a VSGL serves
// BLOCK pairs: Mesa 22.3's llvmpipe loads a storage buffer lane by lane and float by float even
// at a uniform index (gallivm's emit_load_mem), ~0.6 ns per float per pixel-VSGL pair measured,
// i.e. 6 ns for the 10 floats the diffuse loop loaded then (14 since the VSGL's plane), 7× the
// pair's transcendentals. Measured per pair in one run (Cornell box, 128², 1024 VSGLs): 1 pixel
// 6.5 ns, 4×4 1.5, 4×8 1.3. GPUs
// broadcast a uniform-index load, and 32 pixels of registers per invocation would leave them few
// threads to hide latency with: they take shade_pixels.
const BLOCK_X: u32 = 4u;  // a row is one vec4 of pixels in the diffuse loop
const BLOCK_Y: u32 = 8u;  // shade_diffuse, add_block and shade_blocks name the eight rows
const BLOCK: u32 = BLOCK_X * BLOCK_Y;

// A row of the block, one pixel per component: the diffuse loop's receivers. Written as vec4s
// and named rows because NIR unrolls a loop over at most 4 pixels of this body, and pixels in an
// array a loop indexes stay in scratch memory (the diffuse loop ran 2.3× slower, measured).
struct Row {
  px: vec4<f32>, py: vec4<f32>, pz: vec4<f32>,  // positions
  nx: vec4<f32>, ny: vec4<f32>, nz: vec4<f32>,  // normals
}

struct Rgb4 {
  r: vec4<f32>, g: vec4<f32>, b: vec4<f32>,
}

fn row(r: ptr<function, array<Receiver, BLOCK>>, y: u32) -> Row {
  let a = (*r)[y * BLOCK_X].s;
  let b = (*r)[y * BLOCK_X + 1u].s;
  let c = (*r)[y * BLOCK_X + 2u].s;
  let d = (*r)[y * BLOCK_X + 3u].s;
  return Row(vec4<f32>(a.position.x, b.position.x, c.position.x, d.position.x),
             vec4<f32>(a.position.y, b.position.y, c.position.y, d.position.y),
             vec4<f32>(a.position.z, b.position.z, c.position.z, d.position.z),
             vec4<f32>(a.normal.x, b.normal.x, c.normal.x, d.normal.x),
             vec4<f32>(a.normal.y, b.normal.y, c.normal.y, d.normal.y),
             vec4<f32>(a.normal.z, b.normal.z, c.normal.z, d.normal.z));
}

// diffuse_scale · receive_diffuse for a row (face-on, without the receivers' w/π), times a
// weight per pixel: the spatial SG's axis ω_c = (μ − x)/d enters both cosines, so 1/d
// multiplies the two dot products instead.
fn add_diffuse(acc: Rgb4, l: Vsgl, q: Row, w: vec4<f32>) -> Rgb4 {
  let tx = l.mean.x - q.px;
  let ty = l.mean.y - q.py;
  let tz = l.mean.z - q.pz;
  let d2 = tx * tx + ty * ty + tz * tz;
  let rd = inverseSqrt(d2);
  let emit = max(-(tx * l.normal.x + ty * l.normal.y + tz * l.normal.z), vec4<f32>(0.0)) * rd;
  let m = tx * q.nx + ty * q.ny + tz * q.nz;
  let lambda = d2 * l.inv_variance;
  let f = emit * vsgl_delta_scale4(lambda)
        * sg_unit_clamped_cosine4(m * rd, min(lambda, vec4<f32>(SG_MAX_SHARPNESS)))
        * in_front4(m, spread_along4(l, q.nx, q.ny, q.nz), l.inv_variance) * w;
  return Rgb4(acc.r + l.diffuse.r * f, acc.g + l.diffuse.g * f, acc.b + l.diffuse.b * f);
}

fn rgb(a: Rgb4, i: u32) -> vec3<f32> {
  return vec3<f32>(a.r[i], a.g[i], a.b[i]);
}

// The block's eight rows, their sums and a weight per pixel, as named fields (an array that a
// loop indexes would stay in scratch memory, above).
struct Rows {
  q0: Row, q1: Row, q2: Row, q3: Row, q4: Row, q5: Row, q6: Row, q7: Row,
}

struct Sums {
  a0: Rgb4, a1: Rgb4, a2: Rgb4, a3: Rgb4, a4: Rgb4, a5: Rgb4, a6: Rgb4, a7: Rgb4,
}

struct Weights {
  w0: vec4<f32>, w1: vec4<f32>, w2: vec4<f32>, w3: vec4<f32>,
  w4: vec4<f32>, w5: vec4<f32>, w6: vec4<f32>, w7: vec4<f32>,
}

fn rows(r: ptr<function, array<Receiver, BLOCK>>) -> Rows {
  return Rows(row(r, 0u), row(r, 1u), row(r, 2u), row(r, 3u), row(r, 4u), row(r, 5u), row(r, 6u),
              row(r, 7u));
}

fn no_sums() -> Sums {
  let zero = vec4<f32>(0.0);
  let a = Rgb4(zero, zero, zero);
  return Sums(a, a, a, a, a, a, a, a);
}

fn uniform_weights(w: f32) -> Weights {
  let v = vec4<f32>(w);
  return Weights(v, v, v, v, v, v, v, v);
}

// add_diffuse for every row of the block, at the weights w times `sign`
fn add_diffuse_rows(a: Sums, l: Vsgl, q: Rows, w: Weights, sign: f32) -> Sums {
  return Sums(add_diffuse(a.a0, l, q.q0, sign * w.w0), add_diffuse(a.a1, l, q.q1, sign * w.w1),
              add_diffuse(a.a2, l, q.q2, sign * w.w2), add_diffuse(a.a3, l, q.q3, sign * w.w3),
              add_diffuse(a.a4, l, q.q4, sign * w.w4), add_diffuse(a.a5, l, q.q5, sign * w.w5),
              add_diffuse(a.a6, l, q.q6, sign * w.w6), add_diffuse(a.a7, l, q.q7, sign * w.w7));
}

// The pixels of row y get the row's sums times their w/π.
fn finish_row(r: ptr<function, array<Receiver, BLOCK>>,
              radiance: ptr<function, array<vec3<f32>, BLOCK>>, a: Rgb4, y: u32) {
  let k = y * BLOCK_X;
  (*radiance)[k] = rgb(a, 0u) * ((*r)[k].s.material.diffuse_weight / PI);
  (*radiance)[k + 1u] = rgb(a, 1u) * ((*r)[k + 1u].s.material.diffuse_weight / PI);
  (*radiance)[k + 2u] = rgb(a, 2u) * ((*r)[k + 2u].s.material.diffuse_weight / PI);
  (*radiance)[k + 3u] = rgb(a, 3u) * ((*r)[k + 3u].s.material.diffuse_weight / PI);
}

// The common loop: face-on diffuse clusters, the receivers' diffuse lobes.
fn shade_diffuse(r: ptr<function, array<Receiver, BLOCK>>,
                 radiance: ptr<function, array<vec3<f32>, BLOCK>>, count: u32) {
  let q = rows(r);
  let one = uniform_weights(1.0);
  var a = no_sums();
  for (var j = 0u; j < count; j++) {
    a = add_diffuse_rows(a, vsgls[j], q, one, 1.0);  // only the fields add_diffuse reads load
  }
  finish_row(r, radiance, a.a0, 0u);
  finish_row(r, radiance, a.a1, 1u);
  finish_row(r, radiance, a.a2, 2u);
  finish_row(r, radiance, a.a3, 3u);
  finish_row(r, radiance, a.a4, 4u);
  finish_row(r, radiance, a.a5, 5u);
  finish_row(r, radiance, a.a6, 6u);
  finish_row(r, radiance, a.a7, 7u);
}

// VSGL l's pairs with every pixel of the block, written out without a loop over the pixels:
// gallivm caps the iterations of all loops of a shader together at 65535
// (LP_MAX_TGSI_LOOP_ITERATIONS; loops NIR unrolls do not count), so a loop over the block's 32
// pixels per light would stop these loops at ~1000 lights (measured: glossy scene, 1412 VSGLs,
// 35-43 % of its indirect light left). The light loops themselves share the cap: the VSGL count
// times the loops that run must stay below it. `kind` is a constant at each call, so each loop
// keeps only its own code.
fn add_row(l: Vsgl, r: ptr<function, array<Receiver, BLOCK>>,
           radiance: ptr<function, array<vec3<f32>, BLOCK>>, y: u32, kind: u32) {
  let k = y * BLOCK_X;
  (*radiance)[k] += pair(l, (*r)[k], kind);
  (*radiance)[k + 1u] += pair(l, (*r)[k + 1u], kind);
  (*radiance)[k + 2u] += pair(l, (*r)[k + 2u], kind);
  (*radiance)[k + 3u] += pair(l, (*r)[k + 3u], kind);
}

fn add_block(l: Vsgl, r: ptr<function, array<Receiver, BLOCK>>,
             radiance: ptr<function, array<vec3<f32>, BLOCK>>, kind: u32) {
  add_row(l, r, radiance, 0u, kind);
  add_row(l, r, radiance, 1u, kind);
  add_row(l, r, radiance, 2u, kind);
  add_row(l, r, radiance, 3u, kind);
  add_row(l, r, radiance, 4u, kind);
  add_row(l, r, radiance, 5u, kind);
  add_row(l, r, radiance, 6u, kind);
  add_row(l, r, radiance, 7u, kind);
}

// Row y of the block read from the G-buffer (pixels past the edge repeat the last one): whether
// any pixel is covered, and any covered one glossy.
fn read_row(r: ptr<function, array<Receiver, BLOCK>>, origin: vec2<u32>, size: vec2<u32>,
            y: u32) -> vec2<bool> {
  let k = y * BLOCK_X;
  let p = origin + vec2<u32>(0u, y);
  (*r)[k] = receiver(min(p, size - 1u));
  (*r)[k + 1u] = receiver(min(p + vec2<u32>(1u, 0u), size - 1u));
  (*r)[k + 2u] = receiver(min(p + vec2<u32>(2u, 0u), size - 1u));
  (*r)[k + 3u] = receiver(min(p + vec2<u32>(3u, 0u), size - 1u));
  var flags = vec2<bool>(false);
  for (var i = k; i < k + BLOCK_X; i++) {
    let s = (*r)[i].s;
    flags = flags | vec2<bool>(s.covered, s.covered && s.material.diffuse_weight < 1.0);
  }
  return flags;
}

fn store(r: Receiver, radiance: vec3<f32>, px: vec2<u32>, size: vec2<u32>) {
  if (all(px < size)) {
    let c = select(vec3<f32>(0.0), radiance * r.s.material.albedo, r.s.covered);
    textureStore(indirect_out, vec2<i32>(px), vec4<f32>(c, 1.0));
  }
}

fn store_row(r: ptr<function, array<Receiver, BLOCK>>,
             radiance: ptr<function, array<vec3<f32>, BLOCK>>, origin: vec2<u32>,
             size: vec2<u32>, y: u32) {
  let k = y * BLOCK_X;
  let p = origin + vec2<u32>(0u, y);
  store((*r)[k], (*radiance)[k], p, size);
  store((*r)[k + 1u], (*radiance)[k + 1u], p + vec2<u32>(1u, 0u), size);
  store((*r)[k + 2u], (*radiance)[k + 2u], p + vec2<u32>(2u, 0u), size);
  store((*r)[k + 3u], (*radiance)[k + 3u], p + vec2<u32>(3u, 0u), size);
}

// The block's arrays are only ever indexed by constants (rows written out, loops over 4 pixels
// that NIR unrolls), so that they live in registers rather than scratch memory (glossy scene 16
// → 13 ns per pair, measured).
@compute @workgroup_size(8, 8)
fn shade_blocks(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(indirect_out);
  let origin = gid.xy * vec2<u32>(BLOCK_X, BLOCK_Y);
  if (any(origin >= size)) {
    return;
  }
  var r: array<Receiver, BLOCK>;
  var radiance: array<vec3<f32>, BLOCK>;
  let flags = read_row(&r, origin, size, 0u) | read_row(&r, origin, size, 1u)
            | read_row(&r, origin, size, 2u) | read_row(&r, origin, size, 3u)
            | read_row(&r, origin, size, 4u) | read_row(&r, origin, size, 5u)
            | read_row(&r, origin, size, 6u) | read_row(&r, origin, size, 7u);
  let count = cut[0];
  if (flags.x) {
    // One small loop per pair of lobes, so that the common case (diffuse clusters, diffuse
    // receiver) never carries the others' code: on lavapipe an untaken branch inside the light
    // loop still cost a third of its time (measured). The branches outside are uniform per
    // scene (params) or coherent per block.
    if (params.foreshortening == 0u) {
      shade_diffuse(&r, &radiance, count);
    } else {
      for (var j = 0u; j < count; j++) {
        add_block(vsgls[j], &r, &radiance, PAIR_DIFFUSE_FORESHORTENED);
      }
    }
    if (flags.y) {
      for (var j = 0u; j < count; j++) {
        add_block(vsgls[j], &r, &radiance, PAIR_GLOSSY_RECEIVER);
      }
    }
    if (params.glossy != 0u) {
      for (var j = 0u; j < count; j++) {
        add_block(vsgls[j], &r, &radiance, PAIR_LOBE);
      }
    }
  }
  store_row(&r, &radiance, origin, size, 0u);
  store_row(&r, &radiance, origin, size, 1u);
  store_row(&r, &radiance, origin, size, 2u);
  store_row(&r, &radiance, origin, size, 3u);
  store_row(&r, &radiance, origin, size, 4u);
  store_row(&r, &radiance, origin, size, 5u);
  store_row(&r, &radiance, origin, size, 6u);
  store_row(&r, &radiance, origin, size, 7u);
}

// The GPU shape: one pixel per invocation; the workgroup loads BATCH VSGLs at a time into
// workgroup memory, one per invocation, and every invocation shades its pixel against all of
// them, so that a VSGL is read from the storage buffer once per workgroup instead of once per
// pixel (the usual tiling of an all-pairs loop, e.g. GPU Gems 3 ch. 31's N-body tiles). One loop
// over the VSGLs that reloads every BATCH of them, not a loop of batches around a loop over a
// batch: lavapipe's cap of 65535 loop iterations (Gpu.loop_cap) counted the inner loop's exit
// tests too (measured: 64 000 lights lost 0.7 %, as L + 2⌈L/64⌉ iterations predicts), and one
// loop keeps the block shape's limit. One loop over the pairs of lobes too (vsgl_light): the
// untaken lobes' branches are coherent per warp on GPUs.
const BATCH: u32 = 64u;  // the workgroup's invocations; 64 VSGLs × 112 B = 7 KiB of the 16 KiB
var<workgroup> batch: array<Vsgl, BATCH>;

@compute @workgroup_size(8, 8)
fn shade_pixels(@builtin(global_invocation_id) gid: vec3<u32>,
                @builtin(local_invocation_index) lane: u32) {
  let size = textureDimensions(indirect_out);
  // invocations past the edge (clamped onto it) stay to the end: they load their share of
  // every batch, and the barriers need the whole workgroup (uniform control flow: j and count
  // are the same in every invocation)
  let r = receiver(min(gid.xy, size - 1u));
  let count = cut[0];
  var radiance = vec3<f32>(0.0);
  for (var j = 0u; j < count; j++) {
    let k = j % BATCH;
    if (k == 0u) {
      workgroupBarrier();  // every invocation is done with the previous batch
      if (j + lane < count) {
        batch[lane] = vsgls[j + lane];
      }
      workgroupBarrier();
    }
    if (r.s.covered) {
      radiance += vsgl_light(batch[k], r);
    }
  }
  store(r, radiance, gid.xy, size);
}

// The near field. A receiver within a few σ of a VSGL sees it cover a wide cone, over which the
// emission varies, and the light loops evaluate it at the mean's direction only. A floor cluster
// σ from a wall thus sees a receiver h ≪ σ up that wall at elevation h/σ, though its VPLs
// nearest the wall see it far higher: VSGL was 0.38-0.45× the reference in the lowest 5 mm of
// the Cornell blocks' faces and 0.65× at 5-10 mm (docs/contacts.md), where sixteen times the
// lights gave 0.97× and 1.00×. So near a VSGL its sub-lights, the clusters two pyramid levels
// down (σ/4), shade in its stead, as Lightcuts (Walter et al. 2005) refines its cut per receiver
// where a cluster's error is large: between d = 6σ and 3σ (λ = d²/σ² from 36 to 9) the VSGL's
// weight w goes from 1 to 0, the sub-lights' 1 − w the other way, so the image stays continuous,
// and the same between 4σ and 2σ from the VSGL's plane. Only the face-on diffuse light is
// refined: SG lobes integrate their emission over the spatial SG's directions already. Tried
// first: the emitter's cosine averaged over those directions, one light as before, which lifted
// the lowest 5 mm to 0.49-0.55× only and lit receivers in the cluster's own plane and behind
// convex edges (docs/contacts.md).
// The reach: first 2-4σ from the mean and 1-2σ from the plane, and no receiver whose normal
// lay within 37° of the plane's (as if only one in the plane, seeing every VPL edge-on, could
// be that near). That left the lowest 5 mm at 0.84× and bright and dark spots along the blocks'
// bases: seen from a receiver h ≪ d up a face, a floor cluster's VPLs at d ± σ give ∝ 1/d³,
// whose mean over the cluster exceeds its value at the mean by 4σ²/d² to second order (+25 % at
// 4σ); the normals' test alone left the tall block's base dark in patches. Measured
// (tools/contacts.py, Cornell box 256², 64 spp, against the reference without visibility; the
// pass's time on lavapipe): relMSE in the contact band 0.0023 → 0.0006, over the image
// 0.00059 → 0.00027, the lowest 5 mm 0.84× → 0.95×, at 1.7-2× the time; the reach 2-4σ
// without the normals' test: 0.0011, 0.00036, 0.91× at 1.1×; every pair refined: 0.0006,
// 0.00027, 0.97×. Every sub-light shaded as the patch of surface it is instead of a Gaussian:
// no gain in those figures, at 4.6×; within the sub-lights' own near field only (below), the
// dots along the bases go.
const NEAR_FULL: f32 = 9.0;
const NEAR_START: f32 = 36.0;
const NEAR_PLANE_FULL: f32 = 2.0;   // the height over the VSGL's plane in σ, refined whole
const NEAR_PLANE_START: f32 = 4.0;  // and not at all
const NEAR_LIST: u32 = 128u;  // VSGLs a block (a pixel) refines at most; the rest as before

// The VSGL's own weight at a row's receivers (positions q.p): 1 away from it.
fn near_weight4(l: Vsgl, q: Row) -> vec4<f32> {
  let tx = q.px - l.mean.x;
  let ty = q.py - l.mean.y;
  let tz = q.pz - l.mean.z;
  let lambda = (tx * tx + ty * ty + tz * tz) * l.inv_variance;
  let far = (lambda - NEAR_FULL) * (1.0 / (NEAR_START - NEAR_FULL));
  let height = (abs(tx * l.plane.x + ty * l.plane.y + tz * l.plane.z) * sqrt(l.inv_variance)
                - NEAR_PLANE_FULL) * (1.0 / (NEAR_PLANE_START - NEAR_PLANE_FULL));
  return clamp(max(far, height), vec4<f32>(0.0), vec4<f32>(1.0));
}

fn near_weights(l: Vsgl, q: Rows) -> Weights {
  return Weights(near_weight4(l, q.q0), near_weight4(l, q.q1), near_weight4(l, q.q2),
                 near_weight4(l, q.q3), near_weight4(l, q.q4), near_weight4(l, q.q5),
                 near_weight4(l, q.q6), near_weight4(l, q.q7));
}

fn least(w: Weights) -> f32 {
  let m = min(min(min(w.w0, w.w1), min(w.w2, w.w3)), min(min(w.w4, w.w5), min(w.w6, w.w7)));
  return min(min(m.x, m.y), min(m.z, m.w));
}

fn complement(w: Weights) -> Weights {
  return Weights(1.0 - w.w0, 1.0 - w.w1, 1.0 - w.w2, 1.0 - w.w3, 1.0 - w.w4, 1.0 - w.w5,
                 1.0 - w.w6, 1.0 - w.w7);
}

fn product(a: Weights, b: Weights) -> Weights {
  return Weights(a.w0 * b.w0, a.w1 * b.w1, a.w2 * b.w2, a.w3 * b.w3, a.w4 * b.w4, a.w5 * b.w5,
                 a.w6 * b.w6, a.w7 * b.w7);
}

// The sub-lights' own near field: patches. A sub-light is a Gaussian as wide as its VPLs'
// spread, and Gaussians side by side that wide still peak at their means: seen from h ≪ σ up a
// face, the emitter's cosine at the mean, h/d, is large only where a mean lies by chance within
// about h of the face, so the blocks' bases carried a row of bright dots at the sub-lights'
// spacing (as the RSM's every-texel gather does at its texels': points are that limit; the
// reference is smooth). Within its own near field (near_weight4 of the sub-light) a sub-light
// therefore shades as the patch of surface it is, of constant radiance (common/patch.wgsl, as
// ism_near.wgsl shades its cells): its light-view footprint on its plane, scaled to its VPLs'
// spread, so that patches side by side sum to the surface they tile. A sub-light whose VPLs
// face several ways (a floor's texels and those of a lit face beside it, its mean in the air
// between them: at RSM 512² the row along every block's base) has no one plane to lay a patch
// on: it shades as its texels instead, each its own patch, up to 4 × 4 cells (above level 2,
// each cell its centre texel's patch widened to the cell). Not for receivers parallel to its
// plane (both give those nothing: in_front, the patches edge-on), with diffuse VPLs as SG lobes
// (`lobes`: no diffuse light to refine), or past the invocation's loop budget. Measured
// (tools/contacts.py --foot, a close-up of a Cornell block's base at ~0.45 mm a pixel, RSM 512²,
// 64 spp): the ripple along the base 0.9 and 1.4 mm up 0.240 and 0.165 → 0.044 and 0.020,
// the light there over the reference's 0.673 and 0.775 → 0.926 and 0.921; this pass 1.8-1.9×
// its time at the Cornell box's 256² on lavapipe, the frame 1.4-1.5× (interleaved runs), and
// at 128² the frame 1.4× at 256 VSGLs but 2-4× at 4-64, whose wide sub-lights reach most
// pixels: hence an option (`--vsgl-near patches`, the entry points near_*_patches), not the
// default.
const CELLS_SIDE: u32 = 4u;

// Sub-light s's cells: the first texel, their side in texels and their count a side (1: the
// sub-light's own patch). s.id is its cluster's index in the pyramid (vsgl_build.wgsl build).
struct Cells {
  first: vec2<i32>,
  stride: i32,
  side: u32,
}

fn faces_one_way(s: Vsgl) -> bool {
  return s.face_spread > 0.0 && length(s.normal) >= COHERENT;
}

fn sub_light_cells(s: Vsgl) -> Cells {
  let r = u32(frame.rsm.x);
  let m = cluster_level(s.id);
  let n = r >> m;
  let j = s.id - tree_offset(m);
  let side = select(min(1u << m, CELLS_SIDE), 1u, faces_one_way(s));
  return Cells(vec2<i32>(i32((j % n) << m), i32((j / n) << m)), i32((1u << m) / side), side);
}

// A patch of constant radiance (over the receiver's ∫cos, common/patch.wgsl).
struct Cell {
  centre: vec3<f32>,
  radiance: vec3<f32>,
  edges: Footprint,
  normal: vec3<f32>,  // the side it emits to
  least: f32,         // the height over it below which a receiver counts as on it: 1 % of a side
}

// Cell t of sub-light s: its own patch, or the patch of the cell's centre texel's VPL widened to
// `stride` texels a side, of the VPL's diffuse radiance Φ_d / (π A).
fn cell(s: Vsgl, c: Cells, t: u32) -> Cell {
  if (faces_one_way(s)) {
    let variance = 1.0 / s.inv_variance;
    let f = texel_footprint(frame, s.mean, s.plane, 1.0);
    // uniform over μ ± eu ± ev: σ² = tr C / 2 = (|eu|² + |ev|²) / 6
    let k = sqrt(6.0 * variance / max(dot(f.eu, f.eu) + dot(f.ev, f.ev), 1e-30));
    let e = Footprint(f.eu * k, f.ev * k);
    let area = max(4.0 * length(cross(e.eu, e.ev)), 1e-30);
    // S_Φd = diffuse · 2π²σ² (vsgl_from_cluster.wgsl), emitted as radiance S_Φd |n̄| / (π A)
    return Cell(s.mean, s.diffuse * (2.0 * PI * variance * length(s.normal) / area), e, s.plane,
                0.01 * sqrt(area));
  }
  let texel = c.first + vec2<i32>(i32(t % c.side), i32(t / c.side)) * c.stride + c.stride / 2;
  let vpl = read_vpl(rsm_position, rsm_normal, rsm_flux, texel, frame);
  let side = f32(c.stride);
  let radiance = vpl.flux * (vpl.shape.diffuse_weight / (PI * vpl.area));
  return Cell(vpl.position, select(vec3<f32>(0.0), radiance, vpl.covered),
              texel_footprint(frame, vpl.position, vpl.normal, 0.5 * side), vpl.normal,
              0.01 * side * sqrt(vpl.area));
}

// The irradiance at x (normal n) from cell c over its radiance, times w.
fn cell_light(c: Cell, x: vec3<f32>, n: vec3<f32>, w: f32) -> f32 {
  let d = c.centre - x;
  if (w <= 0.0 || -dot(c.normal, d) <= c.least) {
    return 0.0;
  }
  return w * patch_cosine(d, c.edges, n);
}

fn sum(a: Rgb4, b: Rgb4) -> Rgb4 {
  return Rgb4(a.r + b.r, a.g + b.g, a.b + b.b);
}

fn add_cell_light(acc: Rgb4, c: Cell, f: vec4<f32>) -> Rgb4 {
  return Rgb4(acc.r + c.radiance.r * f, acc.g + c.radiance.g * f, acc.b + c.radiance.b * f);
}

// A row's four receivers lit by cell c, at weights w.
fn add_cell(acc: Rgb4, c: Cell, q: Row, w: vec4<f32>) -> Rgb4 {
  return add_cell_light(acc, c, vec4<f32>(
      cell_light(c, vec3<f32>(q.px.x, q.py.x, q.pz.x), vec3<f32>(q.nx.x, q.ny.x, q.nz.x), w.x),
      cell_light(c, vec3<f32>(q.px.y, q.py.y, q.pz.y), vec3<f32>(q.nx.y, q.ny.y, q.nz.y), w.y),
      cell_light(c, vec3<f32>(q.px.z, q.py.z, q.pz.z), vec3<f32>(q.nx.z, q.ny.z, q.nz.z), w.z),
      cell_light(c, vec3<f32>(q.px.w, q.py.w, q.pz.w), vec3<f32>(q.nx.w, q.ny.w, q.nz.w), w.w)));
}

// Sub-light s's weight as a Gaussian at a row's receivers, its cells' the rest, where its light
// could matter: its irradiance bound Φ_d / (π d_min²), d_min = max(d − 2σ, σ), against `least`
// (ε times each receiver's light, refine_thresholds), Lightcuts' criterion (Walter et al. 2005:
// an error below ~2 % of a pixel's light is not seen), blended over the bound's first doubling
// so that the image stays continuous. Without it a block listed 62 sub-lights on average at the
// Cornell box's 256² (lavapipe: the pass 3.5× its time), mostly wide ones of dim regions
// whose near fields reach tens of centimetres.
fn gaussian_weight4(s: Vsgl, q: Row, least: vec4<f32>) -> vec4<f32> {
  if (params.lobes != 0u) {
    return vec4<f32>(1.0);
  }
  let tx = q.px - s.mean.x;
  let ty = q.py - s.mean.y;
  let tz = q.pz - s.mean.z;
  let sigma = inverseSqrt(s.inv_variance);
  let d_min = max(sqrt(tx * tx + ty * ty + tz * tz) - 2.0 * sigma, vec4<f32>(sigma));
  // Φ_d = Σ diffuse · 2π²σ² (vsgl_from_cluster.wgsl), over π
  let bound = (s.diffuse.r + s.diffuse.g + s.diffuse.b) * 2.0 * PI * sigma * sigma
            / (d_min * d_min);
  let share = clamp(bound / max(least, vec4<f32>(1e-30)) - 1.0, vec4<f32>(0.0), vec4<f32>(1.0));
  let parallel = abs(q.nx * s.plane.x + q.ny * s.plane.y + q.nz * s.plane.z) > vec4<f32>(0.999);
  return select(1.0 - (1.0 - near_weight4(s, q)) * share, vec4<f32>(1.0), parallel);
}

fn gaussian_weights(s: Vsgl, q: Rows, t: Weights) -> Weights {
  return Weights(gaussian_weight4(s, q.q0, t.w0), gaussian_weight4(s, q.q1, t.w1),
                 gaussian_weight4(s, q.q2, t.w2), gaussian_weight4(s, q.q3, t.w3),
                 gaussian_weight4(s, q.q4, t.w4), gaussian_weight4(s, q.q5, t.w5),
                 gaussian_weight4(s, q.q6, t.w6), gaussian_weight4(s, q.q7, t.w7));
}

const REFINE_SHARE: f32 = 0.02;  // ε

// ε × the receiver's irradiance as the light loops found it (Σ over RGB; shaded = E·w/π·albedo),
// 0 where it has none.
fn refine_threshold(r: Receiver, px: vec2<u32>, size: vec2<u32>) -> f32 {
  let k = r.s.material.albedo * (r.s.material.diffuse_weight / PI);
  let e = textureLoad(shaded, vec2<i32>(min(px, size - 1u)), 0).rgb
          / max(k, vec3<f32>(1e-30));
  return REFINE_SHARE * dot(select(vec3<f32>(0.0), e, k > vec3<f32>(1e-6)), vec3<f32>(1.0));
}

fn refine_threshold_row(r: ptr<function, array<Receiver, BLOCK>>, origin: vec2<u32>,
                        size: vec2<u32>, y: u32) -> vec4<f32> {
  let k = y * BLOCK_X;
  let p = origin + vec2<u32>(0u, y);
  return vec4<f32>(refine_threshold((*r)[k], p, size),
                   refine_threshold((*r)[k + 1u], p + vec2<u32>(1u, 0u), size),
                   refine_threshold((*r)[k + 2u], p + vec2<u32>(2u, 0u), size),
                   refine_threshold((*r)[k + 3u], p + vec2<u32>(3u, 0u), size));
}

fn refine_thresholds(r: ptr<function, array<Receiver, BLOCK>>, origin: vec2<u32>,
                     size: vec2<u32>) -> Weights {
  return Weights(refine_threshold_row(r, origin, size, 0u),
                 refine_threshold_row(r, origin, size, 1u),
                 refine_threshold_row(r, origin, size, 2u),
                 refine_threshold_row(r, origin, size, 3u),
                 refine_threshold_row(r, origin, size, 4u),
                 refine_threshold_row(r, origin, size, 5u),
                 refine_threshold_row(r, origin, size, 6u),
                 refine_threshold_row(r, origin, size, 7u));
}

const CELL_LIST: u32 = 256u;  // sub-lights a block refines further at most (a pixel: as it goes)

// How far the near field refines a sub-light where its own near field matters (its Gaussian
// weight < 1, gaussian_weight4): not at all (`--vsgl-near refine`); into its own sub-lights, the
// clusters two levels further down, read from the pyramid and made VSGLs as the pass goes
// (`deep`: Lightcuts' per-receiver cut, one level deeper); or into its cells (`patches`,
// sub_light_cells). A constant at each entry point, so that each keeps only its own code.
const FURTHER_NONE: u32 = 0u;
const FURTHER_SUB_LIGHTS: u32 = 1u;
const FURTHER_CELLS: u32 = 2u;

// `deep`: a sub-light is a Gaussian as wide as its VPLs' spread, and at few VSGLs (wide ones)
// the sub-lights two levels down are still centimetres wide: a receiver h ≪ σ up a face sees
// them at grazing elevation. tools/contacts.py --foot (a Cornell block's base at ~0.45 mm a
// pixel, RSM 512²), rows 2-3 up, the light over the reference's, refine → deep: 16 VSGLs 0.09 /
// 0.12 → 0.46 / 0.54, 256 VSGLs 0.67 / 0.78 → 0.98 / 0.96, the ripple along the base at 256
// 0.24 / 0.17 → 0.12 / 0.05. The pass's cost on lavapipe (Cornell 128², RSM 256², interleaved
// A/B runs): 0.9-1.6× at 256 VSGLs, 2-2.3× at 64, 6-7× at 4-16, whose wide sub-lights' near
// fields reach most pixels (a block refines 25 of them further on average at 16, 1.6 at 256:
// tools/roofline_work.py near_lists); `patches` costs about as much at 64-256, 2× at 4-16.
// Its count a side of the further lights: cells, or sub-lights (none at level 0).
fn further_side(s: Vsgl, further: u32) -> u32 {
  if (further == FURTHER_CELLS) {
    return sub_light_cells(s).side;
  }
  let m = cluster_level(s.id);
  return select(sub_lights(s.id, m).side, 0u, m == 0u);
}

// Whether sub-light s is refined further (further_side) where its smallest Gaussian weight is
// `nearest` < 1, the `listed`-th in the list, within the invocation's budget of loop
// iterations, which it then charges (the loop over its cells or sub-lights, the rows' loop in
// each, a sub-light's convex test, the list's).
fn refines_further(s: Vsgl, nearest: f32, listed: u32, further: u32,
                   spent: ptr<function, u32>) -> bool {
  let side = further_side(s, further);
  let cost = side * side * (BLOCK_Y + 1u + select(0u, 4u, further == FURTHER_SUB_LIGHTS)) + 1u;
  let yes = side > 0u && nearest < 1.0 && listed < CELL_LIST
            && *spent + cost <= params.near_budget;
  if (yes) {
    *spent += cost;
  }
  return yes;
}

// Whether VSGL l's sub-lights take part where its smallest weight is `nearest` < 1, within the
// invocation's budget of loop iterations (lavapipe's loop cap, Gpu.loop_cap; *spent so far, from
// the loop over the VSGLs on), which it then charges.
fn refines(l: Vsgl, nearest: f32, spent: ptr<function, u32>) -> bool {
  let yes = nearest < 1.0 && l.refine > 0u && *spent + l.refine <= params.near_budget;
  if (yes) {
    *spent += l.refine;
  }
  return yes;
}

// One row of a block as a Row of one pixel (the pixel shape's receiver).
fn pixel_row(s: Surface) -> Row {
  return Row(vec4<f32>(s.position.x), vec4<f32>(s.position.y), vec4<f32>(s.position.z),
             vec4<f32>(s.normal.x), vec4<f32>(s.normal.y), vec4<f32>(s.normal.z));
}

fn store_near(r: Receiver, c: vec3<f32>, px: vec2<u32>, size: vec2<u32>) {
  if (all(px < size)) {
    let light = select(vec3<f32>(0.0), c * (r.s.material.diffuse_weight / PI)
                                       * r.s.material.albedo, r.s.covered);
    textureStore(indirect_out, vec2<i32>(px), textureLoad(shaded, vec2<i32>(px), 0)
                                              + vec4<f32>(light, 0.0));
  }
}

// The near field in the block shape: the light loops' image plus the corrections of the VSGLs
// that some pixel of the block sees near, and with `deep` or `patches` of the sub-lights that
// some pixel sees near (`further`). A pass of its own, not a loop in shade_blocks: there its
// code alone, never run, doubled the light loops' time on lavapipe (register pressure).
@compute @workgroup_size(8, 8)
fn near_blocks(@builtin(global_invocation_id) gid: vec3<u32>) {
  near_block(gid, FURTHER_NONE);
}

@compute @workgroup_size(8, 8)
fn near_blocks_deep(@builtin(global_invocation_id) gid: vec3<u32>) {
  near_block(gid, FURTHER_SUB_LIGHTS);
}

@compute @workgroup_size(8, 8)
fn near_blocks_patches(@builtin(global_invocation_id) gid: vec3<u32>) {
  near_block(gid, FURTHER_CELLS);
}

fn near_block(gid: vec3<u32>, further: u32) {
  let size = textureDimensions(indirect_out);
  let origin = gid.xy * vec2<u32>(BLOCK_X, BLOCK_Y);
  if (any(origin >= size)) {
    return;
  }
  var r: array<Receiver, BLOCK>;
  let flags = read_row(&r, origin, size, 0u) | read_row(&r, origin, size, 1u)
            | read_row(&r, origin, size, 2u) | read_row(&r, origin, size, 3u)
            | read_row(&r, origin, size, 4u) | read_row(&r, origin, size, 5u)
            | read_row(&r, origin, size, 6u) | read_row(&r, origin, size, 7u);
  let q = rows(&r);
  var a = no_sums();
  // first the VSGLs that some pixel sees near, then their sums: a loop that only lists, and
  // one that only refines (the refinement inside the first, never run, took 2.5× the light
  // loops' time on lavapipe, which runs an untaken branch's code under a mask)
  var listed: array<u32, NEAR_LIST>;
  let count = select(0u, cut[0], flags.x);
  var n = 0u;
  var spent = count;  // this loop's iterations
  for (var j = 0u; j < count; j++) {
    let l = vsgls[j];
    if (n < NEAR_LIST && refines(l, least(near_weights(l, q)), &spent)) {
      listed[n] = j;
      n++;
    }
  }
  // then the sub-lights that some pixel sees near, listed in turn and refined by a third loop
  // (their cells inside this one, never run, took lavapipe 5.8× the pass's time)
  var fine: array<vec2<u32>, CELL_LIST>;  // (VSGL slot, sub-light)
  var t = uniform_weights(0.0);
  if (further != FURTHER_NONE) {
    t = refine_thresholds(&r, origin, size);
  }
  var m = 0u;
  for (var i = 0u; i < n; i++) {
    let j = listed[i];
    let l = vsgls[j];
    // the sub-lights at the share 1 − w, the VSGL itself at −(1 − w)
    let share = complement(near_weights(l, q));
    a = add_diffuse_rows(a, l, q, share, -1.0);
    for (var k = 0u; k < l.refine; k++) {
      let s = near[j * NEAR_SUBLIGHTS + k];
      var g = uniform_weights(1.0);
      if (further != FURTHER_NONE) {
        g = gaussian_weights(s, q, t);
        if (refines_further(s, least(g), m, further, &spent)) {
          fine[m] = vec2<u32>(j, k);
          m++;
        } else {
          g = uniform_weights(1.0);
        }
      }
      a = add_diffuse_rows(a, s, q, product(share, g), 1.0);
    }
  }
  // the listed sub-lights' cells or sub-lights, row by row: a cell's 32 patches written out
  // made the shader too large for Chromium's WebGPU (the device was lost), so here the rows are
  // a loop (its iterations are in refines_further's charge) over arrays, which stay in scratch
  // memory
  let zero = Rgb4(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
  var lit = array<Rgb4, BLOCK_Y>(zero, zero, zero, zero, zero, zero, zero, zero);
  var row_of = array<Row, BLOCK_Y>(q.q0, q.q1, q.q2, q.q3, q.q4, q.q5, q.q6, q.q7);
  for (var i = 0u; i < m; i++) {
    let j = fine[i].x;
    let s = near[j * NEAR_SUBLIGHTS + fine[i].y];
    let w = product(complement(near_weights(vsgls[j], q)), complement(gaussian_weights(s, q, t)));
    var weight_of = array<vec4<f32>, BLOCK_Y>(w.w0, w.w1, w.w2, w.w3, w.w4, w.w5, w.w6, w.w7);
    if (further == FURTHER_CELLS) {
      let c = sub_light_cells(s);
      for (var k = 0u; k < c.side * c.side; k++) {
        let e = cell(s, c, k);
        for (var y = 0u; y < BLOCK_Y; y++) {
          lit[y] = add_cell(lit[y], e, row_of[y], weight_of[y]);
        }
      }
    } else {
      let d = sub_lights(s.id, cluster_level(s.id));
      for (var k = 0u; k < d.side * d.side; k++) {
        let index = descendant(d, k);
        let cs = clusters[index];
        if (cluster_w(cs) > 0.0) {
          let e = cluster_vsgl(cs, index, d.level);
          for (var y = 0u; y < BLOCK_Y; y++) {
            lit[y] = add_diffuse(lit[y], e, row_of[y], weight_of[y]);
          }
        }
      }
    }
  }
  a = Sums(sum(a.a0, lit[0]), sum(a.a1, lit[1]), sum(a.a2, lit[2]), sum(a.a3, lit[3]),
           sum(a.a4, lit[4]), sum(a.a5, lit[5]), sum(a.a6, lit[6]), sum(a.a7, lit[7]));
  store_near_row(&r, a.a0, origin, size, 0u);
  store_near_row(&r, a.a1, origin, size, 1u);
  store_near_row(&r, a.a2, origin, size, 2u);
  store_near_row(&r, a.a3, origin, size, 3u);
  store_near_row(&r, a.a4, origin, size, 4u);
  store_near_row(&r, a.a5, origin, size, 5u);
  store_near_row(&r, a.a6, origin, size, 6u);
  store_near_row(&r, a.a7, origin, size, 7u);
}

fn store_near_row(r: ptr<function, array<Receiver, BLOCK>>, a: Rgb4, origin: vec2<u32>,
                  size: vec2<u32>, y: u32) {
  let k = y * BLOCK_X;
  let p = origin + vec2<u32>(0u, y);
  store_near((*r)[k], rgb(a, 0u), p, size);
  store_near((*r)[k + 1u], rgb(a, 1u), p + vec2<u32>(1u, 0u), size);
  store_near((*r)[k + 2u], rgb(a, 2u), p + vec2<u32>(2u, 0u), size);
  store_near((*r)[k + 3u], rgb(a, 3u), p + vec2<u32>(3u, 0u), size);
}

// The near field in the pixel shape: one pixel per invocation, the same sums (where no block
// lists more than NEAR_LIST VSGLs).
@compute @workgroup_size(8, 8)
fn near_pixels(@builtin(global_invocation_id) gid: vec3<u32>) {
  near_pixel(gid, FURTHER_NONE);
}

@compute @workgroup_size(8, 8)
fn near_pixels_deep(@builtin(global_invocation_id) gid: vec3<u32>) {
  near_pixel(gid, FURTHER_SUB_LIGHTS);
}

@compute @workgroup_size(8, 8)
fn near_pixels_patches(@builtin(global_invocation_id) gid: vec3<u32>) {
  near_pixel(gid, FURTHER_CELLS);
}

fn near_pixel(gid: vec3<u32>, further: u32) {
  let size = textureDimensions(indirect_out);
  if (any(gid.xy >= size)) {
    return;
  }
  let r = receiver(gid.xy);
  let q = pixel_row(r.s);
  let t = refine_threshold(r, gid.xy, size);
  let zero = vec4<f32>(0.0);
  var a = Rgb4(zero, zero, zero);
  let count = select(0u, cut[0], r.s.covered);
  var n = 0u;
  var spent = count;  // the VSGL loop's iterations
  for (var j = 0u; j < count; j++) {
    let l = vsgls[j];
    let w = vec4<f32>(1.0) - near_weight4(l, q);
    if (n < NEAR_LIST && refines(l, 1.0 - w.x, &spent)) {
      n++;
      a = add_diffuse(a, l, q, -w);
      for (var k = 0u; k < l.refine; k++) {
        let s = near[j * NEAR_SUBLIGHTS + k];
        var g = 1.0;
        if (further != FURTHER_NONE) {
          g = gaussian_weight4(s, q, vec4<f32>(t)).x;
        }
        let fine = further != FURTHER_NONE && refines_further(s, g, 0u, further, &spent);
        if (!fine) {
          g = 1.0;
        }
        a = add_diffuse(a, s, q, w * g);
        if (fine && further == FURTHER_CELLS) {
          let c = sub_light_cells(s);
          for (var i = 0u; i < c.side * c.side; i++) {
            let e = cell(s, c, i);
            a = add_cell_light(a, e, vec4<f32>(cell_light(e, r.s.position, r.s.normal,
                                                          w.x * (1.0 - g))));
          }
        }
        if (fine && further == FURTHER_SUB_LIGHTS) {
          let d = sub_lights(s.id, cluster_level(s.id));
          for (var i = 0u; i < d.side * d.side; i++) {
            let index = descendant(d, i);
            let cs = clusters[index];
            if (cluster_w(cs) > 0.0) {
              a = add_diffuse(a, cluster_vsgl(cs, index, d.level), q, w * (1.0 - g));
            }
          }
        }
      }
    }
  }
  store_near(r, rgb(a, 0u), gid.xy, size);
}
