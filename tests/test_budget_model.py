"""The budget chooser on scenes it has never seen (vsgl_wgpu/apps/budget_model.py): the scene
features, the error model fitted on the scene family (tools/budget_train.py) and `choose`
predicting from it."""

import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from vsgl_wgpu.apps import budget
from vsgl_wgpu.apps.budget_model import (
    BudgetModel,
    SceneFeatures,
    load_model,
    scene_features,
    surface_distance,
)
from vsgl_wgpu.scene.loader import load_scene

ROOT = Path(__file__).resolve().parent.parent
W, H = 24, 18  # features at a small size: two frames each


def cornell_copy(write_scene, name: str, change) -> Path:
    """The Cornell box, changed by `change(doc)` (so its hash is not a swept one), meshes beside it."""
    doc = json.loads((ROOT / "scenes" / "cornell_box.json").read_text())
    change(doc)
    path = write_scene(doc, name)
    if not (path.parent / "cornell").exists():
        shutil.copytree(ROOT / "scenes" / "cornell", path.parent / "cornell")
    return path


def test_surface_distance():
    tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], np.float32)
    assert surface_distance([0.2, 0.2, 0.5], tri) == pytest.approx(0.5)  # above the inside
    assert surface_distance([2.0, 0.0, 0.0], tri) == pytest.approx(1.0)  # beyond a corner
    assert surface_distance([0.5, -0.3, 0.4], tri) == pytest.approx(0.5)  # beside an edge
    far = np.array([[[5, 5, 5], [6, 5, 5], [5, 6, 5]]], np.float32)
    assert surface_distance([0.2, 0.2, 0.5], np.concatenate([far, tri])) == pytest.approx(0.5)


def test_fit_recovers_a_linear_law_and_round_trips():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(60, len(SceneFeatures.names())))
    w = np.array([-3.0, 0.5, -0.2, 0, 0, 0.3, 0, 0, 0.1, 0.4])
    e = np.exp(w[0] + x @ w[1:] + rng.normal(scale=0.01, size=60))
    m = BudgetModel.fit(x, {"rsm defaults": {"indirect": e}}, ridge=1e-3)
    p = m.predict(SceneFeatures(*x[0]))["rsm defaults"]["indirect"]
    assert p == pytest.approx(e[0], rel=0.05)
    back = BudgetModel.from_json(json.loads(json.dumps(m.to_json())))
    assert back.predict(SceneFeatures(*x[0])) == m.predict(SceneFeatures(*x[0]))


def test_features_move_the_right_way(gpu, write_scene):
    """A wall between the lit room and the camera's (scene_family.two_rooms: only the door lets
    light through) has more occluded indirect light than the open Cornell box; a glossy floor
    raises the glossy fractions; a light 1 mm under the ceiling has a smaller gap; without the
    blocks, RSM's image (no y→x visibility) is nearer ISM's."""
    sys.path.insert(0, str(ROOT / "tools"))
    import scene_family

    box = scene_features(gpu, load_scene(cornell_copy(write_scene, "a.json", lambda d: None)), W, H)
    rooms = scene_features(gpu, load_scene(write_scene(scene_family.two_rooms(), "rooms.json")), W, H)
    assert all(math.isfinite(v) for v in box.vector()) and all(math.isfinite(v) for v in rooms.vector())
    assert rooms.occlusion > box.occlusion + 0.15, (rooms, box)
    assert rooms.shadowed == 1.0 and rooms.indirect_direct == 3.0  # the camera sees no direct light
    assert 0.7 < box.coverage < 0.8  # a square box in a 4:3 image: ¾
    assert box.glossy_pixels == 0 and box.glossy_flux == 0

    def glossy_near(d):
        d["meshes"][0]["roughness"] = 0.1  # the floor
        d["light"]["position"][1] = 0.5488 - 0.001  # 1 mm under the ceiling (1.9 cm before)
    near = scene_features(gpu, load_scene(cornell_copy(write_scene, "b.json", glossy_near)), W, H)
    assert near.glossy_pixels > 0.1 and near.glossy_flux > 0.1, near
    diag = float(np.linalg.norm([0.556, 0.5488, 0.5592]))
    assert near.light_gap == pytest.approx(math.log10(0.001 / diag), abs=0.01)
    assert box.light_gap == pytest.approx(math.log10((0.5488 - 0.53) / diag), abs=0.01)
    assert near.triangles == box.triangles

    def empty(d):
        del d["meshes"][5:]  # the blocks: nothing left in the box shadows indirect light
    hollow = scene_features(gpu, load_scene(cornell_copy(write_scene, "c.json", empty)), W, H)
    assert hollow.visibility_gap < box.visibility_gap - 0.3, (hollow, box)  # measured 0.44 apart


def test_shipped_model_predicts_finite_errors(gpu, write_scene):
    model = load_model()
    assert model is not None, "vsgl_wgpu/data/budget_model.json missing: run tools/budget_train.py"
    assert all(model.knows(budget.config_label(m, c)) for m, c in budget.CALIBRATION)
    x = scene_features(gpu, load_scene(cornell_copy(write_scene, "a.json", lambda d: None)), W, H)
    p = model.predict(x)
    assert all(0 < v < math.inf for per in p.values() for v in per.values()), p
    assert model.held_out["instances"] >= 1 and "held-out median error" in model.accuracy()


def test_unseen_scene_gets_a_predicted_choice_with_indirect_light(gpu, write_scene):
    """A Cornell box with a recoloured wall: no sweep has measured it; without calibration the
    candidates are timed on it and their errors predicted from its features; the choice has
    indirect light and the message says the error is predicted and how well the model does."""
    def recolour(d):
        d["meshes"][3]["albedo"] = [0.2, 0.3, 0.6]
    path = cornell_copy(write_scene, "blue.json", recolour)
    c = budget.choose(load_scene(path), path, gpu.description, 32, 24, target_error=1.0,
                      methods=("rsm", "vsgl"), sweep_dir=path.parent / "none", gpu=gpu)
    assert c.measured and c.method in ("rsm", "vsgl") and c.settings is not None, c.message
    assert "predicted" in c.message and "held-out" in c.message and "no sweep" in c.message
    # an unreachable target: said so, and the most accurate (predicted) within the budget
    c = budget.choose(load_scene(path), path, gpu.description, 32, 24, target_error=1e-9,
                      budget_ms=1e6, methods=("rsm", "vsgl"), sweep_dir=path.parent / "none",
                      gpu=gpu)
    assert c.measured and c.method != "direct" and "NO predicted configuration meets" in c.message
