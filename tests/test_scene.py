"""Scene loading: the schema of CONVENTIONS.md, and every validation error names file and key."""

import json
import warnings

import numpy as np
import pytest
from conftest import SCENES, plane_scene

from vsgl_wgpu.core.errors import SceneError
from vsgl_wgpu.scene.loader import (DirectionalLight, PointLight, SpotLight, light_spec,
                                    load_scene)


def test_cornell_box_loads_in_metres():
    s = load_scene(SCENES / "cornell_box.json")
    lo, hi = s.bounds
    assert np.allclose(hi, [0.556, 0.5488, 0.5592]) and np.allclose(lo, 0)
    assert len(s.triangles) == 5 * 2 + 2 * 10  # five walls + two blocks of five quads
    assert all(m.roughness is None for m in s.materials)


def test_box_quad_and_transform(write_scene):
    t = [[0, -1, 0, 1.0], [1, 0, 0, 2.0], [0, 0, 1, 3.0], [0, 0, 0, 1]]  # 90° about z, then move
    doc = plane_scene(extra_meshes=[
        {"box": {"min": [0, 0, 0], "max": [1, 2, 3]}, "albedo": [1, 1, 1], "roughness": 0.2},
        {"quad": {"corners": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]}, "albedo": [0, 0, 0],
         "roughness": None, "transform": t},
    ])
    s = load_scene(write_scene(doc))
    box = s.triangles[s.material_ids == 1]
    assert len(box) == 12
    area = 0.5 * np.linalg.norm(np.cross(box[:, 1] - box[:, 0], box[:, 2] - box[:, 0]), axis=1)
    assert np.isclose(area.sum(), 2 * (1 * 2 + 2 * 3 + 1 * 3))
    quad = s.triangles[s.material_ids == 2]
    assert np.allclose(quad[0], [[1, 2, 3], [1, 3, 3], [0, 3, 3]])  # p' = M·[p; 1]
    assert s.materials[1].roughness == 0.2 and s.materials[1].diffuse_weight == 0.0


def test_mesh_file_through_trimesh(write_scene, tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    doc = plane_scene(extra_meshes=[{"file": "tri.obj", "albedo": [1, 1, 1], "roughness": None}])
    s = load_scene(write_scene(doc))
    assert np.allclose(s.triangles[s.material_ids == 1][0], [[0, 0, 0], [1, 0, 0], [0, 1, 0]])


def _error(write_scene, doc) -> str:
    return _error_at(write_scene(doc))


def _error_at(path, **kw) -> str:
    """The one-line SceneError of loading `path`, which names the file."""
    with pytest.raises(SceneError) as exc:
        load_scene(path, **kw)
    msg = str(exc.value)
    assert str(path) in msg and "\n" not in msg
    return msg


def test_missing_scene_file(tmp_path):
    with pytest.raises(SceneError, match="scene file not found"):
        load_scene(tmp_path / "nope.json")


def test_bad_json(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{"camera": {"eye": [0, 0, 1],}')
    with pytest.raises(SceneError, match=r"bad JSON at line 1 column"):
        load_scene(p)


def test_missing_mesh_file(write_scene):
    doc = plane_scene(extra_meshes=[{"file": "nope.obj", "albedo": [1, 1, 1], "roughness": None}])
    msg = _error(write_scene, doc)
    assert "meshes[1].file" in msg and "mesh file not found" in msg


def test_unreadable_mesh_file(write_scene, tmp_path):
    (tmp_path / "junk.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 99\n")
    doc = plane_scene(extra_meshes=[{"file": "junk.ply", "albedo": [1, 1, 1], "roughness": None}])
    msg = _error(write_scene, doc)
    assert "meshes[1].file" in msg and ("cannot read mesh" in msg or "no triangles" in msg)


def test_nan_vertices(write_scene):
    doc = plane_scene(extra_meshes=[{"quad": {"corners": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]},
                                     "albedo": [1, 1, 1], "roughness": None,
                                     "transform": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}])
    doc["meshes"][1]["quad"]["corners"][2] = [1, float("nan"), 0]
    msg = _error(write_scene, doc)
    assert "meshes[1].quad.corners[2]" in msg and "finite" in msg


def test_nan_vertices_in_mesh_file(write_scene, tmp_path):
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n")
    doc = plane_scene(extra_meshes=[{"file": "nan.obj", "albedo": [1, 1, 1], "roughness": None}])
    msg = _error(write_scene, doc)
    assert "meshes[1]" in msg and "NaN or infinite" in msg


def test_degenerate_triangles_dropped_with_warning(write_scene, tmp_path):
    (tmp_path / "d.obj").write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n")
    doc = plane_scene(extra_meshes=[{"file": "d.obj", "albedo": [1, 1, 1], "roughness": None}])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        s = load_scene(write_scene(doc))
    assert any("meshes[1]: dropped 1 degenerate" in str(w.message) for w in caught)
    assert (s.material_ids == 1).sum() == 1


@pytest.mark.parametrize("height,warned", [(0.5488, True), (0.5488 - 1e-3, False),
                                            (0.5488 + 1e-3, False)])
def test_light_on_a_surface_warned(write_scene, height, warned):
    # a point light in the Cornell box's ceiling plane: which side it lights is rounding's
    # choice (RSM, VSGL and ISM gave 1.95-1.98x the reference's indirect light there); 1 mm
    # below or above it is a well-posed scene
    doc = json.loads((SCENES / "cornell_box.json").read_text())
    doc["meshes"] = [m for m in doc["meshes"] if "quad" in m]
    doc["light"] = {"type": "point", "position": [0.278, height, 0.28], "intensity": [1, 1, 1]}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_scene(write_scene(doc))
    on = [str(w.message) for w in caught if "lies on" in str(w.message)]
    assert bool(on) == warned, on
    if warned:
        assert "light 0" in on[0] and "meshes[1]" in on[0] and "move it off" in on[0]


@pytest.mark.parametrize("albedo", [[1.2, 0.5, 0.5], [0.5, -0.1, 0.5]])
def test_albedo_outside_unit_interval(write_scene, albedo):
    msg = _error(write_scene, plane_scene(albedo=albedo))
    assert "meshes[0].albedo" in msg and "[0, 1]" in msg


@pytest.mark.parametrize("beam,cutoff", [(40, 30), (30, 30), (30, 95), (0, 30)])
def test_cone_angles_out_of_order(write_scene, beam, cutoff):
    doc = plane_scene()
    doc["light"].update(beam_width_deg=beam, cutoff_deg=cutoff)
    msg = _error(write_scene, doc)
    assert "light.cutoff_deg" in msg and "out of order" in msg


def test_empty_scene(write_scene):
    doc = plane_scene()
    doc["meshes"] = []
    assert "empty scene" in _error(write_scene, doc)


def test_scene_of_only_degenerate_triangles(write_scene):
    doc = plane_scene()
    doc["meshes"] = [{"quad": {"corners": [[0, 0, 0]] * 4}, "albedo": [1, 1, 1], "roughness": None}]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert "empty scene" in _error(write_scene, doc)


@pytest.mark.parametrize("mutate,key", [
    (lambda d: d.pop("camera"), "camera: missing"),
    (lambda d: d["camera"].pop("fov_y_deg"), "camera.fov_y_deg: missing"),
    (lambda d: d["camera"].update(eye=[0, 1]), "camera.eye: must be a list of 3 numbers"),
    (lambda d: d["light"].update(type="area"), "light.type"),
    (lambda d: d["light"].update(intensity=[1, -1, 1]), "light.intensity"),
    (lambda d: d["meshes"][0].update(roughness=0), "meshes[0].roughness"),
    (lambda d: d["meshes"][0].update(diffuse_weight=0.5), "meshes[0].diffuse_weight"),
    (lambda d: d["meshes"][0].update(box={"min": [0, 0, 0], "max": [1, 1, 1]}), "exactly one of"),
    (lambda d: d["meshes"][0].update(transform=[[1, 0, 0]]), "meshes[0].transform"),
    (lambda d: d.update(render={"width": 0, "height": 10}), "render.width"),
])
def test_other_schema_errors(write_scene, mutate, key):
    doc = plane_scene()
    mutate(doc)
    assert key in _error(write_scene, doc)


# --- lights -------------------------------------------------------------------------------------

SPOT = {"type": "spot", "position": [0, 1, 0], "target": [0, 0, 0], "intensity": [1, 2, 3],
        "cutoff_deg": 40, "beam_width_deg": 25}
POINT = {"type": "point", "position": [0.5, 2, 0], "intensity": [4, 0, 1]}
SUN = {"type": "directional", "direction": [0, -3, 4], "irradiance": [2, 2, 1]}


def _with_lights(lights) -> dict:
    doc = plane_scene()
    del doc["light"]
    doc["lights"] = lights
    return doc


def test_lights_of_three_types(write_scene):
    s = load_scene(write_scene(_with_lights([SPOT, POINT, SUN])))
    spot, point, sun = s.lights
    assert isinstance(spot, SpotLight) and np.allclose(spot.axis, [0, -1, 0])
    assert isinstance(point, PointLight) and np.allclose(point.position, [0.5, 2, 0])
    assert np.allclose(point.power(), 4 * np.pi * np.array([4, 0, 1]))
    assert isinstance(sun, DirectionalLight)
    assert np.allclose(sun.direction, [0, -0.6, 0.8]) and np.allclose(sun.irradiance, [2, 2, 1])
    assert s.light is spot and "lights" not in s.extra


def test_light_spec_is_the_scene_file_entry(write_scene):
    lights = load_scene(write_scene(_with_lights([SPOT, POINT, SUN]))).lights
    again = load_scene(write_scene(_with_lights([light_spec(x) for x in lights]))).lights
    for a, b in zip(lights, again, strict=True):
        assert type(a) is type(b)
        assert all(np.array_equal(getattr(a, f), getattr(b, f)) for f in a.__dataclass_fields__)


def test_single_light_is_the_first_of_lights(write_scene):
    s = load_scene(write_scene(plane_scene()))
    assert len(s.lights) == 1 and s.light is s.lights[0]


def test_light_setter_replaces_the_first_light_of_this_copy_only(write_scene):
    from dataclasses import replace

    s = load_scene(write_scene(_with_lights([SPOT, POINT])))
    copy = replace(s)
    moved = replace(s.light, position=np.array([0.0, 3.0, 0.0]))
    copy.light = moved
    assert copy.lights[0] is moved and copy.lights[1] is s.lights[1]
    assert s.light is not moved  # replace() shares the list; the setter must not mutate it


@pytest.mark.parametrize("lights,key,what", [
    ([], "lights", "non-empty list"),
    ({"type": "point"}, "lights", "non-empty list"),
    ([SPOT, 3], "lights[1]", "must be an object"),
    ([POINT, {**SUN, "type": "area"}], "lights[1].type", '"directional", got \'area\''),
    ([{**SUN, "direction": [0, 0, 0]}], "lights[0].direction", "non-zero"),
    ([{**POINT, "intensity": [1, -1, 1]}], "lights[0].intensity", "≥ 0"),
    ([{**SUN, "irradiance": [1, 1, -0.5]}], "lights[0].irradiance", "≥ 0"),
    ([SPOT, {k: v for k, v in POINT.items() if k != "position"}], "lights[1].position", "missing"),
    ([SUN, {**SPOT, "cutoff_deg": 20}], "lights[1].cutoff_deg", "out of order"),
    ([{**SPOT, "target": SPOT["position"]}], "lights[0].target", "equals lights[0].position"),
])
def test_light_errors(write_scene, lights, key, what):
    msg = _error(write_scene, _with_lights(lights))
    assert f"{key}: " in msg and what in msg, msg


def test_light_and_lights_or_neither(write_scene):
    both = plane_scene()
    both["lights"] = [POINT]
    assert 'lights: a scene has "light" or "lights", not both' in _error(write_scene, both)
    neither = plane_scene()
    del neither["light"]
    assert "lights: missing" in _error(write_scene, neither)


# --- robustness (issue #16) ---------------------------------------------------------------------

def _raw_error(tmp_path, text: str) -> str:
    path = tmp_path / "raw.json"
    path.write_text(text)
    return _error_at(path)


def test_deeply_nested_json_is_a_scene_error(tmp_path):
    """Was a RecursionError traceback."""
    assert "nested too deeply" in _raw_error(tmp_path, "[" * 100000 + "]" * 100000)


def test_huge_integer_literals_are_scene_errors(write_scene, tmp_path):
    """Over 4300 digits was Python's ValueError; 10**400 an OverflowError."""
    text = json.dumps(plane_scene())
    huge = "1" + "0" * 5000
    msg = _raw_error(tmp_path, text.replace('"fov_y_deg": 60', f'"fov_y_deg": {huge}'))
    assert "camera.fov_y_deg" in msg and "finite" in msg
    msg = _raw_error(tmp_path, text.replace('"eye": [0.0, 2.5, 1.8]', f'"eye": [{10**400}, 2, 1]'))
    assert "camera.eye" in msg and "finite" in msg


def test_transform_that_overflows(write_scene):
    doc = plane_scene()
    doc["meshes"][0]["transform"] = [[10**400, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    assert "meshes[0].transform: must be finite" in _error(write_scene, doc)
    k = 1e150  # finite in float64, inf in float32 (was a black image, exit 0)
    doc["meshes"][0]["transform"] = [[k, 0, 0, 0], [0, k, 0, 0], [0, 0, k, 0], [0, 0, 0, 1]]
    msg = _error(write_scene, doc)
    assert "meshes[0].transform" in msg and "within ±1e+07" in msg


@pytest.mark.parametrize("intensity", [1e300, 1e13, 1e-13, 3.5e38])
def test_intensity_outside_float32_rendering(write_scene, intensity):
    """1e300 gave NaN pixels, exit 0."""
    doc = plane_scene()
    doc["light"]["intensity"] = [intensity, 1, 1]
    msg = _error(write_scene, doc)
    assert "light.intensity" in msg and ("[1e-12, 1e+12]" in msg or "float32" in msg), msg


def test_geometry_far_from_the_origin_is_refused(write_scene):
    """A unit box at 1e8 has no two distinct float32 vertices: it rendered black, silently."""
    doc = plane_scene(size=1.0)
    off = 1e5
    doc["meshes"][0]["transform"] = [[1, 0, 0, off], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    msg = _error(write_scene, doc)
    assert "meshes[0]" in msg and "within 1000× its size" in msg, msg
    doc["meshes"][0]["transform"][0][3] = 100.0  # 100× its size: fine
    load_scene(write_scene(doc))


@pytest.mark.parametrize("value", [["1", "2", "3"], [True, 0, 1], [[1], [2], [3]], "123"])
def test_vectors_take_numbers_only(write_scene, value):
    """Strings and booleans passed as vector components (numpy converted them)."""
    doc = plane_scene()
    doc["light"]["position"] = value
    assert "light.position: must be a list of 3 numbers" in _error(write_scene, doc)


def test_degenerate_cut_off_is_per_triangle(write_scene):
    """The cut-off scaled with the whole scene: a ±1e6 ground quad dropped every triangle of a
    0.1-wide box."""
    doc = plane_scene(size=2e6, extra_meshes=[
        {"box": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}, "albedo": [1, 1, 1], "roughness": None}])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = load_scene(write_scene(doc))
    assert (s.material_ids == 1).sum() == 12


def test_mesh_files_outside_the_scene_folder(tmp_path):
    """A scene file could make the renderer read any mesh-like file on the machine."""
    inside = tmp_path / "scene"
    inside.mkdir()
    (tmp_path / "outside.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    for rel in ("../outside.obj", str(tmp_path / "outside.obj")):
        doc = plane_scene(extra_meshes=[{"file": rel, "albedo": [1, 1, 1], "roughness": None}])
        path = inside / "s.json"
        path.write_text(json.dumps(doc))
        msg = _error_at(path)
        assert "meshes[1].file" in msg and "outside the scene's folder" in msg
        assert "--allow-external-meshes" in msg
        s = load_scene(path, allow_external_meshes=True)
        assert (s.material_ids == 1).sum() == 1
