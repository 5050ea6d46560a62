"""glTF 2.0 scenes, albedo textures and smooth normals (issue 15): the loader's mappings, every
method on the shipped glTF scene, the G-buffer's texture filtering, the reference against Mitsuba
through the export on the textured scene, and vertex normals against the reference."""

import json
import math
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, SCENES, mask_of, render_method

from vsgl_wgpu.core.errors import SceneError
from vsgl_wgpu.scene.gltf import LM_PER_W
from vsgl_wgpu.scene.loader import PointLight, SpotLight, load_scene
from vsgl_wgpu.scene.textures import sample_bilinear
from vsgl_wgpu.truth.metrics import energy_ratio, noise_relmse, relmse
from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

GLB = SCENES / "gltf_demo.glb"
SIZE = (32, 24)

sys.path.insert(0, str(ROOT / "tools"))
import make_gltf_scene  # noqa: E402  (the generator: its constants are the file's)


@pytest.fixture(scope="module")
def demo():
    return load_scene(GLB)


def material(scene, name):
    return next(m for m in scene.materials if m.name == name)


def tris_of(scene, name):
    i = [m.name for m in scene.materials].index(name)
    return scene.triangles[scene.material_ids == i], i


def test_shipped_glb_is_what_the_generator_writes():
    assert GLB.read_bytes() == make_gltf_scene.build()


def test_gltf_camera_lights_materials(demo):
    cam = demo.camera
    assert np.allclose(cam.eye, [0.0, 1.5, 3.4]) and cam.fov_y_deg == pytest.approx(45)
    f = (cam.target - cam.eye) / np.linalg.norm(cam.target - cam.eye)
    want = np.subtract([0.0, 0.35, -0.3], cam.eye)
    assert np.allclose(f, want / np.linalg.norm(want), atol=1e-9)
    assert (demo.width, demo.height) == (341, 256)  # aspectRatio 4:3 at 256 rows
    (spot,) = demo.lights
    assert isinstance(spot, SpotLight)
    # 6830 cd × colour → W/sr by 683 lm/W
    assert np.allclose(spot.intensity, np.array([1.0, 0.95, 0.85]) * 6830 / LM_PER_W)
    assert (spot.cutoff_deg, spot.beam_width_deg) == pytest.approx((40, 25))
    aim = np.subtract([0.0, 0.0, -0.3], [0.3, 2.4, 1.2])
    assert np.allclose(spot.axis, aim / np.linalg.norm(aim), atol=1e-9)
    # metallic-roughness: exact factors from the file's JSON (trimesh keeps 8 bits of them)
    box = material(demo, "blue_box")
    assert np.array_equal(box.albedo, np.float32([0.25, 0.45, 0.8])) and box.roughness is None
    gold = material(demo, "gold_sphere")
    assert (gold.roughness, gold.diffuse_weight) == pytest.approx((0.25, 0.5))  # α = r², w = 1 − m
    floor = material(demo, "checker_floor")
    assert floor.texture is not None and floor.texture.size == (64, 64)
    assert len(floor.texture.levels) == 7  # 64² … 1²


def test_gltf_node_hierarchy_and_attributes(demo):
    box, _ = tris_of(demo, "blue_box")
    # parent translation (0.45, 0, −0.35) ∘ child TRS: centre at (0.45, 0.35, −0.35), edge 0.7,
    # turned 30° about y
    pts = box.reshape(-1, 3)
    assert np.allclose(pts.mean(0), [0.45, 0.35, -0.35], atol=1e-6)
    assert np.allclose(pts[:, 1].min(), 0.0, atol=1e-6) and np.allclose(pts[:, 1].max(), 0.7)
    turned = 0.7 * (math.cos(math.radians(30)) + math.sin(math.radians(30)))  # footprint width
    assert np.ptp(pts[:, 0]) == pytest.approx(turned, abs=1e-6)
    assert np.ptp(pts[:, 2]) == pytest.approx(turned, abs=1e-6)
    # vertex normals: the sphere's from the file (radial), the flat meshes' their face normals
    sph, i = tris_of(demo, "gold_sphere")
    n = demo.vertex_normals[demo.material_ids == i]
    radial = sph - np.float32([-0.6, 0.4, 0.25])
    radial /= np.linalg.norm(radial, axis=-1, keepdims=True)
    assert np.allclose(n, radial, atol=1e-5)
    flat = demo.vertex_normals[demo.material_ids != i]
    face = demo.face_normals()[demo.material_ids != i]
    assert np.allclose(flat, face[:, None], atol=1e-6)
    # UVs: v = 0 at the image's top row; the floor's corner p0 (−2, 0, −2) has glTF uv (0, 0)
    fl, j = tris_of(demo, "checker_floor")
    uv = demo.uvs[demo.material_ids == j]
    at = np.isclose(fl, [-2, 0, -2]).all(-1)
    assert np.allclose(uv[at], [0, 0]) and np.allclose(uv[np.isclose(fl, [2, 0, 2]).all(-1)], [2, 2])


def test_camera_by_name_and_json_overrides(tmp_path, demo):
    top = load_scene(GLB, camera="top")
    assert np.allclose(top.camera.eye, [0, 4, 0.01]) and top.camera.fov_y_deg == pytest.approx(60)
    with pytest.raises(SceneError, match="main, top"):
        load_scene(GLB, camera="nope")
    shutil.copy(GLB, tmp_path)  # a scene's files lie in its folder (validate.mesh_path)
    doc = {"$schema": "scene.schema.json", "gltf": GLB.name, "camera": "top",
           "add_lights": [{"type": "point", "position": [0, 1, 0], "intensity": [1, 1, 1]}],
           "meshes": [{"box": {"min": [1, 0, 1], "max": [1.2, 0.2, 1.2]}, "albedo": [0.5, 0.5, 0.5]}],
           "render": {"width": 64, "height": 48}}
    p = tmp_path / "wrap.json"
    p.write_text(json.dumps(doc))
    s = load_scene(p)
    assert np.allclose(s.camera.eye, top.camera.eye) and (s.width, s.height) == (64, 48)
    assert isinstance(s.lights[0], SpotLight) and isinstance(s.lights[1], PointLight)
    assert len(s.materials) == len(demo.materials) + 1 and s.uvs is not None
    doc.update(camera={"eye": [0, 1, 3], "target": [0, 0, 0], "up": [0, 1, 0], "fov_y_deg": 40},
               lights=[{"type": "directional", "direction": [0, -1, 0], "irradiance": [2, 2, 2]}])
    del doc["add_lights"]
    p.write_text(json.dumps(doc))
    s = load_scene(p)
    assert np.allclose(s.camera.eye, [0, 1, 3]) and len(s.lights) == 1
    assert s.lights[0].irradiance[0] == 2


def test_khr_lights_units_and_defaults(tmp_path):
    w = make_gltf_scene.GlbWriter()
    d = w.doc
    d["materials"] = [{"name": "m"}]  # glTF defaults: white, metallic 1, roughness 1
    d["meshes"] = [{"primitives": [w.primitive([[0, 0, 0], [1, 0, 0], [0, 0, 1]], [[0, 1, 2]])]}]
    d["extensions"] = {"KHR_lights_punctual": {"lights": [
        {"type": "point", "intensity": 683.0, "color": [1.0, 0.5, 0.25]},
        {"type": "directional", "intensity": 1366.0},
        {"type": "spot", "intensity": 68.3},  # cones default: inner 0, outer π/4
    ]}}
    turn = [-math.sin(math.radians(45)), 0, 0, math.cos(math.radians(45))]  # −Z → −Y (down)
    d["nodes"] = [{"mesh": 0},
                  {"translation": [0, 2, 0], "children": [2, 3]},
                  {"translation": [1, 0, 0], "extensions": {"KHR_lights_punctual": {"light": 0}}},
                  {"rotation": turn, "extensions": {"KHR_lights_punctual": {"light": 1}},
                   "children": [4]},
                  {"extensions": {"KHR_lights_punctual": {"light": 2}}},
                  {"camera": 0, "translation": [0, 1, 3]}]
    d["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}]
    d["scenes"] = [{"nodes": [0, 1, 5]}]
    p = tmp_path / "lights.glb"
    p.write_bytes(w.glb())
    s = load_scene(p)
    point, sun, spot = s.lights
    assert np.allclose(point.position, [1, 2, 0]) and np.allclose(point.intensity, [1, 0.5, 0.25])
    assert np.allclose(sun.direction, [0, -1, 0], atol=1e-12) and np.allclose(sun.irradiance, 2)
    assert np.allclose(spot.axis, [0, -1, 0], atol=1e-12) and np.allclose(spot.intensity, 0.1)
    assert spot.cutoff_deg == pytest.approx(45) and 0 < spot.beam_width_deg < 0.1
    m = s.materials[0]
    assert np.allclose(m.albedo, 1) and m.diffuse_weight == 0 and m.roughness == 1
    assert (s.width, s.height) == (256, 256)  # no aspect ratio given


@pytest.mark.parametrize("method", ["direct", "rsm", "vsgl", "ism"])
def test_every_method_renders_the_gltf_scene(gpu, demo, method):
    r, img = render_method(gpu, demo, method, SIZE, 128)
    for a in (img.direct, img.indirect, img.total):
        assert np.all(np.isfinite(a)) and a.shape == (SIZE[1], SIZE[0], 3)
    assert img.direct.mean() > 0.01
    if method != "direct":
        assert img.indirect.mean() > 0.02 * img.direct.mean()
    # the checkerboard is on the floor: the bottom rows alternate between red and light checks
    rows = img.direct[-6:]
    redness = rows[..., 0] / np.maximum(rows[..., 1], 1e-6)
    assert redness.max() > 2.5 and redness.min() < 1.5


def test_gbuffer_albedo_is_the_filtered_texture(gpu, tmp_path, demo):
    """Magnified (a texel spans several pixels): level 0, bilinear, repeat, sRGB-decoded, ×
    factor, at the pixel centre's UV. Minified (a pixel spans many checks): the mip chain's
    average, not an aliased texel."""
    from vsgl_wgpu.truth import mitsuba_export as mx

    floor = material(demo, "checker_floor")
    for eye, target, up, fov, size in (([0.55, 0.6, 0.3], [0.55, 0.0, 0.3], [0, 0, -1], 20, (32, 24)),
                                       # 0.9 m per pixel, 3.6 of the 4 m floor: ~30 texels (lod 4.9)
                                       ([0.0, 40.0, 0.0], [0.0, 0.0, 0.0], [0, 0, -1], 5.157, (4, 4))):
        p = tmp_path / "close.json"
        shutil.copy(GLB, tmp_path)
        p.write_text(json.dumps({"gltf": GLB.name, "camera": {"eye": eye, "target": target, "up": up,
                                                              "fov_y_deg": fov}}))
        s = load_scene(p)
        r, _ = render_method(gpu, s, "direct", size, 64)
        albedo = r.graph.read_texture("gbuffer.material")[..., :3]
        dirs = mx.camera_rays(s, *size)[0]
        t = -s.camera.eye[1] / dirs[..., 1]
        hit = s.camera.eye + t[..., None] * dirs
        uv = np.stack([(hit[..., 0] + 2) / 2, (hit[..., 2] + 2) / 2], -1)
        if size != (4, 4):
            want = sample_bilinear(floor.texture, uv.reshape(-1, 2)).reshape(albedo.shape) * floor.albedo
            assert np.max(np.abs(albedo - want)) < 4e-3  # float16 G-buffer
        else:
            # the floor's pixels (the sphere and the box are seen from above too)
            on_floor = np.abs(r.graph.read_texture("gbuffer.position")[..., 1]) < 1e-4
            assert on_floor.sum() >= 8
            got = albedo[on_floor].astype(np.float64)
            mean = floor.texture.linear(len(floor.texture.levels) - 1)[0, 0] * floor.albedo
            assert np.allclose(got.mean(0), mean, rtol=0.08), (got, mean)
            assert got.std(0).max() < 0.1 * mean.max(), got  # no aliased light or dark check


def test_reference_matches_mitsuba_on_the_textured_gltf(gpu, demo):
    """The project's reference against Mitsuba through the export (bitmap textures, vertex
    normals, the glTF's spot and camera), within the renders' noise (tests/agreement.py), and
    a vertically flipped texture in Mitsuba is told apart."""
    pytest.importorskip("mitsuba")
    import dataclasses

    from agreement import agreement, assert_agree

    from vsgl_wgpu.scene.textures import AlbedoTexture
    from vsgl_wgpu.truth import mitsuba_export as mx

    W, H = SIZE
    r = ReferenceRenderer(gpu, demo, W, H, ReferenceSettings(spp=128, seed=1)).render()
    m = mx.render_mitsuba(demo, W, H, spp=512, seed=2)
    mask = mx.silhouette_mask(demo, W, H)
    assert mask.mean() > 0.4
    for part in ("direct", "indirect"):
        st = agreement(np.asarray(getattr(r, part), np.float32), np.asarray(r.variance[part]),
                       m.__dict__[part], m.variance[part], mask)
        assert_agree(f"gltf {part} reference vs Mitsuba", st)
    i = [x.name for x in demo.materials].index("checker_floor")
    tex = demo.materials[i].texture
    flipped = AlbedoTexture("flipped", [lv[::-1] for lv in tex.levels])
    bad = dataclasses.replace(demo, materials=[dataclasses.replace(x, texture=flipped) if k == i
                                               else x for k, x in enumerate(demo.materials)])
    mb = mx.render_mitsuba(bad, W, H, spp=128, seed=2)
    st = agreement(np.asarray(r.direct, np.float32), np.asarray(r.variance["direct"]), mb.direct,
                   mb.variance["direct"], mask)
    assert st["frac_bad"] > 0.05, st


# --- smooth normals ----------------------------------------------------------------------------


def sphere_scene(tmp_path, normals: str):
    """An icosphere (no normals in the OBJ file: area-weighted ones) on a floor under a spot."""
    v, f = make_gltf_scene.icosphere(2)
    obj = tmp_path / "sphere.obj"
    obj.write_text("".join(f"v {a} {b} {c}\n" for a, b, c in v)
                   + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f))
    doc = {"camera": {"eye": [0, 0.9, 2.4], "target": [0, 0.35, 0], "up": [0, 1, 0], "fov_y_deg": 40},
           "light": {"type": "spot", "position": [0.8, 2.0, 1.0], "target": [0, 0.3, 0],
                     "intensity": [4, 4, 4], "cutoff_deg": 40, "beam_width_deg": 30},
           "meshes": [{"name": "floor", "quad": {"corners": [[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2]]},
                       "albedo": [0.7, 0.7, 0.7]},
                      {"name": "ball", "file": "sphere.obj", "albedo": [0.8, 0.5, 0.3],
                       "normals": normals,
                       "transform": [[0.4, 0, 0, 0], [0, 0.4, 0, 0.4], [0, 0, 0.4, 0], [0, 0, 0, 1]]}]}
    p = tmp_path / f"sphere_{normals}.json"
    p.write_text(json.dumps(doc))
    return load_scene(p)


def test_vertex_normals_shade_smoothly(gpu, tmp_path):
    """G-buffer normals on the sphere: "vertex" follows the true sphere's radial normal (what
    interpolated normals approximate), "face" deviates by the facets' angle."""
    dev = {}
    for mode in ("face", "vertex"):
        s = sphere_scene(tmp_path, mode)
        r, _ = render_method(gpu, s, "direct", (48, 48), 64)
        pos = r.graph.read_texture("gbuffer.position")
        n = r.graph.read_texture("gbuffer.normal")[..., :3]
        on = (pos[..., 3] > 0) & (pos[..., 1] > 0.05)  # the sphere, not the floor
        radial = pos[..., :3] - [0, 0.4, 0]
        radial /= np.linalg.norm(radial, axis=-1, keepdims=True)
        cos = np.sum(n[on] * radial[on], -1) / np.linalg.norm(n[on], axis=-1)
        dev[mode] = np.degrees(np.arccos(np.clip(cos, -1, 1))).mean()
    assert dev["vertex"] < 1.0 and dev["face"] > 3.0, dev


@pytest.fixture(scope="module")
def smooth(gpu, tmp_path_factory):
    s = sphere_scene(tmp_path_factory.mktemp("smooth"), "vertex")
    return s, ReferenceRenderer(gpu, s, 48, 48, ReferenceSettings(spp=256, seed=5)).render()


def test_smooth_direct_and_rsm_match_the_reference(gpu, smooth):
    """Shading normals in the direct pass and in the RSM's VPLs (their normals and the cos θ_s /
    cos θ_g flux factor) against the reference's: the direct light and the full RSM gather
    (every texel a VPL, its convergence limit) agree with the reference's direct and
    indirect_novis as on flat scenes (tests/test_rsm_gather.py's bound)."""
    scene, ref = smooth
    r, img = render_method(gpu, scene, "rsm", (48, 48), 128, gather="full", vpl_clamp=0.0)
    m = mask_of(r)
    assert relmse(img.direct, ref.direct, m) < 2e-3 + noise_relmse(ref.variance["direct"], ref.direct, m)
    rv, var = ref.indirect_novis, ref.variance["indirect_novis"]
    noise = noise_relmse(var, rv, m)
    assert relmse(img.indirect, rv, m) <= noise * 1.5 + 5e-4
    sigma = np.sqrt(var[m].reshape(-1, 3).sum(0)) / rv[m].reshape(-1, 3).sum(0)
    assert np.all(np.abs(energy_ratio(img.indirect, rv, m) - 1) <= 0.015 + 4 * sigma)


def test_smooth_reference_matches_mitsuba(smooth):
    pytest.importorskip("mitsuba")
    from agreement import agreement, assert_agree

    from vsgl_wgpu.truth import mitsuba_export as mx

    scene, ref = smooth
    m = mx.render_mitsuba(scene, 48, 48, spp=512, seed=2)
    # the silhouette mask drops the sphere's facets' edges; keep the sphere's pixels (a smooth
    # surface has no crease there) but not its outline, from a face-id raycast
    ids, _ = mx.raycast(scene, scene.camera.eye, mx.camera_rays(scene, 48, 48,
                                                               [(0.5, 0.5), (0, 0), (1, 1), (0, 1), (1, 0)]))
    ball = scene.material_ids[np.maximum(ids, 0)] == 1
    mask = mx.silhouette_mask(scene, 48, 48) | np.all(ball & (ids >= 0), axis=0)
    for part in ("direct", "indirect"):
        st = agreement(np.asarray(getattr(ref, part), np.float32), np.asarray(ref.variance[part]),
                       m.__dict__[part], m.variance[part], mask)
        assert_agree(f"smooth sphere {part} reference vs Mitsuba", st)


# --- textures in JSON scenes, OBJ + MTL -----------------------------------------------------------


def test_obj_mtl_map_kd_and_image_textures(tmp_path):
    from PIL import Image

    img = np.zeros((4, 2, 3), np.uint8)
    img[0] = [255, 0, 0]  # the top row red
    Image.fromarray(img).save(tmp_path / "t.png")
    (tmp_path / "m.mtl").write_text("newmtl mat\nKd 1 1 1\nmap_Kd t.png\n")
    (tmp_path / "q.obj").write_text("mtllib m.mtl\nusemtl mat\nv 0 0 0\nv 1 0 0\nv 1 0 1\n"
                                    "vt 0 0\nvt 1 0\nvt 1 1\nf 1/1 2/2 3/3\n")
    quad = {"quad": {"corners": [[0, 0, 0], [1, 0, 0], [1, 0, 1], [0, 0, 1]]}, "albedo": [1, 1, 1]}
    doc = {"camera": {"eye": [0, 2, 2], "target": [0, 0, 0], "up": [0, 1, 0], "fov_y_deg": 40},
           "light": {"type": "point", "position": [0, 2, 0], "intensity": [1, 1, 1]},
           "meshes": [{"file": "q.obj", "albedo": [0.5, 0.5, 0.5], "texture": "file"},
                      {**quad, "texture": "t.png"}, {**quad, "texture": None}]}
    p = tmp_path / "s.json"
    p.write_text(json.dumps(doc))
    s = load_scene(p)
    a, b, c = s.materials
    assert a.texture is not None and np.array_equal(a.texture.levels[0], img)
    assert np.array_equal(b.texture.levels[0], img) and c.texture is None
    # OBJ's v = 0 is the image's bottom row: ours 1 (the top is v = 0)
    assert np.allclose(s.uvs[0], [[0, 1], [1, 1], [1, 0]])
    for bad, msg in (({"box": {"min": [0, 0, 0], "max": [1, 1, 1]}, "albedo": [1, 1, 1],
                       "texture": "t.png"}, "needs UVs"),
                     ({**quad, "texture": "file"}, "no base-colour texture|needs UVs"),
                     ({**quad, "texture": "missing.png"}, "not found"),
                     ({**quad, "normals": "smooth"}, "normals")):
        doc["meshes"] = [bad]
        p.write_text(json.dumps(doc))
        with pytest.raises(SceneError, match=msg):
            load_scene(p)


def test_cli_renders_gltf_with_a_named_camera(tmp_path):
    def run(*args):
        return subprocess.run([sys.executable, "-m", "vsgl_wgpu", "render", GLB, "--method",
                               "direct", "--size", "32x24", *args], capture_output=True, text=True,
                              cwd=ROOT, timeout=300)

    a, b = tmp_path / "a", tmp_path / "b"
    assert run("--out", a).returncode == 0
    p = run("--out", b, "--camera", "top")
    assert p.returncode == 0, p.stderr
    assert not np.allclose(np.load(a / "total.npy"), np.load(b / "total.npy"))
    bad = run("--out", b, "--camera", "nope")
    assert bad.returncode == 2 and "main, top" in bad.stderr
