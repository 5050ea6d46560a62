"""Property tests (hypothesis, issue #16): any scene file gives a Scene or a one-line SceneError,
never a traceback; any camera and light placement in the shipped scenes, at any intensity in
[1e-6, 1e6], gives finite, non-negative images whose indirect energy stays within a stated bound
of the reference's without visibility.

The profile (conftest.py) is derandomized, so CI runs the same examples every time; set
HYPOTHESIS_PROFILE=explore for a random, longer search."""

import json
import math
import re
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import SCENES, plane_scene
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from vsgl_wgpu.core.errors import SceneError
from vsgl_wgpu.scene.loader import load_scene

SIZE = 16


def _settings(rsm_size: int):
    """Tiny maps: shadow maps sized for the receivers reach 4096² (seconds per frame here)."""
    from vsgl_wgpu.frame.renderer import RenderSettings
    from vsgl_wgpu.frame.uniforms import ShadowSettings

    return RenderSettings(rsm_size=rsm_size, shadow=ShadowSettings(max_size=128))

# --- scene files ---------------------------------------------------------------------------------

NASTY = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e40, max_value=1e40),
    st.integers(min_value=-10**400, max_value=10**400),
    # integer literals past Python's 4300-digit str/int limit (json.dumps cannot write them)
    st.integers(min_value=4000, max_value=6000).map(lambda n: f"@@DIGITS{n}@@"),
    st.integers(min_value=-3, max_value=3),
    st.booleans(), st.none(), st.text(max_size=8),
    st.lists(st.floats(min_value=-1e3, max_value=1e3), max_size=5),
    st.lists(st.one_of(st.text(max_size=3), st.booleans(), st.floats()), min_size=3, max_size=3),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=3),
    st.lists(st.lists(st.integers(-5, 5), min_size=4, max_size=4), min_size=4, max_size=4),
)


def _base_doc() -> dict:
    return plane_scene(extra_meshes=[
        {"box": {"min": [-0.5, 0, -0.5], "max": [0.5, 1, 0.5]}, "albedo": [0.8, 0.2, 0.2],
         "roughness": 0.3, "transform": [[1, 0, 0, 1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]},
        {"quad": {"corners": [[-1, 0, -2], [1, 0, -2], [1, 2, -2], [-1, 2, -2]]},
         "albedo": [0.5, 0.5, 0.5], "roughness": None},
    ])


def _paths(node, prefix=()):
    """Every key path of a JSON document (containers and leaves)."""
    yield prefix
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in items:
        yield from _paths(v, (*prefix, k))


def _mutate(doc, path, value, delete: bool):
    *head, last = path
    node = doc
    for k in head:
        node = node[k]
    if delete and isinstance(node, dict):
        del node[last]
    else:
        node[last] = value


@st.composite
def scene_documents(draw):
    doc = _base_doc()
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if p]
        path = draw(st.sampled_from(paths))
        _mutate(doc, path, draw(NASTY), draw(st.booleans()))
    return doc


def _load_or_error(doc: dict):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "scene.json"
        text = re.sub(r'"@@DIGITS(\d+)@@"', lambda m: "1" + "0" * int(m[1]), json.dumps(doc))
        path.write_text(text)
        try:
            return load_scene(path)
        except SceneError as exc:
            msg = str(exc)
            assert msg.startswith(str(path)) and "\n" not in msg, msg
            return None


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(scene_documents())
def test_any_scene_file_loads_or_is_one_scene_error(doc):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # degenerate triangles dropped: warnings, not errors
        _load_or_error(doc)


# --- renders of valid scenes with extreme values -------------------------------------------------

LOG = st.floats(min_value=-6, max_value=6).map(lambda e: 10.0**e)
COORD = st.floats(min_value=-3, max_value=3)


@settings(max_examples=8)
@given(intensity=st.lists(LOG, min_size=3, max_size=3),
       albedo=st.lists(st.floats(0, 1), min_size=3, max_size=3),
       roughness=st.one_of(st.none(), st.floats(1e-3, 1)),
       position=st.lists(COORD, min_size=3, max_size=3),
       unit=st.sampled_from([1e-3, 1.0, 1e3]),
       method=st.sampled_from(["direct", "rsm", "vsgl", "ism"]))
def test_valid_scene_with_extreme_values_renders_finite(gpu, intensity, albedo, roughness,
                                                        position, unit, method):
    from vsgl_wgpu.frame.renderer import Renderer

    doc = _base_doc()
    doc["light"].update(intensity=intensity, position=position)
    doc["meshes"][1].update(albedo=albedo, roughness=roughness)
    k = unit  # the whole scene in another length unit
    for key in ("eye", "target"):
        doc["camera"][key] = [k * x for x in doc["camera"][key]]
    for key in ("position", "target"):
        doc["light"][key] = [k * x for x in doc["light"][key]]
    for mesh in doc["meshes"]:
        m = np.array(mesh.get("transform", np.eye(4)), float)
        mesh["transform"] = (np.diag([k, k, k, 1]) @ m).tolist()
    scene = _load_or_error(doc)
    if scene is None:
        return  # e.g. the spot aimed at itself
    r = Renderer(gpu, scene, SIZE, SIZE, method, _settings(32))
    r.frame()
    img = r.images()
    for name in ("direct", "indirect", "total"):
        a = getattr(img, name)
        assert np.isfinite(a).all() and (a >= 0).all(), name


# --- camera and light placements in the shipped scenes -------------------------------------------

SHIPPED = ("cornell_box", "glossy", "light_leak", "sun", "two_lights")
# Indirect energy of each method over the reference's without visibility (mean over the image),
# measured over random placements: RSM and VSGL 0.50–1.04, ISM (which removes occluded light)
# 0.12–1.0. Stated bounds, with the reference's noise added (4σ of its mean), for lights at
# least 2 % of the scene's size inside its bounding box, seen from a camera as far inside. A
# light or an eye on a wall's plane (hypothesis tries the box's faces first) is only checked for
# finite, non-negative images: there the rasteriser's edge-on fragments and the reference's ray
# offsets disagree on what is lit and seen (a spot in the Cornell box's corner, aimed along its
# floor's edge: RSM 7.8× the reference's; an eye on the sun scene's floor: VSGL 0.013 where the
# reference has 2e-13).
# Energy below 1e-6 of the light's irradiance scale (I/R², R the scene's radius) counts as none.
BOUNDS = {"rsm": (0.4, 1.6), "vsgl": (0.4, 1.6), "ism": (0.0, 1.6)}
INSIDE = 0.02


@st.composite
def placements(draw):
    name = draw(st.sampled_from(SHIPPED))
    unit = st.floats(0, 1)
    point = st.tuples(unit, unit, unit)
    inner = st.floats(INSIDE, 1 - INSIDE)
    light = st.one_of(st.tuples(inner, inner, inner), point)  # inside first, faces too
    return name, draw(point), draw(point), draw(light), draw(point), draw(LOG)


def _in_box(scene, u) -> np.ndarray:
    lo, hi = (b.astype(np.float64) for b in scene.bounds)
    return lo + np.asarray(u) * (hi - lo)


# A placement the generator found in a full-suite run (it walks a different tree there): the
# light_leak box's spot 17 cm from room A's outer wall, dimmed, aimed across the room at the
# divider and through the door at the far wall. Blocks of RSM texels across that depth edge
# (the divider's face beside the far wall, both facing −x) made clusters with their means in
# the air of room B, which lit the divider's other face: VSGL 3.7× the reference (RSM 1.07×, ISM
# 0.99×) until the cut took only clusters whose VPLs lie about one plane (vsgl_build.wgsl `flat`).
NEAR_WALL_SPOT = ("light_leak", (0.6176233556022853, 0.5388900405375422, 0.27597240740488),
                  (0.35024001568294155, 0.0, 0.47999866982193995),
                  (0.0423756549057051, 0.5221257574000912, 0.42871689758510667),
                  (1.0, 0.9046915549892494, 0.0), 0.005902106089922155)


@settings(max_examples=10, suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.filter_too_much])
@given(placements())
def test_placements_in_shipped_scenes(gpu, placement):
    from vsgl_wgpu.frame.renderer import Renderer
    from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

    name, eye, target, light_pos, light_target, intensity = placement
    assume(max(abs(np.subtract(eye, target))) > 0.05)  # the camera looks somewhere
    assume(max(abs(np.subtract(light_pos, light_target))) > 0.05)
    scene = load_scene(SCENES / f"{name}.json")
    light = scene.light
    if hasattr(light, "position"):
        kw = {"position": _in_box(scene, light_pos), "intensity": light.intensity * intensity}
        if hasattr(light, "target"):
            kw["target"] = _in_box(scene, light_target)
        light = replace(light, **kw)
    else:
        light = replace(light, irradiance=light.irradiance * intensity)
    camera = replace(scene.camera, eye=_in_box(scene, eye), target=_in_box(scene, target))
    renderers = {m: Renderer(gpu, scene, SIZE, SIZE, m, _settings(64)) for m in BOUNDS}
    try:
        for r in renderers.values():  # validated as a scene file's would be
            r.set_lights([light, *scene.lights[1:]])
            r.set_camera(camera)
    except SceneError as exc:
        assert "\n" not in str(exc)
        event("refused")
        return  # e.g. the spot aimed at itself, or the camera's up along its view
    event("rendered")
    inside = (all(INSIDE <= u <= 1 - INSIDE for u in eye)
              and (all(INSIDE <= u <= 1 - INSIDE for u in light_pos)
                   or not hasattr(light, "position")))
    event("energy bound checked" if inside else "light or eye on a face of the box: finite only")
    if inside:
        placed = renderers["rsm"].scene  # the renderers' own copy, with the light and camera set
        ref = ReferenceRenderer(gpu, placed, SIZE, SIZE, ReferenceSettings(spp=64)).render()
        novis = float(ref.indirect_novis.mean())
        noise = 4 * math.sqrt(float(ref.variance["indirect_novis"].sum())) / ref.indirect_novis.size
        # below 1e-6 of the irradiance scale (I/R², R the scene's radius, or E) counts as none:
        # an SG light's tails reach receivers that no path of the reference does (9e-24 seen)
        if hasattr(light, "intensity"):
            scale = float(np.max(light.intensity)) / scene.bounding_sphere[1] ** 2
        else:
            scale = float(np.max(light.irradiance))
        noise += 1e-6 * scale
    for method, r in renderers.items():
        r.frame()
        img = r.images()
        for image in ("direct", "indirect", "total"):
            a = getattr(img, image)
            assert np.isfinite(a).all() and (a >= 0).all(), (method, image)
        if inside:
            lo, hi = BOUNDS[method]
            got = float(img.indirect.mean())
            assert lo * novis - noise <= got <= hi * novis + noise, (method, got, novis, noise)


def test_vsgl_spot_aimed_through_a_door(gpu):
    from vsgl_wgpu.frame.renderer import Renderer
    from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

    name, eye, target, light_pos, light_target, intensity = NEAR_WALL_SPOT
    scene = load_scene(SCENES / f"{name}.json")
    light = replace(scene.light, position=_in_box(scene, light_pos),
                    target=_in_box(scene, light_target), intensity=scene.light.intensity * intensity)
    camera = replace(scene.camera, eye=_in_box(scene, eye), target=_in_box(scene, target))
    r = Renderer(gpu, scene, SIZE, SIZE, "vsgl", _settings(64))
    r.set_lights([light, *scene.lights[1:]])
    r.set_camera(camera)
    r.frame()
    ref = ReferenceRenderer(gpu, r.scene, SIZE, SIZE, ReferenceSettings(spp=64)).render()
    ratio = float(r.images().indirect.mean()) / float(ref.indirect_novis.mean())
    lo, hi = BOUNDS["vsgl"]
    assert lo <= ratio <= hi, f"VSGL indirect {ratio:.2f}× the reference's without visibility"
