"""tools/bench_gpu.py on lavapipe: the --quick run writes its tables and its image check passes
against the committed references; the full sizes are refused on a CPU adapter; the check's
comparison fails where an image is off by more than its tolerances."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

sys.path.insert(0, str(ROOT / "tools"))
import bench_gpu  # noqa: E402
from bench_common import variants  # noqa: E402

TOOL = ROOT / "tools" / "bench_gpu.py"
ENV = {**os.environ, "VSGL_ADAPTER": "cpu"}


def run(*args, timeout=120):
    return subprocess.run([sys.executable, TOOL, *map(str, args)], capture_output=True,
                          text=True, env=ENV, cwd=ROOT, timeout=timeout)


def test_quick_run_writes_tables_and_passes_the_image_check(tmp_path):
    p = run("--quick", "--out", tmp_path)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    info = json.loads((tmp_path / "gpu_bench.json").read_text())
    labels = [v.label for v in variants()]
    assert labels == ["direct", "rsm", "vsgl", "vsgl+ism", "ism"]
    assert info["check"]["source"]["kind"] == "committed"
    assert sorted(info["check"]["results"]) == sorted(f"{lb}-1light" for lb in labels)
    assert all(r["pass"] for r in info["check"]["results"].values())
    rows = info["results"]
    assert {(r["variant"], r["lights"]) for r in rows} == {(lb, n) for lb in labels for n in (1, 4)}
    for r in rows:
        assert "error" not in r, r
        assert r["gpu_ms"] > 0 and r["host_ms"] >= r["python_ms"] > 0, r
        assert set(r["grouped"]) >= {"gbuffer", "shadow", "direct", "composite"}, r
        assert r["views"] == (1 if r["lights"] == 1 else 9)  # 3 spots + a point's 6 faces
    assert info["status"].startswith("complete")
    md = (tmp_path / "gpu_bench.md").read_text()
    assert md.count("| PASS |") == len(labels) and "FAIL" not in md
    assert "## Goal check" in md and "| vsgl | ≤ 1 ms | not measured |" in md
    for lb in labels:
        assert f"### {lb}\n" in md


def test_full_sizes_refused_on_a_cpu_adapter(tmp_path):
    p = run("--out", tmp_path, timeout=60)
    assert p.returncode == 2
    assert "--quick" in p.stderr and "--force" in p.stderr
    assert not (tmp_path / "gpu_bench.json").exists()


@pytest.mark.parametrize("change, passes", [
    (lambda im: im, True),
    (lambda im: im * 1.003, True),  # within the 0.5 % of the mean
    (lambda im: im * 1.01, False),  # the mean 1 % off
    (lambda im: im + np.random.default_rng(0).normal(0, 0.05, im.shape) * im, False),  # relMSE
    (lambda im: np.where(np.arange(im.size).reshape(im.shape) == 7, np.nan, im), False),
])
def test_compare_tolerances(change, passes):
    rng = np.random.default_rng(1)
    ref = {k: rng.uniform(0.2, 1.0, (12, 16, 3)) for k in ("total", "indirect")}
    test = {k: change(v) for k, v in ref.items()}
    test["mask"] = np.ones((12, 16), bool)
    assert bench_gpu.compare(test, ref)["pass"] is passes


def test_time_guard_stops_between_configurations(gpu, tmp_path):
    """The guard keeps 10 s in hand: with 12 s to go it times configurations for about 2 s,
    then stops, having saved every row it made."""
    import time

    from bench_common import load_doc

    scenes = {n: load_doc(bench_gpu.scene_doc(n), tmp_path, f"c{n}") for n in (1, 4)}
    saved = []
    results, stopped = bench_gpu.run_timings(
        gpu, variants(bench_gpu.quick_settings()), [(32, 18)] * 20, scenes, 1, 0,
        time.perf_counter() + 12, lambda text: None, lambda rows: saved.append(len(rows)))
    assert stopped and 0 < len(results) < 20 * 2 * 5
    assert saved[-1] == len(results) and all("error" not in r for r in results)
