"""scenes/scene.schema.json (issue 15): a valid JSON Schema that accepts every shipped scene and
rejects what the loader rejects, on a set of broken scenes (the loader checks more, e.g. cone
order and degenerate cameras; the schema must never reject what the loader accepts)."""

import copy
import json

import pytest
from conftest import SCENES, plane_scene

from vsgl_wgpu.core.errors import SceneError
from vsgl_wgpu.scene.loader import load_scene

jsonschema = pytest.importorskip("jsonschema")

SCHEMA = json.loads((SCENES / "scene.schema.json").read_text())


def validator():
    cls = jsonschema.validators.validator_for(SCHEMA)
    cls.check_schema(SCHEMA)
    return cls(SCHEMA)


def test_schema_accepts_every_shipped_scene():
    v = validator()
    shipped = [p for p in sorted(SCENES.glob("*.json")) if p.name != "scene.schema.json"]
    assert len(shipped) >= 8
    for p in shipped:
        errors = [e.message for e in v.iter_errors(json.loads(p.read_text()))]
        assert not errors, (p.name, errors)
        load_scene(p)  # and the loader agrees


def broken_scenes():
    base = plane_scene()
    spot = base["light"]

    def with_(path, value):
        doc = copy.deepcopy(base)
        *keys, last = path
        obj = doc
        for k in keys:
            obj = obj[k]
        if value is KeyError:
            del obj[last]
        else:
            obj[last] = value
        return doc

    yield "no camera", with_(["camera"], KeyError)
    yield "fov 180", with_(["camera", "fov_y_deg"], 180)
    yield "eye of 2", with_(["camera", "eye"], [0, 1])
    yield "no light", with_(["light"], KeyError)
    yield "light and lights", {**base, "lights": [spot]}
    yield "empty lights", {**with_(["light"], KeyError), "lights": []}
    yield "unknown light type", with_(["light", "type"], "area")
    yield "spot without cutoff", with_(["light", "cutoff_deg"], KeyError)
    yield "negative intensity", with_(["light", "intensity"], [-1, 0, 0])
    yield "no meshes", with_(["meshes"], [])
    yield "two shapes", with_(["meshes", 0, "box"], {"min": [0, 0, 0], "max": [1, 1, 1]})
    yield "no shape", with_(["meshes", 0, "quad"], KeyError)
    yield "albedo above 1", with_(["meshes", 0, "albedo"], [1.5, 0, 0])
    yield "roughness 0", with_(["meshes", 0, "roughness"], 0)
    yield "weight without GGX", with_(["meshes", 0, "diffuse_weight"], 0.5)
    yield "normals smooth", with_(["meshes", 0, "normals"], "smooth")
    yield "transform 3x4", with_(["meshes", 0, "transform"], [[1, 0, 0, 0]] * 3)
    yield "render width 0", {**base, "render": {"width": 0, "height": 4}}


@pytest.mark.parametrize("name,doc", list(broken_scenes()), ids=[n for n, _ in broken_scenes()])
def test_schema_rejects_what_the_loader_rejects(write_scene, name, doc):
    with pytest.raises(SceneError):
        load_scene(write_scene(doc))
    assert list(validator().iter_errors(doc)), f"the schema accepts {name}"


def test_schema_accepts_gltf_references_and_new_keys(write_scene):
    v = validator()
    for doc in ({"gltf": "gltf_demo.glb"},
                {"gltf": "gltf_demo.glb", "camera": "top", "add_lights": [
                    {"type": "point", "position": [0, 1, 0], "intensity": [1, 1, 1]}]},
                {**plane_scene(), "$schema": "scene.schema.json"}):
        assert not list(v.iter_errors(doc)), doc
    doc = plane_scene()
    doc["meshes"][0].update(normals="vertex", texture=None)
    assert not list(v.iter_errors(doc))
    load_scene(write_scene(doc))
