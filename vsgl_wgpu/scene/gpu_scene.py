"""A scene's GPU buffers: de-indexed triangles with face normals, and the material table.

Triangles are de-indexed so each vertex carries its face's normal and material (flat,
geometric normals per CONVENTIONS.md); the same buffers are the reference's triangle list.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import wgpu

from .loader import Scene

VERTEX_DTYPE = np.dtype([("position", "f4", 3), ("normal", "f4", 3), ("material", "u4")])
MATERIAL_DTYPE = np.dtype(
    [("albedo", "f4", 3), ("alpha", "f4"), ("diffuse_weight", "f4"), ("_pad", "f4", 3)]
)  # matches `struct Material` in wgsl/common/brdf.wgsl (32 bytes)

VERTEX_LAYOUT = {
    "array_stride": VERTEX_DTYPE.itemsize,
    "step_mode": "vertex",
    "attributes": [
        {"format": "float32x3", "offset": 0, "shader_location": 0},
        {"format": "float32x3", "offset": 12, "shader_location": 1},
        {"format": "uint32", "offset": 24, "shader_location": 2},
    ],
}


def material_table(scene: Scene) -> np.ndarray:
    table = np.zeros(len(scene.materials), MATERIAL_DTYPE)
    for i, m in enumerate(scene.materials):
        table[i]["albedo"] = m.albedo
        table[i]["alpha"] = 0.0 if m.roughness is None else m.roughness
        table[i]["diffuse_weight"] = m.diffuse_weight
    return table


def vertex_array(scene: Scene) -> np.ndarray:
    n_tri = len(scene.triangles)
    verts = np.zeros(n_tri * 3, VERTEX_DTYPE)
    verts["position"] = scene.triangles.reshape(-1, 3)
    verts["normal"] = np.repeat(scene.face_normals(), 3, axis=0)
    verts["material"] = np.repeat(scene.material_ids, 3)
    return verts


@dataclass
class GpuScene:
    scene: Scene
    vertices: wgpu.GPUBuffer  # VERTEX | STORAGE: VERTEX_DTYPE × 3 per triangle
    materials: wgpu.GPUBuffer  # STORAGE: MATERIAL_DTYPE per mesh
    vertex_count: int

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
        return cls(scene=scene, vertices=vbuf, materials=mbuf, vertex_count=len(verts))
