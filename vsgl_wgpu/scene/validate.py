"""What a scene may hold so that the float32 renderer draws it right: one set of checks for the
loader and for the Python API (`Renderer.set_light(s)`, `set_camera`).

Scene files are read in float64 but rendered in float32, so a value that is fine in the file can
overflow, underflow or lose its precision on the GPU. Every check below names the key and the
limit; the limits are what the renderer's float32 arithmetic leaves room for:
- a coordinate's magnitude at most `COORD_LIMIT` (float32 squares distances, and the VSGL
  moments multiply flux by squared positions);
- the geometry at most `OFFSET_LIMIT` × its own size from the origin: float32 has 24 bits, so a
  unit box at 1e8 has no two distinct vertices (it rendered black, silently);
- a light's intensity (W/sr) or irradiance (W/m²) either 0 or within `RADIOMETRIC_RANGE`;
- a point or spot light off every surface by more than `ON_SURFACE_REL` × its coordinates
  (a warning, not an error: `lights_on_surfaces`).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..core.errors import SceneError

COORD_LIMIT = 1e7
OFFSET_LIMIT = 1e3
RADIOMETRIC_RANGE = (1e-12, 1e12)
DEGENERATE_AREA_REL = 1e-12  # a triangle of area below this × (its longest edge)² is degenerate
ON_SURFACE_REL = 1e-7  # a light this × its coordinates from a surface lies on it (~1 ulp)

Fail = Callable[[str, str], SceneError]


def read_json(path: Path):
    """The JSON document of a scene file; any malformed input is a one-line SceneError."""
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: cannot read: {exc}") from None
    try:
        # integers longer than any valid value are read as floats (inf past float64), so that
        # they fail the range checks with their key instead of raising Python's 4300-digit
        # ValueError or an OverflowError on conversion
        return json.loads(text, parse_int=_parse_int)
    except json.JSONDecodeError as exc:
        raise SceneError(f"{path}: bad JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    except RecursionError:
        raise SceneError(f"{path}: bad JSON: nested too deeply") from None


def _parse_int(text: str) -> int | float:
    return int(text) if len(text) <= 18 else float(text)


def _is_number(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))


def number(value, key: str, fail: Fail) -> float:
    """A finite number within float32's range (booleans and strings are not numbers)."""
    if not _is_number(value):
        raise fail(key, f"must be a number, got {value!r}")
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x):
        raise fail(key, f"must be finite, got {value!r}")
    if abs(x) > np.finfo(np.float32).max:
        raise fail(key, f"outside float32's range, got {value!r}")
    return x


def vector(value, key: str, fail: Fail, n: int = 3) -> np.ndarray:
    """A list (or array) of `n` finite numbers, as float64."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != n or not all(map(_is_number, value)):
        raise fail(key, f"must be a list of {n} numbers, got {value!r}")
    try:
        arr = np.array([float(x) for x in value], np.float64)
    except OverflowError:
        arr = np.full(n, np.inf)
    if not np.all(np.isfinite(arr)):
        raise fail(key, f"must be finite, got {value!r}")
    return arr


def matrix(value, key: str, fail: Fail) -> np.ndarray:
    """A 4×4 row-major matrix of finite numbers."""
    what = "must be a 4×4 row-major matrix (list of 4 rows of 4 numbers)"
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != 4:
        raise fail(key, what)
    rows = []
    for row in value:
        if not isinstance(row, (list, tuple)) or len(row) != 4 or not all(map(_is_number, row)):
            raise fail(key, what)
        try:
            rows.append([float(x) for x in row])
        except OverflowError:
            raise fail(key, "must be finite") from None
    m = np.array(rows)
    if not np.all(np.isfinite(m)):
        raise fail(key, "must be finite")
    return m


def position(p: np.ndarray, key: str, fail: Fail) -> np.ndarray:
    if np.max(np.abs(p)) > COORD_LIMIT:
        raise fail(key, f"coordinates must lie within ±{COORD_LIMIT:g} (float32 rendering), "
                   f"got {p.tolist()}")
    return p


def radiometric(v: np.ndarray, key: str, fail: Fail) -> np.ndarray:
    lo, hi = RADIOMETRIC_RANGE
    if np.any(v < 0):
        raise fail(key, f"must be ≥ 0, got {v.tolist()}")
    if np.any((v != 0) & ((v < lo) | (v > hi))):
        raise fail(key, f"must be 0 or in [{lo:g}, {hi:g}] (float32 rendering; a unit of other "
                   f"scale, e.g. kW, brings it in), got {v.tolist()}")
    return v


def vertices(t: np.ndarray, key: str, fail: Fail) -> None:
    """A mesh's triangles after its transform: finite and within the coordinate limit."""
    bad = ~np.all(np.isfinite(t), axis=(1, 2))
    if np.any(bad):
        raise fail(key, f"{int(bad.sum())} triangles have NaN or infinite vertices")
    big = float(np.max(np.abs(t))) if t.size else 0.0
    if big > COORD_LIMIT:
        raise fail(key, f"vertices reach {big:.3g}: coordinates must lie within "
                   f"±{COORD_LIMIT:g} (float32 rendering)")


def geometry_offset(triangles: np.ndarray, material_ids: np.ndarray, fail: Fail) -> None:
    """Refuse geometry too far from the origin for its size (module docstring)."""
    pts = triangles.reshape(-1, 3)
    lo, hi = pts.min(0), pts.max(0)
    size = float(np.max(hi - lo))
    reach = float(np.max(np.abs(pts)))
    if reach > OFFSET_LIMIT * size:
        far = int(material_ids[int(np.argmax(np.abs(triangles).max(axis=(1, 2))))])
        raise fail(f"meshes[{far}]", f"the geometry reaches {reach:.3g} from the origin, "
                   f"{reach / size:.3g}× its size {size:.3g}: float32 positions keep it only "
                   f"within {OFFSET_LIMIT:g}× its size (translate the scene toward the origin)")


def degenerate(triangles: np.ndarray) -> np.ndarray:
    """Triangles of (near) zero area relative to their own edges (not the scene's size, so a
    large ground quad leaves a small box's triangles alone); float64 of the float32 vertices the
    GPU will see."""
    t = triangles.astype(np.float32).astype(np.float64)
    area = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    edges = np.stack([t[:, 1] - t[:, 0], t[:, 2] - t[:, 1], t[:, 0] - t[:, 2]], 1)
    longest = np.max(np.sum(edges * edges, axis=2), axis=1)
    return area <= DEGENERATE_AREA_REL * longest


def lights_on_surfaces(lights, triangles: np.ndarray) -> list[tuple[int, int, float]]:
    """(light index, triangle index, distance) for each point or spot light that lies on a
    triangle, within float32's resolution of their coordinates (`ON_SURFACE_REL` × the larger
    magnitude): which side of the surface such a light lights is decided by rounding, and each
    method and the reference decide it apart (a point light in the Cornell box's ceiling plane:
    RSM, VSGL and ISM 1.95-1.98× the reference's indirect light; 1 mm below it RSM and VSGL are
    within 3 % of the reference without visibility). Directional lights lie on nothing."""
    from trimesh.triangles import closest_point

    t = triangles.astype(np.float64)
    lo, hi, reach = t.min(1), t.max(1), np.abs(t).max(axis=(1, 2))
    found = []
    for k, lt in enumerate(lights):
        p = getattr(lt, "position", None)
        if p is None:
            continue
        p = np.asarray(p, np.float64)
        tol = ON_SURFACE_REL * np.maximum(reach, np.abs(p).max())
        # the closest points of the triangles whose boxes come within their tolerance
        near = np.all((lo - tol[:, None] <= p) & (p <= hi + tol[:, None]), axis=1)
        if not near.any():
            continue
        idx = np.flatnonzero(near)
        d = np.linalg.norm(closest_point(t[idx], np.repeat(p[None], len(idx), 0)) - p, axis=1)
        i = int(np.argmin(d / tol[idx]))
        if d[i] <= tol[idx[i]]:
            found.append((k, int(idx[i]), float(d[i])))
    return found


def mesh_path(scene_path: Path, rel, key: str, fail: Fail, allow_external: bool) -> Path:
    """A mesh file named in a scene: relative to the scene's folder and, unless allowed, inside
    it (a scene file must not make the renderer read any file on the machine)."""
    if not isinstance(rel, str):
        raise fail(key, f"must be a file path, got {rel!r}")
    folder = scene_path.parent.resolve()
    path = (folder / rel).resolve()
    if not allow_external and not path.is_relative_to(folder):
        raise fail(key, f"mesh {rel!r} is outside the scene's folder {folder} (allow it with "
                   "--allow-external-meshes, or load_scene(..., allow_external_meshes=True))")
    return path


# --- camera and lights: the loader and the Python API -------------------------------------------

def camera(cam, fail: Fail, key: str = "camera"):
    """A validated copy of a Camera (float64 vectors)."""
    from .loader import Camera

    if not isinstance(cam, Camera):
        raise fail(key, f"must be a Camera, got {cam!r}")
    eye = position(vector(cam.eye, f"{key}.eye", fail), f"{key}.eye", fail)
    target = position(vector(cam.target, f"{key}.target", fail), f"{key}.target", fail)
    up = vector(cam.up, f"{key}.up", fail)
    fov = number(cam.fov_y_deg, f"{key}.fov_y_deg", fail)
    if not 0 < fov < 180:
        raise fail(f"{key}.fov_y_deg", f"must be in (0, 180), got {fov}")
    f = target - eye
    if np.linalg.norm(f) == 0:
        raise fail(f"{key}.target", f"equals {key}.eye")
    if np.linalg.norm(np.cross(f, up)) < 1e-9 * np.linalg.norm(f) * max(np.linalg.norm(up), 1e-30):
        raise fail(f"{key}.up", "is parallel to the view direction (or zero)")
    return dataclasses.replace(cam, eye=eye, target=target, up=up, fov_y_deg=fov)


def light(lt, fail: Fail, key: str = "light"):
    """A validated copy of a SpotLight, PointLight or DirectionalLight (float64 vectors; a
    directional light's direction normalised)."""
    from .loader import DirectionalLight, PointLight, SpotLight

    if isinstance(lt, DirectionalLight):
        direction = vector(lt.direction, f"{key}.direction", fail)
        norm = np.linalg.norm(direction)
        if norm == 0:
            raise fail(f"{key}.direction", "must be non-zero (the way the light travels)")
        if abs(norm - 1.0) > 1e-12:  # a unit vector kept as it is: dividing moves its last bits
            direction = direction / norm
        return DirectionalLight(direction=direction, irradiance=radiometric(
            vector(lt.irradiance, f"{key}.irradiance", fail), f"{key}.irradiance", fail))
    if not isinstance(lt, (SpotLight, PointLight)):
        raise fail(key, f"must be a SpotLight, PointLight or DirectionalLight, got {lt!r}")
    pos = position(vector(lt.position, f"{key}.position", fail), f"{key}.position", fail)
    intensity = radiometric(vector(lt.intensity, f"{key}.intensity", fail), f"{key}.intensity",
                            fail)
    if isinstance(lt, PointLight):
        return PointLight(position=pos, intensity=intensity)
    target = position(vector(lt.target, f"{key}.target", fail), f"{key}.target", fail)
    cutoff = number(lt.cutoff_deg, f"{key}.cutoff_deg", fail)
    beam = number(lt.beam_width_deg, f"{key}.beam_width_deg", fail)
    if not 0 < beam < cutoff < 90:
        raise fail(f"{key}.cutoff_deg",
                   f"cone angles out of order: need 0 < beam_width_deg < cutoff_deg < 90, got "
                   f"beam_width_deg={beam}, cutoff_deg={cutoff}")
    if np.linalg.norm(target - pos) == 0:
        raise fail(f"{key}.target", f"equals {key}.position")
    return SpotLight(position=pos, target=target, intensity=intensity, cutoff_deg=cutoff,
                     beam_width_deg=beam)


def api_fail(where: str) -> Fail:
    """`fail` for values given through the Python API (no file to name)."""
    return lambda key, what: SceneError(f"{where}: {key}: {what}")
