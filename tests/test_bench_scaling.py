"""tools/bench_scaling.py's analysis and scenes, without rendering: log-log slopes, which passes
count as scaling, the scenes each axis builds."""

import sys

import numpy as np
import pytest
from conftest import ROOT

sys.path.insert(0, str(ROOT / "tools"))
import bench_scaling  # noqa: E402
from bench_common import cornell_doc, load_doc, ring_spots, sphere_mesh  # noqa: E402


def series(xs, passes):
    """A series whose frame is the sum of its passes, each a function of x."""
    rows = []
    for x in xs:
        grouped = {n: f(x) for n, f in passes.items()}
        rows.append({"gpu_ms": sum(grouped.values()), "grouped": grouped})
    return {"x": list(xs), "timings": rows}


def test_slope_of_power_laws():
    x = np.array([64, 256, 1024, 4096])
    assert bench_scaling.loglog_slope(x, 3e-3 * x) == pytest.approx(1.0)
    assert bench_scaling.loglog_slope(x, 5 * x**0.5) == pytest.approx(0.5)
    assert bench_scaling.loglog_slope(x, np.full(4, 2.0)) == pytest.approx(0.0, abs=1e-12)
    assert bench_scaling.loglog_slope(x, [0, 0, 0, 1.0]) is None  # one point with time


def test_summary_separates_fixed_from_scaling_passes():
    xs = [64**2, 128**2, 256**2, 512**2]
    s = series(xs, {"gbuffer": lambda x: 1e-4 * x, "rsm": lambda x: 20.0,
                    "shade": lambda x: 4e-4 * x, "tiny": lambda x: 1e-3})
    a = bench_scaling.summarise(s)
    assert a["scaling"] == ["gbuffer", "shade"] and a["fixed"] == ["rsm"]
    assert a["passes"]["tiny"]["negligible"]
    assert a["scaling_slope"] == pytest.approx(1.0)
    assert a["passes"]["rsm"]["slope"] == pytest.approx(0.0, abs=1e-12)
    # the fixed pass dominates the smallest frame, hence the frame's slope well under 1
    assert a["passes"]["rsm"]["first"] > 0.5 and a["frame_slope"] < 0.8
    lo, hi = a["scaling_share"]
    assert lo < 0.5 < hi < 1


def test_axes_build_the_work_they_name(tmp_path):
    doc = cornell_doc()
    assert len(doc["lights"]) == 1 and all(
        not m.get("file") or m["file"].startswith("/") for m in doc["meshes"])
    spots = ring_spots(doc, 7)
    assert len({tuple(s["position"]) for s in spots}) == 7
    lo, hi = np.array([0.0, 0.0, 0.0]), np.array([0.556, 0.5488, 0.5592])
    for s in spots:  # under the ceiling, inside the box, aimed at its floor
        assert np.all(lo < s["position"]) and np.all(np.array(s["position"]) < hi)
        assert s["target"][1] == 0.0
    base = load_doc(doc, tmp_path, "base")
    sphere = load_doc({**doc, "meshes": [*doc["meshes"],
                                         sphere_mesh(tmp_path, 3, **bench_scaling.SPHERE)]},
                      tmp_path, "sphere")
    assert len(sphere.triangles) - len(base.triangles) == 20 * 4**3
    axes = {a.name: a for a in bench_scaling.axes(quick=False)}
    assert axes["triangles"].values[0] == 3 and 20 * 4 ** axes["triangles"].values[-1] >= 1e6
    assert axes["lights"].values == (1, 2, 4, 8)
    pts = bench_scaling.points(bench_scaling.Axis("lights", "spots", (1, 4)), tmp_path)
    assert [p.x for p in pts] == [1, 4] and [len(p.scene.lights) for p in pts] == [1, 4]
    pts = bench_scaling.points(bench_scaling.Axis("pixels", "pixels", (64**2, 256**2)), tmp_path)
    assert [p.side for p in pts] == [64, 256] and pts[0].scene is pts[1].scene
