"""Model no more than a scene needs: pick the cheapest measured method + setting for a budget.

`tools/sweep.py` measures, per scene and adapter, every method × setting: GPU time per frame
and error against the one-bounce reference (docs/sweep/<scene>.json). Here

- `--budget-ms T`: the most accurate configuration whose measured time is ≤ T;
- `--target-error E`: the cheapest configuration whose measured error is ≤ E;
- both: the cheapest configuration meeting both;

where time is scaled from the measured image size to the requested one by the pixel count
(the indirect passes are per pixel; the RSM part does not scale, so this over-estimates a
larger image's time slightly and under-estimates a smaller one's) and error is the noise-
corrected relMSE of the chosen `metric` (indirect image by default), silhouettes masked.
Measurements count only for the same scene content (hash of the JSON and its triangles) and the
same adapter description. Without one, `choose` says so in one line and keeps the settings
given (the fallback).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

from ..core.data import shipped_path
from ..core.settings import finite_float

SWEEP_DIR = shipped_path("sweep", "")  # the measurements the package ships
METRICS = ("indirect", "total")  # which image's relMSE the error refers to


def scene_hash(scene, path: Path | str | None = None) -> str:
    """Content hash of a loaded scene (its JSON text when given, and its triangles/materials)."""
    h = hashlib.sha1()
    if path is not None:
        h.update(Path(path).read_bytes())
    h.update(scene.triangles.tobytes())
    h.update(scene.material_ids.tobytes())
    return h.hexdigest()[:16]


def method_settings_field(method: str) -> str | None:
    """The RenderSettings field holding `method`'s settings dataclass (named after the method
    in the registry), or None for a method without one (direct)."""
    from ..methods.registry import REGISTRY

    return method if REGISTRY[method].settings is not None else None


def render_settings(method: str, config: dict, base=None):
    """RenderSettings for a sweep configuration {"rsm_size": R, <method setting>: value, ...};
    unknown keys are dropped (a setting removed since the measurement)."""
    from ..frame.renderer import RenderSettings

    base = base if base is not None else RenderSettings()
    top = {f.name for f in dataclasses.fields(RenderSettings)}
    kw = {k: v for k, v in config.items() if k in top and k != method}
    name = method_settings_field(method)
    if name is not None:
        cls = type(getattr(base, name))
        own = {f.name for f in dataclasses.fields(cls)}
        sub = {k: v for k, v in config.items() if k in own and k not in top}
        kw[name] = dataclasses.replace(getattr(base, name), **sub)
    return dataclasses.replace(base, **kw)


@dataclass
class Choice:
    method: str
    config: dict
    settings: object | None  # RenderSettings, None on fallback
    message: str  # what was chosen and why (or why nothing was)
    measured: bool  # False: fallback, no measurement applied


def load_measurements(sweep_dir: Path = SWEEP_DIR) -> list[dict]:
    out = []
    for p in sorted(Path(sweep_dir).glob("*.json")):
        try:
            doc = json.loads(p.read_text())
        except (OSError, json.JSONDecodeError):
            continue
        if isinstance(doc, dict) and "rows" in doc and "scene_hash" in doc:
            doc["_file"] = str(p)
            out.append(doc)
    return out


def _error(row: dict, metric: str) -> float:
    e = row.get(metric, {})
    v = e.get("relmse_corrected", e.get("relmse"))
    return math.inf if v is None else float(v)


def choose(scene, scene_path, adapter: str, width: int, height: int, *, budget_ms=None,
           target_error=None, metric: str = "indirect", methods=None, base=None,
           sweep_dir: Path = SWEEP_DIR, fallback_method: str = "direct") -> Choice:
    """The cheapest measured configuration meeting the budget and/or target (see the module)."""
    if budget_ms is None and target_error is None:
        raise ValueError("choose: give budget_ms and/or target_error")
    if metric not in METRICS:
        raise ValueError(f"metric must be one of {METRICS}")
    from ..methods.registry import METHODS

    methods = tuple(methods or METHODS)
    stem = Path(scene_path).stem
    h = scene_hash(scene, scene_path)
    docs = [d for d in load_measurements(sweep_dir) if d.get("scene_hash") == h]
    docs_here = [d for d in docs if d.get("adapter") == adapter]

    def fallback(why: str) -> Choice:
        return Choice(fallback_method, {}, None, f"budget: {why}; falling back to --method "
                      f"{fallback_method} with the given settings", False)

    if not docs:
        return fallback(f"no sweep measurement of scene {stem!r} (this content) in {sweep_dir}")
    if not docs_here:
        seen = ", ".join(sorted({d.get('adapter', '?') for d in docs}))
        return fallback(f"scene {stem!r} measured only on {seen}, not on {adapter}")
    doc = max(docs_here, key=lambda d: d.get("date", ""))
    w0, h0 = doc["size"]
    scale = (width * height) / (w0 * h0)
    rows = [r for r in doc["rows"] if r["method"] in methods]
    cand = []
    for r in rows:
        t = r["gpu_ms"] * scale
        e = _error(r, metric)
        if budget_ms is not None and t > budget_ms:
            continue
        if target_error is not None and not e <= target_error:
            continue
        cand.append((t, e, r))
    what = " and ".join(x for x in (
        f"≤ {budget_ms:g} ms" if budget_ms is not None else "",
        f"{metric} relMSE ≤ {target_error:g}" if target_error is not None else "") if x)
    src = f"{Path(doc['_file']).name} ({doc.get('date', '?')}, {w0}x{h0}, time ×{scale:.3g} for {width}x{height})"
    if not cand:
        best_t = min(rows, key=lambda r: r["gpu_ms"])
        best_e = min(rows, key=lambda r: _error(r, metric))
        return fallback(
            f"nothing measured meets {what} in {src}: fastest {best_t['label']} "
            f"{best_t['gpu_ms'] * scale:.3g} ms, most accurate {best_e['label']} "
            f"relMSE {_error(best_e, metric):.3g}")
    if target_error is not None:  # cheapest that meets the target (and the budget)
        t, e, r = min(cand, key=lambda c: (c[0], c[1]))
        why = f"the cheapest of {len(cand)} measured configurations with {what}"
    else:  # most accurate within the budget
        t, e, r = min(cand, key=lambda c: (c[1], c[0]))
        why = f"the most accurate of {len(cand)} measured configurations with {what}"
    settings = render_settings(r["method"], r["config"], base)
    msg = (f"budget: chose {r['label']} ({t:.3g} ms, {metric} relMSE {e:.3g}): {why}; "
           f"from {src}")
    return Choice(r["method"], dict(r["config"]), settings, msg, True)


# ----------------------------------------------------------------------------- command line


def add_budget_arguments(parser) -> None:
    """`render --budget-ms T` / `--budget-error E` (the reference owns `--target-error`)."""
    g = parser.add_argument_group(
        "budget: choose the method and setting from the measured fronts (docs/sweep/*.json, "
        "tools/sweep.py) for this scene and adapter; overrides --method and its settings")
    g.add_argument("--budget-ms", type=finite_float, default=None, metavar="T",
                   help="the most accurate measured configuration within T ms per frame")
    g.add_argument("--budget-error", type=finite_float, default=None, metavar="E",
                   help="the cheapest measured configuration with noise-corrected relMSE ≤ E "
                   "(with --budget-ms: the cheapest meeting both)")
    g.add_argument("--budget-metric", choices=METRICS, default="indirect",
                   help="the image whose relMSE --budget-error and the choice refer to (default indirect)")


def apply_cli(args, scene, gpu, width: int, height: int, settings):
    """(method, settings) for the render command; prints what was chosen and why."""
    if args.budget_ms is None and args.budget_error is None:
        return args.method, settings
    import os

    c = choose(scene, args.scene, gpu.description, width, height, budget_ms=args.budget_ms,
               target_error=args.budget_error, metric=args.budget_metric, base=settings,
               fallback_method=args.method,
               sweep_dir=Path(os.environ.get("VSGL_SWEEP_DIR", SWEEP_DIR)))
    print(c.message)
    return (c.method, c.settings) if c.measured else (args.method, settings)
