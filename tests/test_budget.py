"""`render --budget-ms / --budget-error`: the choice from measured fronts (vsgl_wgpu/apps/budget.py),
its fallback when nothing was measured for the scene/adapter and no device is given, the
calibration on an unseen scene, and the CLI wiring."""

import json

import pytest
from conftest import plane_scene

from vsgl_wgpu.apps import budget
from vsgl_wgpu.frame.renderer import RenderSettings
from vsgl_wgpu.scene.loader import load_scene

ADAPTER = "test adapter"


def _row(method, config, ms, err, tot=None):
    return {"method": method, "config": config, "label": budget_label(method, config),
            "gpu_ms": ms, "indirect": {"relmse": err * 1.1, "relmse_corrected": err},
            "total": {"relmse": tot or err / 2, "relmse_corrected": tot or err / 2}}


def budget_label(method, config):
    return method + " " + " ".join(f"{k}={v}" for k, v in config.items())


ROWS = [
    _row("direct", {"rsm_size": 256}, 3.0, 0.3),
    _row("rsm", {"rsm_size": 256, "samples": 32, "low_factor": 4}, 7.0, 0.09),
    _row("rsm", {"rsm_size": 256, "samples": 64, "low_factor": 2}, 8.0, 0.03),
    _row("rsm", {"rsm_size": 256, "samples": 256, "low_factor": 1}, 23.0, 0.018),
    _row("vsgl", {"rsm_size": 256, "count": 16}, 7.5, 0.07),
    _row("vsgl", {"rsm_size": 256, "count": 1024}, 120.0, 0.016),
]


@pytest.fixture
def measured(tmp_path, write_scene):
    path = write_scene(plane_scene())
    scene = load_scene(path)
    d = tmp_path / "sweep"
    d.mkdir()
    doc = {"scene": path.stem, "scene_hash": budget.scene_hash(scene, path), "size": [64, 64],
           "adapter": ADAPTER, "date": "2026-01-01T00:00:00", "rows": ROWS}
    (d / "scene.json").write_text(json.dumps(doc))
    return path, scene, d


def choose(measured, **kw):
    path, scene, d = measured
    kw.setdefault("adapter", ADAPTER)
    kw.setdefault("size", (64, 64))
    return budget.choose(scene, path, kw.pop("adapter"), *kw.pop("size"), sweep_dir=d, **kw)


def test_render_settings_from_a_configuration():
    s = budget.render_settings("rsm", {"rsm_size": 128, "samples": 64, "gone": 1})
    assert s.rsm_size == 128 and s.rsm.samples == 64 and s.vsgl == RenderSettings().vsgl
    s = budget.render_settings("vsgl", {"count": 64}, base=RenderSettings(exposure=2.0))
    assert s.vsgl.count == 64 and s.exposure == 2.0
    assert budget.method_settings_field("direct") is None
    assert budget.method_settings_field("rsm") == "rsm"


def test_budget_ms_picks_the_most_accurate_within_the_budget(measured):
    c = choose(measured, budget_ms=10)
    assert c.measured and c.method == "rsm" and c.config["samples"] == 64
    assert c.settings.rsm.samples == 64 and c.settings.rsm.low_factor == 2
    assert "chose" in c.message and "most accurate" in c.message and "8 ms" in c.message


def test_target_error_picks_the_cheapest_meeting_it(measured):
    c = choose(measured, target_error=0.02)
    assert c.method == "rsm" and c.config["samples"] == 256  # 23 ms beats vsgl's 120 ms
    c = choose(measured, target_error=0.08)
    assert c.method == "vsgl" and c.config["count"] == 16  # 7.5 ms, error 0.07
    c = choose(measured, target_error=0.02, budget_ms=20)  # none meets both: said, and the
    assert c.measured and c.config["samples"] == 64  # most accurate within 20 ms (not direct)
    assert "NO measured configuration meets indirect relMSE ≤ 0.02" in c.message
    c = choose(measured, target_error=0.05, metric="total")
    assert c.method == "rsm" and c.config["samples"] == 32  # total errors are half


def test_time_scales_with_the_pixel_count(measured):
    c = choose(measured, budget_ms=10, size=(128, 128))  # 4× the pixels: 7 ms → 28 ms
    assert not c.measured
    c = choose(measured, budget_ms=100, size=(128, 128))
    assert c.config.get("samples") == 256 and "×4" in c.message


def test_fallback_without_a_measurement(measured, write_scene):
    c = choose(measured, budget_ms=10, adapter="another GPU")
    assert not c.measured and c.settings is None and "not on another GPU" in c.message
    assert "\n" not in c.message and "falling back" in c.message
    other = write_scene(plane_scene(albedo=(0.2, 0.2, 0.2)), "other.json")
    c = budget.choose(load_scene(other), other, ADAPTER, 64, 64, budget_ms=10,
                      sweep_dir=measured[2])
    assert not c.measured and "no sweep measurement" in c.message


def test_cli_budget(gpu, measured, tmp_path, monkeypatch, capsys):
    from vsgl_wgpu.apps.cli import main

    path, scene, d = measured
    doc = json.loads((d / "scene.json").read_text())
    doc["adapter"] = gpu.description
    (d / "scene.json").write_text(json.dumps(doc))
    monkeypatch.setenv("VSGL_SWEEP_DIR", str(d))
    out = tmp_path / "o"
    assert main(["render", str(path), "--size", "64x64", "--out", str(out), "--budget-ms", "10"]) == 0
    text = capsys.readouterr().out
    assert "budget: chose rsm" in text and any(x.startswith("rsm 64x64") for x in text.splitlines())
    monkeypatch.setenv("VSGL_SWEEP_DIR", str(tmp_path / "empty"))
    # unmeasured: timed on the scene, errors predicted by the family's model (test_budget_model.py)
    assert main(["render", str(path), "--size", "32x32", "--out", str(out), "--budget-error",
                 "0.5", "--method", "direct", "--budget-no-calibrate"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("budget: timing 7 configurations on the scene"), lines
    chose = next(x for x in lines if x.startswith("budget: chose"))
    assert "predicted" in chose and "no sweep measurement" in chose
    method = chose.removeprefix("budget: chose ").split()[0]
    assert method != "direct" and any(x.startswith(f"{method} 32x32") for x in lines)


def test_unseen_scene_is_calibrated_not_left_without_indirect_light(gpu, write_scene):
    """A scene no sweep measured (the Cornell box moved by 1 cm): the candidates are measured
    on it — each one's time at the requested size and its error against a short reference —
    and the choice is made from those; the message says it was calibrated and what it chose.
    Never the direct-only fallback while a candidate meets the target."""
    import shutil
    from pathlib import Path

    scenes = Path(__file__).resolve().parent.parent / "scenes"
    doc = json.loads((scenes / "cornell_box.json").read_text())
    doc["camera"]["eye"][0] += 0.01
    path = write_scene(doc, "hidden_cornell.json")
    shutil.copytree(scenes / "cornell", path.parent / "cornell")  # its meshes beside it
    scene = load_scene(path)
    lines = []
    c = budget.choose(scene, path, gpu.description, 32, 32, target_error=0.5, methods=("rsm",),
                      sweep_dir=path.parent / "none", calibrate_on=gpu)
    assert c.measured and c.method == "rsm", c.message
    assert "calibration on the scene" in c.message and "no sweep measurement" in c.message
    assert "measured, " in c.message and " predicted" in c.message  # both errors of the choice
    doc = budget.calibrate(gpu, scene, 32, 24, methods=("vsgl",), error_height=16, spp=16,
                           frames=1, progress=lines.append)
    assert doc["calibrated"] and [r["label"] for r in doc["rows"]] == [
        "vsgl count=16", "vsgl count=64", "vsgl defaults", "vsgl count=1024", "vsgl visibility=ism"]
    assert all(r["gpu_ms"] > 0 and r["indirect"]["relmse"] > 0 for r in doc["rows"])
    assert len(lines) == 6 and "calibrating 5 configurations" in lines[0]
