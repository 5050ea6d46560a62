// VSGL visibility, step 1: each VSGL as the origin of an imperfect shadow map (the ISM splat and
// pull-push passes then fill the tiles from the scene's shared point cloud). The map is taken
// at the VSGL's mean facing its mean diffuse normal (its SG axis for a purely glossy cluster):
// the hemisphere it emits into. Tiles past the VSGL count get area 0, which the splat skips.
#include "common/brdf.wgsl"
#include "common/sg.wgsl"
#include "common/vsgl.wgsl"
#include "common/ism_params.wgsl"

@group(0) @binding(0) var<storage, read> params: IsmParams;
@group(0) @binding(1) var<storage, read> vsgls: array<Vsgl>;
@group(0) @binding(2) var<storage, read> cut: array<u32>;  // cut[0]: how many VSGLs
@group(0) @binding(3) var<storage, read_write> tiles: array<IsmVpl>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let j = gid.x;
  if (j >= params.vpl_count) {
    return;
  }
  var t: IsmVpl;
  if (j < cut[0]) {
    let l = vsgls[j];
    t.normal = select(l.axis, normalize(l.normal), dot(l.normal, l.normal) > 1e-12);
    t.position = l.mean;
    t.area = 1.0;  // > 0: a tile in use
    t.window = l.id;  // the same points for the same cluster whatever its slot this frame
  }
  tiles[j] = t;
}
