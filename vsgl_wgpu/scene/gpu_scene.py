"""A scene's GPU buffers: de-indexed triangles with face normals, their shading attributes, the
material table and the surface buffer (albedo texels, and per-triangle shading for the
reference).

Triangles are de-indexed so each vertex carries its face's normal and material (flat, geometric
normals per CONVENTIONS.md; ISM reads this buffer as storage, VERTEX_DTYPE); smooth shading
normals and UVs travel in a second vertex buffer (SHADING_DTYPE) that only the raster passes
read, so the geometric one keeps its layout. The same triangles are the reference's list.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import wgpu

from .loader import Scene
from .textures import pack_textures

VERTEX_DTYPE = np.dtype([("position", "f4", 3), ("normal", "f4", 3), ("material", "u4")])
SHADING_DTYPE = np.dtype([("normal", "f4", 3), ("uv", "f4", 2)])
MATERIAL_DTYPE = np.dtype(
    [("albedo", "f4", 3), ("alpha", "f4"), ("diffuse_weight", "f4"), ("tex_offset", "u4"),
     ("tex_width", "u4"), ("tex_height", "u4")]
)  # matches `struct Material` in wgsl/common/brdf.wgsl (32 bytes); tex_width 0: no texture
SHADING_WORDS = 16  # per triangle in the surface buffer: n0, n1, n2 (3 words each), uv0..uv2, pad

_FORMATS = {("f4", (3,)): "float32x3", ("f4", (2,)): "float32x2", ("u4", ()): "uint32"}


def _vertex_layout(dtype: np.dtype, first_location: int) -> dict:
    """A vertex buffer layout read off the dtype: its fields at consecutive shader locations."""
    attrs = []
    for i, name in enumerate(dtype.names):
        sub, offset = dtype.fields[name]
        fmt = _FORMATS[(sub.base.str[1:], sub.shape)]
        attrs.append({"format": fmt, "offset": offset, "shader_location": first_location + i})
    return {"array_stride": dtype.itemsize, "step_mode": "vertex", "attributes": attrs}


VERTEX_LAYOUT = _vertex_layout(VERTEX_DTYPE, 0)  # locations 0-2 of VertexIn (common/raster.wgsl)
SHADING_LAYOUT = _vertex_layout(SHADING_DTYPE, 3)  # locations 3-4


def _texture_offsets(scene: Scene) -> tuple[np.ndarray, dict[int, int]]:
    words, offsets = pack_textures(scene.textures)
    return words, {id(t): o for t, o in zip(scene.textures, offsets)}


def material_table(scene: Scene) -> np.ndarray:
    table = np.zeros(len(scene.materials), MATERIAL_DTYPE)
    _, offsets = _texture_offsets(scene)
    for i, m in enumerate(scene.materials):
        table[i]["albedo"] = m.albedo
        table[i]["alpha"] = 0.0 if m.roughness is None else m.roughness
        table[i]["diffuse_weight"] = m.diffuse_weight
        if m.texture is not None:
            table[i]["tex_offset"] = offsets[id(m.texture)]
            table[i]["tex_width"], table[i]["tex_height"] = m.texture.size
    return table


def surface_words(scene: Scene) -> tuple[np.ndarray, int]:
    """(uint32 words, where the shading records start): the albedo texels of every texture
    (scene/textures.py), then per triangle of Scene.triangles its corner shading normals and
    UVs as float32 bits (SHADING_WORDS each), which the reference interpolates at its hits."""
    texels, _ = _texture_offsets(scene)
    rec = np.zeros((len(scene.triangles), SHADING_WORDS), np.float32)
    rec[:, 0:9] = scene.shading_normals().reshape(-1, 9)
    rec[:, 9:15] = scene.texcoords().reshape(-1, 6)
    words = np.concatenate([texels, rec.view(np.uint32).reshape(-1)])
    return words, len(texels)


def shader_constants(scene: Scene) -> dict[str, float]:
    """`textured` of wgsl/common/texture.wgsl: false skips the texture filter's code."""
    return {"textured": float(bool(scene.textures))}


def vertex_array(scene: Scene) -> np.ndarray:
    n_tri = len(scene.triangles)
    verts = np.zeros(n_tri * 3, VERTEX_DTYPE)
    verts["position"] = scene.triangles.reshape(-1, 3)
    verts["normal"] = np.repeat(scene.face_normals(), 3, axis=0)
    verts["material"] = np.repeat(scene.material_ids, 3)
    return verts


def shading_array(scene: Scene) -> np.ndarray:
    s = np.zeros(len(scene.triangles) * 3, SHADING_DTYPE)
    s["normal"] = scene.shading_normals().reshape(-1, 3)
    s["uv"] = scene.texcoords().reshape(-1, 2)
    return s


@dataclass
class GpuScene:
    scene: Scene
    vertices: wgpu.GPUBuffer  # VERTEX | STORAGE: VERTEX_DTYPE × 3 per triangle
    materials: wgpu.GPUBuffer  # STORAGE: MATERIAL_DTYPE per mesh
    vertex_count: int
    shading: wgpu.GPUBuffer | None = None  # VERTEX: SHADING_DTYPE × 3 per triangle
    surface: wgpu.GPUBuffer | None = None  # STORAGE: surface_words (texels for the rasters)

    @property
    def constants(self) -> dict[str, float]:
        """Pipeline-overridable constants of the passes that read albedo (texture.wgsl)."""
        return shader_constants(self.scene)

    @classmethod
    def upload(cls, device: wgpu.GPUDevice, scene: Scene) -> "GpuScene":
        verts = vertex_array(scene)
        vbuf = device.create_buffer_with_data(
            label="scene.vertices",
            data=verts.tobytes(),
            usage=wgpu.BufferUsage.VERTEX | wgpu.BufferUsage.STORAGE,
        )
        mbuf = device.create_buffer_with_data(
            label="scene.materials",
            data=material_table(scene).tobytes(),
            usage=wgpu.BufferUsage.STORAGE,
        )
        sbuf = device.create_buffer_with_data(
            label="scene.shading", data=shading_array(scene).tobytes(),
            usage=wgpu.BufferUsage.VERTEX)
        words, _ = surface_words(scene)
        surf = device.create_buffer_with_data(
            label="scene.surface", data=words.tobytes(), usage=wgpu.BufferUsage.STORAGE)
        return cls(scene=scene, vertices=vbuf, materials=mbuf, vertex_count=len(verts),
                   shading=sbuf, surface=surf)
