"""Write scenes/gltf_demo.glb: the shipped glTF 2.0 test scene, made here so that every byte of
it is explained (no external asset). What it exercises (docs/scenes.md):

- a baseColor texture (an 8×8 checkerboard, 64×64 PNG, sRGB) on the floor with UVs over [0, 2]²
  (repeat wrap), times a baseColorFactor;
- a node hierarchy: the box's node is the child of a translated parent, rotated and scaled;
- smooth shading: an icosphere with its vertex normals (NORMAL), metallic 0.5 / roughness 0.5
  (a Lambert + GGX mix), beside flat meshes without NORMAL (glTF: flat normals);
- KHR_lights_punctual: a spot (inner 25°, outer 40°, candela) aimed by its node's rotation;
- a perspective camera ("main", 45° vertical, 4:3) and a second one ("top") for --camera.

    python tools/make_gltf_scene.py [OUT.glb]    (default scenes/gltf_demo.glb)
"""

from __future__ import annotations

import io
import json
import math
import struct
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def look_rotation(eye, target, up=(0, 1, 0)) -> list[float]:
    """The quaternion [x, y, z, w] turning a glTF node's −Z toward target − eye (+Y up)."""
    f = np.subtract(target, eye, dtype=float)
    f /= np.linalg.norm(f)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    m = np.stack([r, u, -f], axis=1)  # columns: local x, y, z in the world
    w = math.sqrt(max(0.0, 1 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + m[0, 0] - m[1, 1] - m[2, 2])) / 2, m[2, 1] - m[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - m[0, 0] + m[1, 1] - m[2, 2])) / 2, m[0, 2] - m[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - m[0, 0] - m[1, 1] + m[2, 2])) / 2, m[1, 0] - m[0, 1])
    return [x, y, z, w]


def icosphere(subdivisions: int):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(subdivisions):
        mid, nf = {}, []

        def m(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                p = verts[a] + verts[b]
                verts.append(p / np.linalg.norm(p))
                mid[key] = len(verts) - 1
            return mid[key]

        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return np.array(verts), np.array(f)


def checkerboard_png(n: int = 8, px: int = 8) -> bytes:
    from PIL import Image

    i = (np.arange(n * px) // px)
    check = (i[:, None] + i[None, :]) % 2
    light, dark = np.array([235, 225, 205]), np.array([150, 40, 30])  # sRGB 8-bit
    img = np.where(check[..., None] == 0, light, dark).astype(np.uint8)
    img[:px, :px] = [40, 90, 200]  # one blue check at the image's top-left: orientation test
    out = io.BytesIO()
    Image.fromarray(img).save(out, "PNG")
    return out.getvalue()


class GlbWriter:
    """Accessors over one binary buffer, aligned to 4 bytes."""

    def __init__(self):
        self.bin = bytearray()
        self.doc = {"asset": {"version": "2.0", "generator": "vsgl_wgpu tools/make_gltf_scene.py"},
                    "buffers": [], "bufferViews": [], "accessors": []}

    def view(self, data: bytes, target: int | None = None) -> int:
        while len(self.bin) % 4:
            self.bin.append(0)
        bv = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if target:
            bv["target"] = target
        self.bin += data
        self.doc["bufferViews"].append(bv)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, array: np.ndarray, kind: str) -> int:
        comp = {np.float32: 5126, np.uint16: 5123, np.uint32: 5125}[array.dtype.type]
        target = 34963 if kind == "SCALAR" and comp != 5126 else 34962
        acc = {"bufferView": self.view(array.tobytes(), target), "componentType": comp,
               "count": len(array), "type": kind}
        if kind == "VEC3" and comp == 5126:  # POSITION needs its bounds
            acc["min"], acc["max"] = array.min(0).tolist(), array.max(0).tolist()
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def primitive(self, positions, indices, normals=None, uvs=None, material=0) -> dict:
        attrs = {"POSITION": self.accessor(np.asarray(positions, np.float32), "VEC3")}
        if normals is not None:
            attrs["NORMAL"] = self.accessor(np.asarray(normals, np.float32), "VEC3")
        if uvs is not None:
            attrs["TEXCOORD_0"] = self.accessor(np.asarray(uvs, np.float32), "VEC2")
        return {"attributes": attrs, "indices": self.accessor(
            np.asarray(indices, np.uint16).ravel(), "SCALAR"), "material": material}

    def glb(self) -> bytes:
        self.doc["buffers"] = [{"byteLength": len(self.bin)}]
        js = json.dumps(self.doc, separators=(",", ":")).encode()
        js += b" " * (-len(js) % 4)
        binary = bytes(self.bin) + b"\0" * (-len(self.bin) % 4)
        total = 12 + 8 + len(js) + 8 + len(binary)
        return (struct.pack("<III", 0x46546C67, 2, total) + struct.pack("<II", len(js), 0x4E4F534A)
                + js + struct.pack("<II", len(binary), 0x004E4942) + binary)


def build() -> bytes:
    w = GlbWriter()
    d = w.doc
    png = checkerboard_png()
    d["images"] = [{"bufferView": w.view(png), "mimeType": "image/png", "name": "checker"}]
    d["samplers"] = [{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}]
    d["textures"] = [{"sampler": 0, "source": 0}]
    d["materials"] = [
        {"name": "checker_floor", "pbrMetallicRoughness": {
            "baseColorTexture": {"index": 0}, "baseColorFactor": [0.9, 0.9, 0.9, 1.0],
            "metallicFactor": 0.0, "roughnessFactor": 1.0}},
        {"name": "blue_box", "pbrMetallicRoughness": {
            "baseColorFactor": [0.25, 0.45, 0.8, 1.0], "metallicFactor": 0.0}},
        {"name": "gold_sphere", "pbrMetallicRoughness": {
            "baseColorFactor": [0.9, 0.7, 0.3, 1.0], "metallicFactor": 0.5,
            "roughnessFactor": 0.5}},
        {"name": "green_wall", "pbrMetallicRoughness": {
            "baseColorFactor": [0.35, 0.6, 0.35, 1.0], "metallicFactor": 0.0}},
    ]
    s = 2.0
    floor = w.primitive([[-s, 0, -s], [s, 0, -s], [s, 0, s], [-s, 0, s]], [[0, 2, 1], [0, 3, 2]],
                        uvs=[[0, 0], [2, 0], [2, 2], [0, 2]], material=0)
    wall = w.primitive([[-s, 0, -1.5], [s, 0, -1.5], [s, 2.5, -1.5], [-s, 2.5, -1.5]],
                       [[0, 1, 2], [0, 2, 3]], material=3)
    # unit cube, 24 corners (flat faces), centred at the origin
    cube_p, cube_i = [], []
    for axis in range(3):
        for sign in (-1, 1):
            a, b = (axis + 1) % 3, (axis + 2) % 3
            base = len(cube_p)
            for u, v in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = [0.0, 0.0, 0.0]
                p[axis], p[a], p[b] = 0.5 * sign, 0.5 * u, 0.5 * v
                cube_p.append(p)
            cube_i += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    box = w.primitive(cube_p, cube_i, material=1)
    sv, sf = icosphere(2)
    sphere = w.primitive(sv, sf, normals=sv, material=2)  # unit sphere: normal = position
    d["meshes"] = [{"name": "floor", "primitives": [floor]}, {"name": "wall", "primitives": [wall]},
                   {"name": "box", "primitives": [box]}, {"name": "sphere", "primitives": [sphere]}]
    d["cameras"] = [
        {"name": "main", "type": "perspective",
         "perspective": {"yfov": math.radians(45), "aspectRatio": 4 / 3, "znear": 0.05}},
        {"name": "top", "type": "perspective", "perspective": {"yfov": math.radians(60), "znear": 0.05}},
    ]
    d["extensionsUsed"] = ["KHR_lights_punctual"]
    d["extensions"] = {"KHR_lights_punctual": {"lights": [
        {"name": "spot", "type": "spot", "color": [1.0, 0.95, 0.85], "intensity": 6830.0,
         "spot": {"innerConeAngle": math.radians(25), "outerConeAngle": math.radians(40)}},
    ]}}
    spot_pos, spot_target = [0.3, 2.4, 1.2], [0.0, 0.0, -0.3]
    eye, look = [0.0, 1.5, 3.4], [0.0, 0.35, -0.3]
    d["nodes"] = [
        {"name": "floor", "mesh": 0},
        {"name": "wall", "mesh": 1},
        {"name": "box_parent", "translation": [0.45, 0.0, -0.35], "children": [3]},
        {"name": "box", "mesh": 2, "translation": [0.0, 0.35, 0.0], "scale": [0.7, 0.7, 0.7],
         "rotation": [0.0, math.sin(math.radians(15)), 0.0, math.cos(math.radians(15))]},
        {"name": "sphere", "mesh": 3, "translation": [-0.6, 0.4, 0.25], "scale": [0.4, 0.4, 0.4]},
        {"name": "spot", "translation": spot_pos, "rotation": look_rotation(spot_pos, spot_target),
         "extensions": {"KHR_lights_punctual": {"light": 0}}},
        {"name": "camera_main", "camera": 0, "translation": eye, "rotation": look_rotation(eye, look)},
        {"name": "camera_top", "camera": 1, "translation": [0.0, 4.0, 0.01],
         "rotation": look_rotation([0.0, 4.0, 0.01], [0.0, 0.0, 0.0])},
    ]
    d["scenes"] = [{"name": "gltf_demo", "nodes": [0, 1, 2, 4, 5, 6, 7]}]
    d["scene"] = 0
    return w.glb()


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "scenes" / "gltf_demo.glb"
    data = build()
    out.write_bytes(data)
    print(f"wrote {out} ({len(data)} bytes)")


if __name__ == "__main__":
    main()
