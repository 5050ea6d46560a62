"""GPU benchmark: every method at 1920×1080 and 3840×2160, 1 and 4 lights (Cornell box), per-pass
GPU times from timestamp queries, host frame time and Python time per frame, after an image check
against lavapipe at 128×96; writes docs/gpu_bench.md and docs/gpu_bench.json.

    tools/setup.sh && .venv/bin/python tools/bench_gpu.py      # on a machine with a GPU (≤ 8 min)
    .venv/bin/python tools/bench_gpu.py --quick --out /tmp/gb  # tiny sizes, few frames (CI)
    .venv/bin/python tools/bench_gpu.py --write-reference      # on lavapipe: docs/gpu_bench/

The image check renders every method at 128×96 on the benchmark's adapter and on lavapipe when
the machine has it (`DeviceSettings(adapter="cpu")`), otherwise against the images that
`--write-reference` committed under docs/gpu_bench/ from lavapipe; a method passes if its total
and its indirect image each have relMSE ≤ 1e-3 (silhouettes masked) and a mean within 0.5 %.
A time guard (`--time-limit`, default 450 s) stops the timings cleanly with what it has; the
outputs are rewritten after every configuration, so even a killed run leaves its tables.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import gc
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# run as a script, tools/ is on the path; bench_common puts the repository root there too
from bench_common import (  # noqa: E402
    ROOT,
    Variant,
    cornell_doc,
    load_doc,
    ring_spots,
    sources_hash,
    time_frames,
    variants,
)
from sweep import machine_line  # noqa: E402

from vsgl_wgpu.core.device import DeviceSettings, choose_adapter, get_gpu  # noqa: E402
from vsgl_wgpu.core.errors import UserError  # noqa: E402
from vsgl_wgpu.frame.renderer import Renderer, RenderSettings  # noqa: E402
from vsgl_wgpu.frame.uniforms import ShadowSettings  # noqa: E402
from vsgl_wgpu.truth.evaluate import markdown_row  # noqa: E402
from vsgl_wgpu.truth.metrics import relmse, silhouette_mask  # noqa: E402

SIZES = ((1920, 1080), (3840, 2160))
QUICK_SIZES = ((64, 36),)
LIGHTS = (1, 4)
CHECK_SIZE = (128, 96)
# tolerances of the image check: room for drivers that round transcendentals and order float
# sums differently (not yet measured on a GPU; lavapipe against its float16 references: relMSE
# ~2e-8), while a wrong binding, a missing barrier or a dropped dispatch moves whole regions
TOL_RELMSE, TOL_MEAN = 1e-3, 5e-3
# the project's goals, for the GPU frame at 1080p with one light on an H100-class GPU
GOALS = (("vsgl", 1.0), ("ism", 2.0))
GOAL_SIZE = (1920, 1080)
# a fourth light: a point light (six cube-face views) near the green wall, as two_lights.json
POINT = {"type": "point", "position": [0.15, 0.30, 0.40], "intensity": [0.1, 0.1, 0.1]}
DOC_TITLE = "GPU benchmark: every method at 1080p and 4K, 1 and 4 lights"


def scene_doc(lights: int) -> dict:
    """The Cornell box with its spot, or with two more spots and a point light (4 lights)."""
    doc = cornell_doc()
    if lights == 4:
        doc["lights"] += [*ring_spots(doc, 2), POINT]
    elif lights != 1:
        raise ValueError(f"lights must be 1 or 4, got {lights}")
    return doc


def quick_settings() -> RenderSettings:
    """--quick: the work per light view cut so that 4-light frames stay short on lavapipe (the
    defaults' 256 × 8192 ISM splats take ~1 s a view there); not figures to quote."""
    s = RenderSettings(rsm_size=128, shadow=ShadowSettings(size=256, pixel_rays=1))
    return dataclasses.replace(
        s, ism=dataclasses.replace(s.ism, vpls=64, tile=16, points_per_vpl=256),
        vsgl=dataclasses.replace(s.vsgl, count=16, visibility_tile=16,
                                 visibility_points_per_light=256))


class Log:
    def __init__(self):
        self.t0 = time.perf_counter()

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def __call__(self, text: str) -> None:
        print(f"[{self.elapsed():6.1f} s] {text}", flush=True)


# --- image check ---------------------------------------------------------------------------------

@dataclasses.dataclass
class Case:
    """One image of the check: a method variant on a lighting of the box."""

    variant: Variant
    lights: int

    @property
    def key(self) -> str:
        return f"{self.variant.label}-{self.lights}light"


def render_case(gpu, case: Case, scenes: dict) -> dict[str, np.ndarray]:
    r = Renderer(gpu, scenes[case.lights], *CHECK_SIZE, case.variant.method, case.variant.settings)
    r.frame()
    im = r.images()
    mask = silhouette_mask(r.graph.read_texture("gbuffer.position"),
                           r.graph.read_texture("gbuffer.normal"))
    return {"total": im.total, "indirect": im.indirect, "mask": mask}


def compare(test: dict, ref: dict) -> dict:
    """relMSE and mean ratio of the total and the indirect image; PASS within the tolerances."""
    out, ok = {}, True
    mask = test["mask"]
    for kind in ("total", "indirect"):
        t, r = test[kind].astype(np.float64), ref[kind].astype(np.float64)
        e = relmse(t, r, mask)
        ref_mean = float(r[mask].mean())
        ratio = float(t[mask].mean()) / ref_mean if ref_mean > 0 else float("nan")
        no_light = ref_mean == 0 and float(np.abs(t[mask]).max()) == 0  # direct: no indirect
        out[f"relmse_{kind}"], out[f"mean_{kind}"] = e, 1.0 if no_light else ratio
        ok &= (bool(np.isfinite(t).all()) and e <= TOL_RELMSE
               and abs(out[f"mean_{kind}"] - 1) <= TOL_MEAN)
    out["pass"] = ok
    return out


def lavapipe_available() -> bool:
    try:
        choose_adapter("cpu")
        return True
    except UserError:
        return False


def render_all(gpu, cases: list[Case], scenes: dict, log) -> dict[str, dict]:
    out = {}
    for c in cases:
        out[c.key] = render_case(gpu, c, scenes)
        log(f"check: rendered {c.key} at {CHECK_SIZE[0]}x{CHECK_SIZE[1]} on {gpu.description}")
    return out


def write_reference(gpu, cases: list[Case], scenes: dict, ref_dir: Path, log) -> None:
    """The committed reference of the check: every case on lavapipe, float16 (its rounding,
    relMSE ~1e-8, is far below the tolerance), with the adapter and the sources' hash."""
    if not gpu.is_cpu:
        raise SystemExit("--write-reference renders the reference images on lavapipe: run it "
                         "on a machine without a GPU, or with VSGL_ADAPTER=cpu")
    renders = render_all(gpu, cases, scenes, log)
    ref_dir.mkdir(parents=True, exist_ok=True)
    arrays = {f"{k}.{kind}": v[kind].astype(np.float16)
              for k, v in renders.items() for kind in ("total", "indirect")}
    np.savez_compressed(ref_dir / "reference.npz", **arrays)
    meta = {"adapter": gpu.description, "driver": gpu.adapter.info.get("description", ""),
            "date": datetime.date.today().isoformat(), "size": list(CHECK_SIZE),
            "sources": sources_hash(), "cases": list(renders),
            "command": ".venv/bin/python tools/bench_gpu.py --write-reference"}
    (ref_dir / "reference.json").write_text(json.dumps(meta, indent=1) + "\n")
    log(f"check: wrote {len(renders)} reference images to {ref_dir}")


def image_check(gpu, cases: list[Case], scenes: dict, ref_dir: Path, log) -> dict:
    """Every case on `gpu` against lavapipe on the same machine or, on lavapipe itself or
    without it, against the committed reference."""
    renders = render_all(gpu, cases, scenes, log)
    if not gpu.is_cpu and lavapipe_available():
        cpu = get_gpu(DeviceSettings(adapter="cpu", limits=gpu.limits_name))
        refs = render_all(cpu, cases, scenes, log)
        source = {"kind": "lavapipe", "adapter": cpu.description}
    else:
        meta_path = ref_dir / "reference.json"
        if not meta_path.is_file():
            log(f"check: no reference images in {ref_dir} and no second adapter to render them "
                "on: run `tools/bench_gpu.py --write-reference` on lavapipe")
            return {"source": {"kind": "missing"}, "results": {
                c.key: {"pass": False, "why": "no reference"} for c in cases}}
        meta = json.loads(meta_path.read_text())
        stored = np.load(ref_dir / "reference.npz")
        refs = {k: {kind: stored[f"{k}.{kind}"] for kind in ("total", "indirect")}
                for k in meta["cases"]}
        source = {"kind": "committed", **meta, "current_sources": sources_hash()}
        if source["sources"] != source["current_sources"]:
            log(f"check: the references were written for sources {source['sources']}, these "
                f"are {source['current_sources']}: a FAIL may be a change of the shading since; "
                "rerun --write-reference on lavapipe")
    results = {}
    for c in cases:
        if c.key not in refs:
            results[c.key] = {"pass": False, "why": "no reference"}
        else:
            results[c.key] = compare(renders[c.key], refs[c.key])
        r = results[c.key]
        figures = (f"relMSE total {r['relmse_total']:.2e}, indirect {r['relmse_indirect']:.2e}; "
                   f"mean {r['mean_total']:.4f}, {r['mean_indirect']:.4f}"
                   if "relmse_total" in r else r["why"])
        log(f"check: {c.key}: {'PASS' if r['pass'] else 'FAIL'} ({figures})")
    return {"source": source, "results": results}


# --- timings -------------------------------------------------------------------------------------

def run_timings(gpu, vs: list[Variant], sizes, scenes: dict, frames: int, warmup: int,
                deadline: float, log, save) -> tuple[list[dict], bool]:
    """One configuration at a time, in order of importance (1080p with one light first); stops
    when the next one would not fit before `deadline`."""
    results, longest = [], 0.0
    configs = [(s, n) for s in sizes for n in LIGHTS]
    for (w, h), n in configs:
        for v in vs:
            left = deadline - time.perf_counter()
            if left < max(10.0, 2 * longest):
                log(f"time guard: {left:.0f} s left, the longest configuration took "
                    f"{longest:.0f} s; stopping with {len(results)} of "
                    f"{len(configs) * len(vs)} configurations")
                return results, True
            t = time.perf_counter()
            row = {"variant": v.label, "method": v.method, "width": w, "height": h, "lights": n}
            try:
                r = Renderer(gpu, scenes[n], w, h, v.method, v.settings)
                built = time.perf_counter() - t
                timing = time_frames([r], frames, warmup, deadline)[0]
                row.update(views=len(r.views), build_s=built, **timing.as_dict())
                del r
            except Exception as exc:  # a limit this size exceeds: the other rows still count
                log(f"{w}x{h}, {n} light(s), {v.label}: ERROR {type(exc).__name__}: {exc}")
                results.append({**row, "error": f"{type(exc).__name__}: {exc}"})
                save(results)
                continue
            finally:
                gc.collect()
            longest = max(longest, time.perf_counter() - t)
            results.append(row)
            log(f"{w}x{h}, {n} light(s), {v.label}: GPU {timing.gpu_ms:.3f} ms, host "
                f"{timing.host_ms:.3f} ms, Python {timing.python_ms:.3f} ms "
                f"({timing.frames} frames, built in {built:.1f} s)")
            save(results)
    return results, False


# --- outputs -------------------------------------------------------------------------------------

def goal_check(gpu, results: list[dict]) -> list[dict]:
    out = []
    for label, budget in GOALS:
        row = next((r for r in results if r["variant"] == label and r["lights"] == 1
                    and (r["width"], r["height"]) == GOAL_SIZE), None)
        ms = None if row is None else row.get("gpu_ms")
        out.append({"method": label, "budget_ms": budget, "gpu_ms": ms,
                    "met": None if ms is None else ms <= budget})
    return out


def config_label(w: int, h: int, n: int) -> str:
    return f"{w}×{h}, {n} light{'s' * (n > 1)}"


def value(row: dict | None, key: str, per_pass: bool = False) -> str:
    """A table cell: the row's figure (or its pass's), 'error', or '—' where none was made."""
    if not row:
        return "—"
    if "error" in row:
        return "error"
    figures = row["grouped"] if per_pass else row
    return f"{figures[key]:.3f}" if key in figures else "—"


def markdown(info: dict) -> str:
    res = info["results"]
    configs = list(dict.fromkeys((r["width"], r["height"], r["lights"]) for r in res))
    labels = list(dict.fromkeys(r["variant"] for r in res))
    cell = {(r["variant"], r["width"], r["height"], r["lights"]): r for r in res}
    lines = [f"# {DOC_TITLE}", "",
             f"- adapter: {info['adapter']}; driver: {info['driver']}; limits: {info['limits']}",
             f"- machine: {info['machine']}",
             f"- date: {info['date']}; command: `{info['command']}`",
             f"- scene: Cornell box; 4 lights = its spot, two more spots under the ceiling and a "
             f"point light ({info['views'].get('4', '?')} light views); default "
             "RenderSettings"
             + (" cut for --quick (RSM 128², shadow maps 256², one shadow ray, ISM 64 VPLs × 256 "
                "points in 16² tiles, VSGL count 16 with 16² visibility tiles)"
                if info["quick"] else "") + ".",
             f"- times: {info['timing_source']}, median of {info['frames']} frames after "
             f"{info['warmup']} warm-up; a pass's time runs from the previous pass's end to its "
             "own (vsgl_wgpu/core/graph.py); passes repeated per light view are summed",
             f"- status: {info['status']}", ""]
    if info["is_cpu"]:
        lines += ["On lavapipe these are CPU milliseconds on this machine's cores: read ratios, "
                  "not GPU times.", ""]
    chk = info["check"]
    src = chk["source"]
    if src.get("kind") == "lavapipe":
        against = f"lavapipe on the same machine ({src['adapter']})"
    elif src.get("kind") == "committed":
        against = (f"the images committed in docs/gpu_bench/ ({src['adapter']}, {src['date']}, "
                   f"sources {src['sources']}; these sources: {src['current_sources']})")
    else:
        against = src.get("kind", "?")
    lines += ["## Image check", "",
              f"{CHECK_SIZE[0]}×{CHECK_SIZE[1]}, against {against}. PASS: relMSE ≤ "
              f"{TOL_RELMSE:g} and mean within {TOL_MEAN * 100:g} % for the total and the "
              "indirect image (silhouette pixels masked).", "",
              "| case | relMSE total | relMSE indirect | mean total | mean indirect | result |",
              "|---|---|---|---|---|---|"]
    for key, r in chk["results"].items():
        if "relmse_total" in r:
            lines.append(markdown_row([key, f"{r['relmse_total']:.2e}",
                                       f"{r['relmse_indirect']:.2e}", f"{r['mean_total']:.4f}",
                                       f"{r['mean_indirect']:.4f}",
                                       "PASS" if r["pass"] else "**FAIL**"]))
        else:
            lines.append(markdown_row([key, "", "", "", "", f"**FAIL** ({r['why']})"]))
    lines += ["", "## Goal check", "",
              f"GPU frame at {GOAL_SIZE[0]}×{GOAL_SIZE[1]} with one light; the goals are stated "
              "for an H100-class GPU" + (", which this adapter is not" if info["is_cpu"] else "")
              + ".", "", "| method | goal | measured | |", "|---|---|---|---|"]
    for g in info["goals"]:
        ms = "not measured" if g["gpu_ms"] is None else f"{g['gpu_ms']:.3f} ms"
        verdict = "" if g["met"] is None else "met" if g["met"] else "**not met**"
        lines.append(markdown_row([g["method"], f"≤ {g['budget_ms']:g} ms", ms, verdict]))
    head = "| ms | " + " | ".join(config_label(*c) for c in configs) + " |"
    rule = "|---|" + "---|" * len(configs)
    for title, key in (("GPU frame (timestamps)", "gpu_ms"), ("Host frame (submit to results)",
                       "host_ms"), ("Python per frame (uniforms + encoding)", "python_ms")):
        lines += ["", f"## {title}", "", head, rule]
        for lb in labels:
            lines.append(markdown_row([lb] + [value(cell.get((lb, *c)), key) for c in configs]))
    errors = [r for r in res if "error" in r]
    if errors:
        lines += ["", "## Errors", ""] + [
            f"- {config_label(r['width'], r['height'], r['lights'])}, {r['variant']}: "
            f"{r['error']}" for r in errors]
    lines += ["", "## Per pass (ms, summed over light views)"]
    for lb in labels:
        rows = [cell.get((lb, *c)) for c in configs]
        # the passes in frame order, from the configuration with the most of them
        by_size = sorted((r.get("grouped", {}) for r in rows if r), key=len, reverse=True)
        names = list(dict.fromkeys(n for g in by_size for n in g))
        lines += ["", f"### {lb}", "", head, rule]
        for n in names:
            lines.append(markdown_row([n] + [value(r, n, per_pass=True) for r in rows]))
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=50, help="timed frames per configuration")
    ap.add_argument("--warmup", type=int, default=10, help="frames before timing")
    ap.add_argument("--time-limit", type=float, default=450,
                    help="seconds: stop the timings cleanly, writing what they have, before this")
    ap.add_argument("--quick", action="store_true",
                    help=f"sizes {QUICK_SIZES}, 1 warm-up and 2 timed frames, cut ISM settings, "
                    "the check on one light (a lavapipe smoke run)")
    ap.add_argument("--force", action="store_true", help="run the full sizes on a CPU adapter")
    ap.add_argument("--write-reference", action="store_true",
                    help="render the check's images on lavapipe into --reference-dir and stop")
    ap.add_argument("--reference-dir", type=Path, default=ROOT / "docs" / "gpu_bench")
    ap.add_argument("--out", type=Path, default=ROOT / "docs",
                    help="folder for gpu_bench.md and gpu_bench.json")
    a = ap.parse_args(argv)
    log = Log()
    deadline = log.t0 + a.time_limit
    gpu = get_gpu()
    log(f"adapter: {gpu.description}; timestamps: {gpu.has_timestamps}")
    if gpu.is_cpu and not (a.quick or a.force or a.write_reference):
        print(f"bench_gpu: the adapter is a CPU ({gpu.description}); at 1920×1080 and 3840×2160 "
              "lavapipe takes seconds to minutes per frame, far beyond the time limit. Use "
              "--quick for a smoke run, --write-reference for the check's images, or --force.",
              file=sys.stderr)
        return 2
    frames, warmup = (2, 1) if a.quick else (a.frames, a.warmup)
    vs = variants(quick_settings() if a.quick else RenderSettings())
    check_vs = variants()  # the check always at the defaults, the references' settings
    with tempfile.TemporaryDirectory(prefix="bench_gpu-") as tmp:
        scenes = {n: load_doc(scene_doc(n), Path(tmp), f"cornell{n}") for n in LIGHTS}
        cases = [Case(v, n) for n in ((1,) if a.quick else LIGHTS) for v in check_vs]
        if a.write_reference:
            cases = [Case(v, n) for n in LIGHTS for v in check_vs]
            write_reference(gpu, cases, scenes, a.reference_dir, log)
            return 0
        check = image_check(gpu, cases, scenes, a.reference_dir, log)
        command = " ".join([".venv/bin/python tools/bench_gpu.py", *(argv or sys.argv[1:])])
        info = {"adapter": gpu.description, "driver": gpu.adapter.info.get("description", ""),
                "vendor": gpu.adapter.info.get("vendor", ""), "limits": gpu.limits_name,
                "is_cpu": gpu.is_cpu, "machine": machine_line(gpu),
                "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
                "command": command, "quick": a.quick, "frames": frames, "warmup": warmup,
                "timing_source": "GPU timestamps" if gpu.has_timestamps else
                "host clock (no timestamp-query)", "tolerance": {"relmse": TOL_RELMSE,
                                                                 "mean": TOL_MEAN},
                "check": check, "results": [], "goals": [], "status": "running",
                "views": {}}
        a.out.mkdir(parents=True, exist_ok=True)

        def save(results, status=None):
            info["results"], info["goals"] = results, goal_check(gpu, results)
            info["views"] = {str(r["lights"]): r["views"] for r in results if "views" in r}
            info["status"] = status or f"running: {len(results)} configurations so far"
            (a.out / "gpu_bench.json").write_text(json.dumps(info, indent=1) + "\n")
            (a.out / "gpu_bench.md").write_text(markdown(info))

        sizes = QUICK_SIZES if a.quick else SIZES
        results, stopped = run_timings(gpu, vs, sizes, scenes, frames, warmup, deadline, log, save)
        total = len(sizes) * len(LIGHTS) * len(vs)
        save(results, f"stopped by the time guard ({a.time_limit:g} s) after {len(results)} of "
             f"{total} configurations" if stopped else
             f"complete: {total} configurations in {log.elapsed():.0f} s")
    passed = all(r["pass"] for r in check["results"].values())
    for g in info["goals"]:
        met = "not measured" if g["met"] is None else "met" if g["met"] else "not met"
        log(f"goal {g['method']} ≤ {g['budget_ms']:g} ms at 1080p: {met}")
    log(f"image check: {'PASS' if passed else 'FAIL'}; wrote {a.out / 'gpu_bench.md'} and .json")
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
