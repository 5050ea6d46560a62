"""The textures of one frame, named after what they hold. Passes declare which they read/write.

Formats stay within WebGPU's 32 colour-attachment bytes per sample (four targets of
rgba32float + rgba16float ×2 = 32 bytes) and avoid float32 filtering (only textureLoad).
"""

from .graph import BufferSpec, Extent, TextureSpec

S, R = Extent.SCREEN, Extent.RSM

# G-buffer (camera raster)
GBUFFER_POSITION = TextureSpec("gbuffer.position", "rgba32float", S, readback=True)  # xyz, w=1 covered
GBUFFER_NORMAL = TextureSpec("gbuffer.normal", "rgba16float", S, readback=True)  # face normal toward eye, w=diffuse weight
GBUFFER_MATERIAL = TextureSpec("gbuffer.material", "rgba16float", S, readback=True)  # albedo, GGX α (0: Lambert)
GBUFFER_DEPTH = TextureSpec("gbuffer.depth", "depth32float", S)

# Reflective shadow map (spot raster): every texel a VPL
RSM_POSITION = TextureSpec("rsm.position", "rgba32float", R, readback=True)  # xyz, w=1 covered
RSM_NORMAL = TextureSpec("rsm.normal", "rgba16float", R, readback=True)  # face normal toward light, w=diffuse weight
RSM_FLUX = TextureSpec("rsm.flux", "rgba16float", R, readback=True)  # albedo·Φ_in / texel area, a=GGX α
RSM_DEPTH = TextureSpec("rsm.depth", "depth32float", R)

# Lighting and output
DIRECT = TextureSpec("radiance.direct", "rgba32float", S, readback=True)
INDIRECT = TextureSpec("radiance.indirect", "rgba32float", S, readback=True)
TOTAL = TextureSpec("radiance.total", "rgba32float", S, readback=True)
DISPLAY = TextureSpec("display.srgb", "rgba8unorm", S, readback=True)

# RSM gather (indirect light) and its screen-space interpolation
RSM_GATHER_RAW = TextureSpec("rsm_gather.raw", "rgba32float", S, readback=True)  # before the interleave blur
RSM_GATHER_LOW = TextureSpec("rsm_gather.low", "rgba32float", Extent.LOW, readback=True)
RSM_GATHER_LOW_RAW = TextureSpec("rsm_gather.low_raw", "rgba32float", Extent.LOW, readback=True)
RSM_REFINED = TextureSpec("rsm_gather.refined", "rgba8unorm", S, readback=True)  # debug: 1 = refined
# [count, dispatch x, y, z, one packed pixel per refined pixel]
RSM_REFINE_LIST = BufferSpec("rsm_gather.refine_list", stride=4, extent=S, extra=16, indirect=True)

# RSM mip pyramid (shared by RSM and VSGL) and the VSGLs built from one of its levels
RSM_CLUSTERS = BufferSpec("rsm.clusters", stride=80, extent=R, mips=True)  # struct Cluster
VSGLS = BufferSpec("vsgl.lights", stride=80, extent=R)  # struct Vsgl, up to one per texel
# [VSGL count, 0, 0, 0, per pyramid cluster: its slot in the cut placement]
VSGL_CUT = BufferSpec("vsgl.cut", stride=4, extent=R, mips=True, extra=16)

# Imperfect shadow maps (ISM; the sized buffers of one configuration: IsmSettings.buffers)
ISM_RAW = TextureSpec("ism.raw", "rgba32float", S, readback=True)  # interleaved, before the blur
# RSM flux CDF: [R² row prefix sums | up to 4096 prefix sums of the row totals]
ISM_CDF = BufferSpec("ism.cdf", stride=4, extent=R, extra=4 * 4096)
