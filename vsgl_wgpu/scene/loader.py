"""Scene files (CONVENTIONS.md schema) into validated triangles, materials, camera and lights.

Every error names the file, the JSON key and what is wrong; degenerate triangles are dropped
with a warning rather than failing the load, and a light that lies on a surface is warned of.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.errors import SceneError
from .textures import AlbedoTexture

from . import validate


@dataclass(frozen=True)
class Camera:
    eye: np.ndarray
    target: np.ndarray
    up: np.ndarray
    fov_y_deg: float

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(r, u, f) as CONVENTIONS.md defines them."""
        f = _normalize(self.target - self.eye)
        r = _normalize(np.cross(f, self.up))
        u = np.cross(r, f)
        return r, u, f

    def pinhole(self, width: int, height: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(r·tan(fov_y/2)·W/H, u·tan(fov_y/2), f): pixel (x, y) looks along
        f + (2x/W − 1)·first + (1 − 2y/H)·second (CONVENTIONS.md pinhole)."""
        r, u, f = self.basis()
        t = math.tan(math.radians(self.fov_y_deg) / 2)
        return r * t * width / height, u * t, f


@dataclass(frozen=True)
class SpotLight:
    position: np.ndarray
    target: np.ndarray
    intensity: np.ndarray  # on-axis radiant intensity, W/sr per channel
    cutoff_deg: float
    beam_width_deg: float

    @property
    def axis(self) -> np.ndarray:
        return _normalize(self.target - self.position)

    def falloff(self, cos_theta: np.ndarray) -> np.ndarray:
        """CONVENTIONS.md: 1 inside the beam, linear in the angle to 0 at the cutoff."""
        theta = np.degrees(np.arccos(np.clip(cos_theta, -1.0, 1.0)))
        t = (self.cutoff_deg - theta) / (self.cutoff_deg - self.beam_width_deg)
        return np.clip(t, 0.0, 1.0)

    def power(self) -> np.ndarray:
        """Φ = 2π I [1 + (sin β − sin γ)/(γ − β)], the flux into the cone."""
        b, g = math.radians(self.beam_width_deg), math.radians(self.cutoff_deg)
        return 2 * math.pi * self.intensity * (1 + (math.sin(b) - math.sin(g)) / (g - b))


@dataclass(frozen=True)
class PointLight:
    position: np.ndarray
    intensity: np.ndarray  # radiant intensity in every direction, W/sr per channel

    def power(self) -> np.ndarray:
        return 4 * math.pi * self.intensity


@dataclass(frozen=True)
class DirectionalLight:
    direction: np.ndarray  # unit vector, the way the light travels
    irradiance: np.ndarray  # W/m² per channel on a surface facing the light


Light = SpotLight | PointLight | DirectionalLight


@dataclass(frozen=True)
class Material:
    name: str
    albedo: np.ndarray
    roughness: float | None  # None: Lambertian; else GGX α
    diffuse_weight: float  # f = w·albedo/π + (1 − w)·GGX; 1 for Lambertian
    texture: AlbedoTexture | None = None  # albedo = self.albedo × texture(uv) (scene/textures.py)

    @property
    def is_glossy(self) -> bool:
        return self.roughness is not None and self.diffuse_weight < 1.0


@dataclass
class Scene:
    path: Path
    camera: Camera
    lights: list[Light]  # at least one; they add
    materials: list[Material]
    triangles: np.ndarray  # (T, 3, 3) float32 world positions
    material_ids: np.ndarray  # (T,) uint32
    width: int = 256
    height: int = 256
    extra: dict = field(default_factory=dict)
    # Smooth shading and textures (docs/scenes.md): per triangle corner, or None for none at all.
    # vertex_normals: unit shading normals, equal to the face normal on "normals": "face" meshes.
    vertex_normals: np.ndarray | None = None  # (T, 3, 3) float32
    uvs: np.ndarray | None = None  # (T, 3, 2) float32, v = 0 at the image's top row

    @property
    def light(self) -> Light:
        """The first light (for code written for one spot)."""
        return self.lights[0]

    @light.setter
    def light(self, light: Light) -> None:
        # a new list: copies made with dataclasses.replace share the old one
        self.lights = [light, *self.lights[1:]]

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        pts = self.triangles.reshape(-1, 3)
        return pts.min(0), pts.max(0)

    @property
    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        """Centre and radius of the sphere around the bounding box (float64)."""
        lo, hi = (b.astype(np.float64) for b in self.bounds)
        return (lo + hi) / 2, float(np.linalg.norm(hi - lo)) / 2

    def face_normals(self) -> np.ndarray:
        t = self.triangles.astype(np.float64)
        n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        return (n / np.linalg.norm(n, axis=1, keepdims=True)).astype(np.float32)

    def shading_normals(self) -> np.ndarray:
        """(T, 3, 3) per-corner shading normals: the vertex normals, else the face normals."""
        if self.vertex_normals is not None:
            return self.vertex_normals
        return np.repeat(self.face_normals()[:, None], 3, axis=1)

    def texcoords(self) -> np.ndarray:
        """(T, 3, 2) per-corner UVs (zeros where the scene has none)."""
        if self.uvs is not None:
            return self.uvs
        return np.zeros((len(self.triangles), 3, 2), np.float32)

    @property
    def textures(self) -> list:
        """The distinct albedo textures of the materials, in first-use order."""
        out = []
        for m in self.materials:
            if m.texture is not None and all(m.texture is not t for t in out):
                out.append(m.texture)
        return out


def _normalize(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


class _Ctx:
    """Where we are in the file, so errors can say `scene.json: meshes[2].albedo: ...`."""

    def __init__(self, path: Path, allow_external_meshes: bool = False):
        self.path = path
        self.allow_external_meshes = allow_external_meshes

    def fail(self, key: str, what: str) -> SceneError:
        return SceneError(f"{self.path}: {key}: {what}")

    def file(self, rel: str, key: str, what: str) -> Path:
        """A file named relative to the scene file, which must exist and, unless allowed, lie
        inside the scene's folder (validate.mesh_path)."""
        path = validate.mesh_path(self.path, rel, key, self.fail, self.allow_external_meshes)
        if not path.is_file():
            raise self.fail(key, f"{what} not found: {path}")
        return path

    def get(self, obj: dict, key: str, where: str, default=...):
        if not isinstance(obj, dict):
            raise self.fail(where, "must be an object")
        if key not in obj:
            if default is ...:
                raise self.fail(f"{where}.{key}" if where else key, "missing")
            return default
        return obj[key]

    def vec(self, value, key: str, n: int = 3) -> np.ndarray:
        return validate.vector(value, key, self.fail, n)

    def number(self, value, key: str) -> float:
        return validate.number(value, key, self.fail)


def _box(ctx: _Ctx, spec, key: str) -> np.ndarray:
    lo = ctx.vec(ctx.get(spec, "min", key), f"{key}.min")
    hi = ctx.vec(ctx.get(spec, "max", key), f"{key}.max")
    if np.any(hi <= lo):
        raise ctx.fail(key, f"max {hi.tolist()} must exceed min {lo.tolist()} on every axis")
    c = np.array([[x, y, z] for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0])])
    # corner index = x + 2y + 4z; two triangles per face, wound outward (normals flip anyway)
    faces = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = []
    for a, b, cc, d in faces:
        tris += [(c[a], c[b], c[cc]), (c[a], c[cc], c[d])]
    return np.array(tris)


def _quad(ctx: _Ctx, spec, key: str) -> np.ndarray:
    corners = ctx.get(spec, "corners", key)
    if not isinstance(corners, list) or len(corners) != 4:
        raise ctx.fail(f"{key}.corners", "must be a list of 4 points")
    p = [ctx.vec(c, f"{key}.corners[{i}]") for i, c in enumerate(corners)]
    return np.array([(p[0], p[1], p[2]), (p[0], p[2], p[3])])


def mesh_file(ctx: _Ctx, rel, key: str):
    """The trimesh mesh of a `file` entry (all of a multi-mesh file merged, transforms
    applied)."""
    import trimesh

    if not isinstance(rel, str):
        raise ctx.fail(key, f"must be a file path, got {rel!r}")
    path = ctx.file(rel, key, "mesh file")
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:
        raise ctx.fail(key, f"cannot read mesh {path}: {exc}") from None
    if not hasattr(mesh, "triangles") or len(mesh.faces) == 0:
        raise ctx.fail(key, f"mesh {path} has no triangles")
    return mesh


def _material(ctx: _Ctx, spec: dict, key: str, name: str) -> Material:
    albedo = ctx.vec(ctx.get(spec, "albedo", key), f"{key}.albedo")
    if np.any(albedo < 0) or np.any(albedo > 1):
        raise ctx.fail(f"{key}.albedo", f"must be in [0, 1], got {albedo.tolist()}")
    rough = ctx.get(spec, "roughness", key, None)
    if rough is not None:
        rough = ctx.number(rough, f"{key}.roughness")
        if rough <= 0:
            raise ctx.fail(f"{key}.roughness", f"must be > 0 or null (Lambertian), got {rough}")
    weight = ctx.get(spec, "diffuse_weight", key, None)
    if weight is None:
        weight = 1.0 if rough is None else 0.0
    else:
        weight = ctx.number(weight, f"{key}.diffuse_weight")
        if not 0 <= weight <= 1:
            raise ctx.fail(f"{key}.diffuse_weight", f"must be in [0, 1], got {weight}")
        if rough is None and weight != 1:
            raise ctx.fail(f"{key}.diffuse_weight", "needs a GGX roughness (it is null)")
    return Material(name, albedo.astype(np.float32), rough, float(weight))


def _vec_of(ctx: _Ctx, spec: dict, name: str, key: str) -> np.ndarray:
    return ctx.vec(ctx.get(spec, name, key), f"{key}.{name}")


def _light(ctx: _Ctx, spec, key: str) -> Light:
    ltype = ctx.get(spec, "type", key)
    if ltype == "point":
        light = PointLight(position=_vec_of(ctx, spec, "position", key),
                           intensity=_vec_of(ctx, spec, "intensity", key))
    elif ltype == "directional":
        light = DirectionalLight(direction=_vec_of(ctx, spec, "direction", key),
                                 irradiance=_vec_of(ctx, spec, "irradiance", key))
    elif ltype == "spot":
        light = SpotLight(
            position=_vec_of(ctx, spec, "position", key),
            target=_vec_of(ctx, spec, "target", key),
            intensity=_vec_of(ctx, spec, "intensity", key),
            cutoff_deg=ctx.number(ctx.get(spec, "cutoff_deg", key), f"{key}.cutoff_deg"),
            beam_width_deg=ctx.number(ctx.get(spec, "beam_width_deg", key), f"{key}.beam_width_deg"),
        )
    else:
        raise ctx.fail(f"{key}.type", f"must be \"spot\", \"point\" or \"directional\", got {ltype!r}")
    return validate.light(light, ctx.fail, key)  # ranges and consistency, as the Python API's


def light_spec(light: Light) -> dict:
    """A light as its scene-file entry (the inverse of reading one), e.g. for saved view states."""
    def v(x):
        return [float(c) for c in x]

    if isinstance(light, PointLight):
        return {"type": "point", "position": v(light.position), "intensity": v(light.intensity)}
    if isinstance(light, DirectionalLight):
        return {"type": "directional", "direction": v(light.direction),
                "irradiance": v(light.irradiance)}
    return {"type": "spot", "position": v(light.position), "target": v(light.target),
            "intensity": v(light.intensity), "cutoff_deg": float(light.cutoff_deg),
            "beam_width_deg": float(light.beam_width_deg)}


def _lights(ctx: _Ctx, doc: dict) -> list[Light]:
    """`"lights": [...]` or the single `"light"` of the original schema."""
    if "light" in doc and "lights" in doc:
        raise ctx.fail("lights", "a scene has \"light\" or \"lights\", not both")
    if "light" in doc:
        return [_light(ctx, doc["light"], "light")]
    if "lights" not in doc:
        raise ctx.fail("lights", "missing (a scene needs \"lights\" or \"light\")")
    specs = doc["lights"]
    if not isinstance(specs, list) or not specs:
        raise ctx.fail("lights", f"must be a non-empty list of lights, got {specs!r}")
    return [_light(ctx, spec, f"lights[{i}]") for i, spec in enumerate(specs)]


def scene_camera(ctx: _Ctx, doc: dict) -> Camera:
    """The scene's `camera` object, validated."""
    cam = ctx.get(doc, "camera", "")
    return validate.camera(Camera(
        eye=ctx.vec(ctx.get(cam, "eye", "camera"), "camera.eye"),
        target=ctx.vec(ctx.get(cam, "target", "camera"), "camera.target"),
        up=ctx.vec(ctx.get(cam, "up", "camera"), "camera.up"),
        fov_y_deg=ctx.number(ctx.get(cam, "fov_y_deg", "camera"), "camera.fov_y_deg"),
    ), ctx.fail)


def load_scene(path: str | Path, camera: str | None = None, *,
               allow_external_meshes: bool = False) -> Scene:
    """A scene from a JSON file (CONVENTIONS.md, docs/scenes.md) or a glTF 2.0 file (.gltf,
    .glb: scene/gltf.py); `camera` names the glTF camera to use (default the first). Mesh and
    texture files must lie inside the scene's folder unless `allow_external_meshes` (scenes from
    elsewhere must not read any file on the machine)."""
    path = Path(path)
    ctx = _Ctx(path, allow_external_meshes)
    if not path.is_file():
        raise SceneError(f"{path}: scene file not found")
    if path.suffix.lower() in (".gltf", ".glb"):
        from .gltf import load_gltf_scene

        return load_gltf_scene(path, camera=camera)
    doc = validate.read_json(path)
    if not isinstance(doc, dict):
        raise SceneError(f"{path}: the scene must be a JSON object")
    if "gltf" in doc:
        from .gltf import load_json_with_gltf

        return load_json_with_gltf(ctx, doc, camera=camera)
    if camera is not None:
        raise ctx.fail("camera", f"a camera name ({camera!r}) selects a glTF camera; this "
                       "scene has no glTF")

    camera = scene_camera(ctx, doc)
    lights = _lights(ctx, doc)

    meshes = ctx.get(doc, "meshes", "")
    if not isinstance(meshes, list) or not meshes:
        raise ctx.fail("meshes", "empty scene: need a non-empty list of meshes")
    parts = [json_mesh(ctx, spec, f"meshes[{i}]", i) for i, spec in enumerate(meshes)]
    known = {"camera", "light", "lights", "meshes", "render"}
    scene = assemble(ctx, camera, lights, parts, 256, 256,
                     {k: v for k, v in doc.items() if k not in known})
    if "render" in doc:  # after the meshes, in the order of the file's checks
        r = doc["render"]
        scene.width = _size(ctx, ctx.get(r, "width", "render", 256), "render.width")
        scene.height = _size(ctx, ctx.get(r, "height", "render", 256), "render.height")
    return scene


@dataclass
class MeshPart:
    """One mesh's triangles with its material, before the scene's arrays are concatenated."""

    key: str  # where it came from, for messages: "meshes[2]" or "gltf node 'floor'"
    material: Material
    triangles: np.ndarray  # (T, 3, 3) world positions
    normals: np.ndarray | None = None  # (T, 3, 3) unit shading normals ("normals": "vertex")
    uvs: np.ndarray | None = None  # (T, 3, 2)


NORMALS = ("face", "vertex")


def json_mesh(ctx: _Ctx, spec, key: str, i: int) -> MeshPart:
    """One entry of "meshes": its shape, transform, material, normals and texture."""
    if not isinstance(spec, dict):
        raise ctx.fail(key, "must be an object")
    shapes = [k for k in ("file", "box", "quad") if k in spec]
    if len(shapes) != 1:
        raise ctx.fail(key, f"needs exactly one of file, box, quad (got {shapes or 'none'})")
    kind = shapes[0]
    normals_mode = spec.get("normals", "face")
    if normals_mode not in NORMALS:
        raise ctx.fail(f"{key}.normals", f"must be \"face\" or \"vertex\", got {normals_mode!r}")
    normals = uvs = file_texture = None
    if kind == "file":
        from .gltf import mesh_file_attributes

        t, normals, uvs, file_texture = mesh_file_attributes(ctx, spec["file"], f"{key}.file")
    elif kind == "box":
        t = _box(ctx, spec["box"], f"{key}.box")
    else:
        t = _quad(ctx, spec["quad"], f"{key}.quad")
        # the corners p0..p3 at uv (0, 0), (1, 0), (1, 1), (0, 1): a texture fills the quad
        uvs = np.array([[(0, 0), (1, 0), (1, 1)], [(0, 0), (1, 1), (0, 1)]], np.float64)
    if normals_mode == "face":
        normals = None
    elif normals is None:  # no normals in the file (or a box / quad): area-weighted
        from .gltf import area_weighted_normals

        normals = area_weighted_normals(t)
    where = f"{key}.{kind}"
    if "transform" in spec:
        where = f"{key}.transform"
        m = validate.matrix(spec["transform"], where, ctx.fail)
        with np.errstate(over="ignore", invalid="ignore"):  # validate.vertices says so
            t = t @ m[:3, :3].T + m[:3, 3]
        if normals is not None:
            from .gltf import transform_normals

            normals = transform_normals(normals, m)
    validate.vertices(t, where, ctx.fail)
    name = spec.get("name", f"{kind}{i}")
    material = _material(ctx, spec, key, str(name))
    if "texture" in spec:
        from .gltf import json_texture

        material = json_texture(ctx, spec["texture"], f"{key}.texture", material, file_texture,
                                uvs is not None)
    return MeshPart(key, material, t, normals, uvs)


def assemble(ctx: _Ctx, camera: Camera, lights: list[Light], parts: list[MeshPart],
             width: int, height: int, extra: dict) -> Scene:
    """The scene's arrays from its meshes: one material per part; degenerate triangles dropped
    with a warning; per-corner normals and UVs only where some part has them."""
    triangles = np.concatenate([p.triangles for p in parts])
    material_ids = np.concatenate([np.full(len(p.triangles), i, np.uint32)
                                   for i, p in enumerate(parts)])
    normals = uvs = None
    if any(p.normals is not None for p in parts):
        normals = np.concatenate([p.normals if p.normals is not None
                                  else np.repeat(_unit_normals(p.triangles)[:, None], 3, 1)
                                  for p in parts])
    if any(p.uvs is not None for p in parts):
        uvs = np.concatenate([p.uvs if p.uvs is not None else np.zeros((len(p.triangles), 3, 2))
                              for p in parts])

    degenerate = validate.degenerate(triangles)
    if np.any(degenerate):
        for i in np.unique(material_ids[degenerate]):
            n = int(np.sum(degenerate & (material_ids == i)))
            warnings.warn(f"{ctx.path}: {parts[i].key}: dropped {n} degenerate (zero-area) triangles")
        keep = ~degenerate
        triangles, material_ids = triangles[keep], material_ids[keep]
        normals = None if normals is None else normals[keep]
        uvs = None if uvs is None else uvs[keep]
    if len(triangles) == 0:
        raise ctx.fail("meshes", "empty scene: no triangle with a non-zero area")
    validate.geometry_offset(triangles, material_ids, ctx.fail)
    for k, tri, d in validate.lights_on_surfaces(lights, triangles):
        warnings.warn(f"{ctx.path}: light {k} at {np.round(lights[k].position, 6).tolist()} lies "
                      f"on {parts[int(material_ids[tri])].key} ({d:.2g} from it): which side it "
                      "lights is decided by rounding, and the methods and the reference decide it "
                      "apart; move it off the surface")
    return Scene(
        path=ctx.path,
        camera=camera,
        lights=lights,
        materials=[p.material for p in parts],
        triangles=triangles.astype(np.float32),
        material_ids=material_ids,
        width=width,
        height=height,
        extra=extra,
        vertex_normals=None if normals is None else normals.astype(np.float32),
        uvs=None if uvs is None else uvs.astype(np.float32),
    )


def _unit_normals(t: np.ndarray) -> np.ndarray:
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


def _size(ctx: _Ctx, v, key: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 8192:
        raise ctx.fail(key, f"must be an integer in [1, 8192], got {v!r}")
    return v
