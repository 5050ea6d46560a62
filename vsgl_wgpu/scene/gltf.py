"""glTF 2.0 scenes (.gltf, .glb), mesh-file attributes (normals, UVs, textures) and the JSON
scene's `"gltf"` reference. docs/scenes.md documents every mapping chosen here.

Meshes and the node hierarchy come from trimesh (`force="scene"`: one geometry per primitive with
its world matrix). What trimesh does not keep, or keeps lossily, is read from the file's own JSON:
KHR_lights_punctual and cameras (with a node traversal of our own, TRS or matrix per node), and
the materials' factors (trimesh stores baseColorFactor as 8-bit, and drops glTF's defaults).
"""

from __future__ import annotations

import dataclasses
import json
import math
import struct
from pathlib import Path

import numpy as np

from ..core.errors import SceneError
from .loader import (
    Camera,
    DirectionalLight,
    Light,
    Material,
    MeshPart,
    PointLight,
    Scene,
    SpotLight,
    _Ctx,
    _lights,
    _material,
    assemble,
    json_mesh,
    mesh_file,
)
from .textures import AlbedoTexture

# KHR_lights_punctual gives photometric units: candela (lm/sr) for point and spot lights, lux
# (lm/m²) for directional ones. The radiometric W/sr and W/m² of CONVENTIONS.md follow with the
# luminous efficacy of 683 lm/W (the SI definition of the candela at 540 THz), applied to every
# channel of color × intensity: the light's colour is taken as its radiometric RGB ratio, not
# weighted by a luminosity function (a renderer of RGB radiance has no spectrum to weigh).
LM_PER_W = 683.0
# glTF's spot has no beam of constant intensity when innerConeAngle is 0 (its default); our
# falloff needs 0 < beam < cutoff, so the beam is this many degrees then (linear from the axis).
MIN_BEAM_DEG = 0.01
MAX_CUTOFF_DEG = 89.99  # glTF allows outerConeAngle up to π/2; CONVENTIONS needs < 90°
MIN_ALPHA = 1e-2  # GGX α floor for roughnessFactor → 0 (a mirror the methods cannot sample)


# --- attributes of trimesh meshes (glTF primitives, OBJ/PLY files) ------------------------------

def area_weighted_normals(tris: np.ndarray) -> np.ndarray:
    """(T, 3, 3) per-corner normals: at each distinct position, the area-weighted mean of the
    normals of the faces that share it (CONVENTIONS.md: where a file has none)."""
    t = np.asarray(tris, np.float64)
    face = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])  # |cross| = 2 × area: the weight
    _, inverse = np.unique(t.reshape(-1, 3), axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    acc = np.zeros((inverse.max() + 1, 3))
    np.add.at(acc, inverse, np.repeat(face, 3, axis=0))
    n = acc[inverse]
    return (n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)).reshape(-1, 3, 3)


def transform_normals(normals: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Normals under p' = M·p: the inverse transpose of M's 3×3 part, renormalised."""
    n = np.asarray(normals, np.float64) @ np.linalg.inv(m[:3, :3])
    return n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300)


def _file_normals(mesh) -> np.ndarray | None:
    """The normals the file gave, or None. trimesh computes vertex normals on first access when
    a file has none, so whether they were loaded is whether its cache holds them before any
    access (trimesh 4/5 keep loaded normals there)."""
    if "vertex_normals" not in mesh._cache.cache:
        return None
    vn = np.asarray(mesh.vertex_normals, np.float64)
    return vn if vn.shape == np.asarray(mesh.vertices).shape else None


def _uvs(mesh) -> np.ndarray | None:
    """Per-vertex UVs with v = 0 at the image's top row. trimesh turns every format's UVs into
    OpenGL's (v = 0 at the bottom: it flips glTF's), so they are flipped back here."""
    uv = getattr(mesh.visual, "uv", None)
    if uv is None or len(uv) != len(mesh.vertices):
        return None
    uv = np.asarray(uv, np.float64).copy()
    uv[:, 1] = 1.0 - uv[:, 1]
    return uv


def _texture_image(mesh):
    """The mesh's base-colour image (PIL) from glTF's baseColorTexture or an MTL's map_Kd."""
    mat = getattr(mesh.visual, "material", None)
    if mat is None:
        return None
    return getattr(mat, "baseColorTexture", None) or getattr(mat, "image", None)


def trimesh_attributes(mesh, matrix: np.ndarray | None = None):
    """(triangles, file normals or None, UVs or None) of a trimesh mesh, per corner, under
    `matrix`."""
    faces = np.asarray(mesh.faces)
    v = np.asarray(mesh.vertices, np.float64)
    vn = _file_normals(mesh)
    uv = _uvs(mesh)
    if matrix is not None:
        v = v @ matrix[:3, :3].T + matrix[:3, 3]
        if vn is not None:
            vn = transform_normals(vn, matrix)
    return v[faces], None if vn is None else vn[faces], None if uv is None else uv[faces]


def mesh_file_attributes(ctx: _Ctx, rel, key: str):
    """A JSON `file` mesh: (triangles, the file's normals or None, UVs or None, its texture or
    None)."""
    mesh = mesh_file(ctx, rel, key)
    tris, normals, uvs = trimesh_attributes(mesh)
    image = _texture_image(mesh)
    texture = None if image is None or uvs is None else AlbedoTexture.from_pil(f"{rel}", image)
    return tris, normals, uvs, texture


def json_texture(ctx: _Ctx, value, key: str, material: Material,
                 file_texture: AlbedoTexture | None, has_uvs: bool) -> Material:
    """A JSON mesh's `"texture"`: an image path (relative to the scene file), "file" for the mesh
    file's own (glTF baseColorTexture, OBJ map_Kd), or null for none."""
    if value is None:
        return material
    if not has_uvs:
        raise ctx.fail(key, "needs UVs: a quad, or a mesh file with texture coordinates")
    if value == "file":
        if file_texture is None:
            raise ctx.fail(key, "\"file\": the mesh file has no base-colour texture")
        return dataclasses.replace(material, texture=file_texture)
    if not isinstance(value, str):
        raise ctx.fail(key, f"must be an image path, \"file\" or null, got {value!r}")
    path = ctx.file(value, key, "texture")
    try:
        texture = AlbedoTexture.from_file(path)
    except Exception as exc:
        raise ctx.fail(key, f"cannot read image {path}: {exc}") from None
    return dataclasses.replace(material, texture=texture)


# --- the glTF file's own JSON -------------------------------------------------------------------

def read_gltf_json(path: Path) -> dict:
    """The JSON chunk of a .glb, or a .gltf's text."""
    data = path.read_bytes()
    if data[:4] == b"glTF":
        if len(data) < 20:
            raise SceneError(f"{path}: truncated GLB header")
        length, kind = struct.unpack_from("<II", data, 12)
        if kind != 0x4E4F534A:
            raise SceneError(f"{path}: the GLB's first chunk is not JSON")
        text = data[20:20 + length]
    else:
        text = data
    try:
        doc = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SceneError(f"{path}: not a glTF 2.0 file: {exc}") from None
    if not isinstance(doc, dict) or not str(doc.get("asset", {}).get("version", "")).startswith("2"):
        raise SceneError(f"{path}: not a glTF 2.0 file (asset.version must be 2.x)")
    return doc


def _node_matrix(node: dict) -> np.ndarray:
    if "matrix" in node:
        return np.asarray(node["matrix"], np.float64).reshape(4, 4).T  # glTF: column-major
    x, y, z, w = node.get("rotation", (0.0, 0.0, 0.0, 1.0))
    rot = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    m = np.eye(4)
    m[:3, :3] = rot * np.asarray(node.get("scale", (1.0, 1.0, 1.0)), np.float64)
    m[:3, 3] = node.get("translation", (0.0, 0.0, 0.0))
    return m


def world_nodes(doc: dict) -> list[tuple[int, np.ndarray]]:
    """(node index, world matrix) of every node of the default scene, depth first in file
    order (what "the first camera" means)."""
    nodes = doc.get("nodes", [])
    scenes = doc.get("scenes")
    roots = scenes[doc.get("scene", 0)].get("nodes", []) if scenes else range(len(nodes))
    out, stack = [], [(i, np.eye(4)) for i in reversed(list(roots))]
    while stack:
        i, parent = stack.pop()
        m = parent @ _node_matrix(nodes[i])
        out.append((i, m))
        stack += [(c, m) for c in reversed(nodes[i].get("children", []))]
    return out


def _axis(m: np.ndarray, local) -> np.ndarray:
    v = m[:3, :3] @ np.asarray(local, np.float64)
    return v / np.linalg.norm(v)


def gltf_lights(path: Path, doc: dict) -> list[Light]:
    """KHR_lights_punctual, converted (module constants): a light points along its node's −Z."""
    defs = doc.get("extensions", {}).get("KHR_lights_punctual", {}).get("lights", [])
    out = []
    for i, m in world_nodes(doc):
        ref = doc["nodes"][i].get("extensions", {}).get("KHR_lights_punctual")
        if ref is None:
            continue
        spec = defs[ref["light"]]
        rgb = (np.asarray(spec.get("color", (1.0, 1.0, 1.0)), np.float64)
               * float(spec.get("intensity", 1.0)) / LM_PER_W)
        pos, fwd = m[:3, 3].copy(), _axis(m, (0, 0, -1))
        kind = spec.get("type")
        if kind == "point":
            out.append(PointLight(position=pos, intensity=rgb))
        elif kind == "directional":
            out.append(DirectionalLight(direction=fwd, irradiance=rgb))
        elif kind == "spot":
            cone = spec.get("spot", {})
            outer = min(math.degrees(cone.get("outerConeAngle", math.pi / 4)), MAX_CUTOFF_DEG)
            inner = max(math.degrees(cone.get("innerConeAngle", 0.0)), MIN_BEAM_DEG)
            if not inner < outer:
                raise SceneError(f"{path}: KHR_lights_punctual light {ref['light']}: "
                                 f"innerConeAngle must be below outerConeAngle")
            out.append(SpotLight(position=pos, target=pos + fwd, intensity=rgb,
                                 cutoff_deg=outer, beam_width_deg=inner))
        else:
            raise SceneError(f"{path}: KHR_lights_punctual light {ref['light']}: unknown type "
                             f"{kind!r}")
    return out


def gltf_camera(path: Path, doc: dict, name: str | None) -> tuple[Camera, float | None] | None:
    """(camera, aspect ratio or None) of the first camera node, or of the one whose camera or
    node is called `name`; None when the file has no camera."""
    cams = doc.get("cameras", [])
    found = []
    for i, m in world_nodes(doc):
        node = doc["nodes"][i]
        if "camera" not in node:
            continue
        cam = cams[node["camera"]]
        if name is None or name in (cam.get("name"), node.get("name")):
            found.append((cam, m))
    if not found:
        if name is not None:
            names = sorted({c.get("name", f"camera {k}") for k, c in enumerate(cams)})
            raise SceneError(f"{path}: no camera named {name!r} (cameras: {', '.join(names) or 'none'})")
        return None
    cam, m = found[0]
    if cam.get("type") != "perspective":
        raise SceneError(f"{path}: camera {cam.get('name', '')!r}: only perspective cameras "
                         "(CONVENTIONS.md's pinhole)")
    p = cam["perspective"]
    eye = m[:3, 3].copy()
    camera = Camera(eye=eye, target=eye + _axis(m, (0, 0, -1)), up=_axis(m, (0, 1, 0)),
                    fov_y_deg=math.degrees(p["yfov"]))
    return camera, p.get("aspectRatio")


def pbr_material(ctx: _Ctx, spec: dict, name: str, texture: AlbedoTexture | None) -> Material:
    """glTF metallic-roughness → CONVENTIONS.md's Lambert / GGX mix (docs/scenes.md):
    albedo = baseColorFactor.rgb (× the baseColorTexture), diffuse_weight = 1 − metallic,
    α = max(roughness², MIN_ALPHA); metallic 0 is Lambertian (the dielectric's 4 % specular
    is dropped: F ≡ 1 here, so a GGX lobe would reflect 100 %)."""
    pbr = spec.get("pbrMetallicRoughness", {})
    rgba = pbr.get("baseColorFactor", (1.0, 1.0, 1.0, 1.0))
    metallic = float(pbr.get("metallicFactor", 1.0))
    rough = float(pbr.get("roughnessFactor", 1.0))
    entry = {"albedo": list(rgba[:3])}
    if metallic > 0:
        entry.update(roughness=max(rough * rough, MIN_ALPHA), diffuse_weight=1.0 - metallic)
    m = _material(ctx, entry, f"materials[{name!r}]", name)
    return dataclasses.replace(m, texture=texture)


def gltf_parts(ctx: _Ctx, path: Path, doc: dict) -> list[MeshPart]:
    """One MeshPart per primitive instance: trimesh's geometry and world matrix, our material."""
    import trimesh

    try:
        tm = trimesh.load(path, force="scene", process=False)
    except Exception as exc:
        raise SceneError(f"{path}: cannot read glTF: {exc}") from None
    by_name = {}
    for spec in doc.get("materials", []):
        by_name.setdefault(spec.get("name"), []).append(spec)
    parts = []
    for node in tm.graph.nodes_geometry:
        matrix, geom = tm.graph[node]
        mesh = tm.geometry[geom]
        if len(getattr(mesh, "faces", ())) == 0:
            continue
        tris, normals, uvs = trimesh_attributes(mesh, np.asarray(matrix, np.float64))
        mat = getattr(mesh.visual, "material", None)
        mname = getattr(mat, "name", None) or f"{geom}"
        specs = by_name.get(getattr(mat, "name", None), [])
        if len(specs) == 1:
            spec = specs[0]
        else:  # unnamed or ambiguous: trimesh's copy (8-bit factor, its defaults)
            factor = getattr(mat, "baseColorFactor", None)
            rgba = np.asarray((255, 255, 255, 255) if factor is None else factor, np.float64) / 255
            spec = {"pbrMetallicRoughness": {
                "baseColorFactor": rgba.tolist(),
                "metallicFactor": getattr(mat, "metallicFactor", None) or 0.0,
                "roughnessFactor": getattr(mat, "roughnessFactor", None) or 1.0}}
        image = _texture_image(mesh)
        texture = None
        if image is not None and uvs is not None:
            texture = AlbedoTexture.from_pil(f"{path.name}:{mname}", image)
        parts.append(MeshPart(f"gltf node {node!r}", pbr_material(ctx, spec, mname, texture),
                              tris, normals, uvs))
    if not parts:
        raise SceneError(f"{path}: the glTF has no triangles")
    return parts


def load_gltf_scene(path: Path, camera: str | None = None) -> Scene:
    """A .gltf / .glb as a scene: its meshes, its punctual lights and its (first or named)
    camera; render size 256 high at the camera's aspect ratio."""
    return _gltf_scene(_Ctx(path), path, {}, camera)


def load_json_with_gltf(ctx: _Ctx, doc: dict, camera: str | None = None) -> Scene:
    """A JSON scene with `"gltf": "file.glb"`: the glTF's meshes, lights and camera, where the
    JSON's `camera` (an object, or a glTF camera's name), `lights`/`light` (replacing the
    glTF's), `add_lights` (added to them), `meshes` (added) and `render` take precedence."""
    rel = doc["gltf"]
    if not isinstance(rel, str):
        raise ctx.fail("gltf", f"must be a file path, got {rel!r}")
    return _gltf_scene(ctx, ctx.file(rel, "gltf", "glTF file"), doc, camera)


def _gltf_scene(ctx: _Ctx, path: Path, doc: dict, camera_name: str | None) -> Scene:
    from .loader import _size, scene_camera

    gdoc = read_gltf_json(path)
    parts = gltf_parts(ctx, path, gdoc)
    parts += [json_mesh(ctx, spec, f"meshes[{i}]", len(parts) + i)
              for i, spec in enumerate(doc.get("meshes", []))]
    cam_spec = doc.get("camera")
    if isinstance(cam_spec, str):
        camera_name, cam_spec = camera_name or cam_spec, None
    aspect = None
    if cam_spec is not None and camera_name is None:
        camera = scene_camera(ctx, doc)
    else:
        found = gltf_camera(path, gdoc, camera_name)
        if found is None:
            raise SceneError(f"{ctx.path}: camera: the glTF {path.name} has no camera; give "
                             "one in a JSON scene that references it (docs/scenes.md)")
        camera, aspect = found
    if "light" in doc or "lights" in doc:
        lights = _lights(ctx, doc)
    else:
        lights = gltf_lights(path, gdoc)
    extra = doc.get("add_lights", [])
    if not isinstance(extra, list):
        raise ctx.fail("add_lights", "must be a list of lights")
    lights += _lights(ctx, {"lights": extra}) if extra else []
    if not lights:
        raise SceneError(f"{ctx.path}: lights: the glTF {path.name} has no KHR_lights_punctual "
                         "light; give lights in a JSON scene that references it")
    width, height = 256, 256
    if aspect:
        width = max(1, round(height * float(aspect)))
    if "render" in doc:
        r = doc["render"]
        width = _size(ctx, ctx.get(r, "width", "render", width), "render.width")
        height = _size(ctx, ctx.get(r, "height", "render", height), "render.height")
    known = {"gltf", "camera", "light", "lights", "add_lights", "meshes", "render", "$schema"}
    return assemble(ctx, camera, lights, parts, width, height,
                    {k: v for k, v in doc.items() if k not in known})
