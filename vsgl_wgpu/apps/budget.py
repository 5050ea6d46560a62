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
same adapter description. Without one (a scene of the user's, another adapter), the candidate
configurations (CALIBRATION) are timed on the scene itself at the requested size and their
errors predicted by what the scene family teaches (budget_model.py: a fit of each
configuration's error to cheap features of the scene, view and lights, checked on held-out
instances; docs/budget_model.md): `--budget-no-calibrate` chooses from those predictions; the
default also measures the errors against a short reference at a small size (`calibrate`) and
chooses from the measurements, reporting both. So an unseen scene gets indirect light chosen
for it rather than none. Where no configuration meets the target error, the most accurate
within the budget is chosen and the message says that none meets it; only where none fits the
budget (or no device is given) are the given settings kept, and the message says so.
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


def _pick(rows, scale, budget_ms, target_error, metric, how="measured"):
    """(time, error, row, why) of the cheapest row meeting the target (and the budget), or the
    most accurate within the budget — also when none within it meets the target, and `why`
    says so; (None, message) when no row is within the budget. `how`: what the errors are."""
    within = [(r["gpu_ms"] * scale, _error(r, metric), r) for r in rows
              if budget_ms is None or r["gpu_ms"] * scale <= budget_ms]
    budget = f"≤ {budget_ms:g} ms" if budget_ms is not None else ""
    target = f"{metric} relMSE ≤ {target_error:g}" if target_error is not None else ""
    what = " and ".join(x for x in (budget, target) if x)
    if not within:
        best_t = min(rows, key=lambda r: r["gpu_ms"])
        best_e = min(rows, key=lambda r: _error(r, metric))
        return None, (f"nothing {how} meets {what}: fastest {best_t['label']} "
                      f"{best_t['gpu_ms'] * scale:.3g} ms, most accurate {best_e['label']} "
                      f"relMSE {_error(best_e, metric):.3g}")
    if target_error is not None:  # cheapest that meets the target (and the budget)
        cand = [c for c in within if c[1] <= target_error]
        if cand:
            t, e, r = min(cand, key=lambda c: (c[0], c[1]))
            return (t, e, r, f"the cheapest of {len(cand)} {how} configurations with {what}"), None
    t, e, r = min(within, key=lambda c: (c[1], c[0]))  # most accurate within the budget
    if target_error is not None:
        return (t, e, r, f"NO {how} configuration meets {target}; the most accurate of "
                f"{len(within)}" + (f" within {budget}" if budget else "")), None
    return (t, e, r, f"the most accurate of {len(within)} {how} configurations with {what}"), None


def choose(scene, scene_path, adapter: str, width: int, height: int, *, budget_ms=None,
           target_error=None, metric: str = "indirect", methods=None, base=None,
           sweep_dir: Path = SWEEP_DIR, fallback_method: str = "direct",
           calibrate_on=None, gpu=None, model=None) -> Choice:
    """The cheapest measured configuration meeting the budget and/or target (see the module).
    Without a sweep measurement of this scene on this adapter, the candidates (CALIBRATION)
    are timed on the scene itself at the requested size on `gpu` (or `calibrate_on`) and their
    errors predicted by the scene family's model (`model`, default the shipped one:
    budget_model.py) from the scene's features; with `calibrate_on` (a Gpu) their errors are
    also measured against a short reference (`calibrate`) and the choice rests on those, the
    message giving both. With neither, the given settings are kept and the message says so."""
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

    how = "measured"
    if not docs_here:
        why = (f"no sweep measurement of scene {stem!r} (this content) in {sweep_dir}" if not docs
               else f"scene {stem!r} measured only on "
               f"{', '.join(sorted({d.get('adapter', '?') for d in docs}))}, not on {adapter}")
        device = calibrate_on or gpu
        if model is None and device is not None:
            from .budget_model import load_model

            model = load_model()
        if device is None or (calibrate_on is None and model is None):
            return fallback(why + ("" if device is None else "; no error model shipped"))
        doc = calibrate(device, scene, width, height, methods=methods, model=model,
                        reference=calibrate_on is not None)
        if not doc["rows"]:
            return fallback(f"{why}; the error model knows none of the methods {', '.join(methods)}")
        if calibrate_on is None:
            how = "predicted"
            doc["_file"] = (f"errors predicted by the scene-family model ({model.accuracy()}) "
                            f"from the scene's features, times measured on it ({why})")
        else:
            doc["_file"] = f"a calibration on the scene ({why})"
    else:
        doc = max(docs_here, key=lambda d: d.get("date", ""))
    w0, h0 = doc["size"]
    scale = (width * height) / (w0 * h0)
    rows = [r for r in doc["rows"] if r["method"] in methods]
    src = (doc["_file"] if doc.get("calibrated") else
           f"{Path(doc['_file']).name} ({doc.get('date', '?')}, {w0}x{h0}, time ×{scale:.3g} "
           f"for {width}x{height})")
    picked, failure = _pick(rows, scale, budget_ms, target_error, metric, how)
    if picked is None:
        return fallback(f"{failure} in {src}")
    t, e, r, why = picked
    settings = render_settings(r["method"], r["config"], base)
    err = f"{metric} relMSE {e:.3g}" + ("" if how == "measured" and not doc.get("calibrated")
                                        else f" {how}")
    if how == "measured" and "predicted" in r:
        err += f", {r['predicted'][metric]:.3g} predicted"
    msg = f"budget: chose {r['label']} ({t:.3g} ms, {err}): {why}; from {src}"
    return Choice(r["method"], dict(r["config"]), settings, msg, True)


# (method, config) tried by a calibration: the shipped sweeps' fronts span these
CALIBRATION = (("rsm", {}), ("vsgl", {"count": 16}), ("vsgl", {"count": 64}), ("vsgl", {}),
               ("vsgl", {"count": 1024}), ("vsgl", {"visibility": "ism"}), ("ism", {}))


def time_configuration(gpu, scene, width: int, height: int, method: str, config: dict,
                       frames: int = 3) -> float:
    """Frame time (ms) of one configuration at width×height: median of `frames` after one
    warm-up; GPU timestamps where the adapter has them, else the host's time."""
    from ..frame.renderer import Renderer

    r = Renderer(gpu, scene, width, height, method, render_settings(method, config))
    r.frame()
    return _median_ms(r, frames)


def _median_ms(renderer, frames: int) -> float:
    import numpy as np

    runs = [renderer.frame() for _ in range(frames)]
    return float(np.median([f.gpu_ms if f.gpu_ms is not None else f.host_ms for f in runs]))


def configuration_error(gpu, scene, ref, method: str, config: dict, frames: int = 0) -> dict:
    """{"indirect": {...}, "total": {...}}: relMSE of one configuration against a reference
    (truth/reference.py ReferenceResult, WITH y→x visibility) at the reference's size,
    silhouettes masked, and the same less the part the reference's own noise explains; with
    `frames`, also "gpu_ms" as `time_configuration` at that size (the same renderer)."""
    from ..frame.renderer import Renderer
    from ..truth.metrics import noise_relmse, relmse, silhouette_mask

    h, w = ref.indirect.shape[:2]
    small = Renderer(gpu, scene, w, h, method, render_settings(method, config))
    small.frame()
    img = small.images()
    mask = silhouette_mask(small.graph.read_texture(small.gbuffer.position),
                           small.graph.read_texture(small.gbuffer.normal))
    out = {}
    if frames:
        out["gpu_ms"] = _median_ms(small, frames)
    for name in METRICS:
        e = relmse(getattr(img, name), getattr(ref, name), mask)
        out[name] = {"relmse": e, "relmse_corrected": max(
            e - noise_relmse(ref.variance[name], getattr(ref, name), mask), 0.0)}
    return out


def calibrate(gpu, scene, width: int, height: int, *, methods=None, error_height: int = 36,
              spp: int = 16, frames: int = 3, reference: bool = True, model=None,
              progress=print) -> dict:
    """Measure CALIBRATION on the scene itself, as a sweep would: each configuration's frame
    time at width×height (`time_configuration`) and, with `reference`, its error at a small
    size (error_height rows, same aspect) against a short reference WITH y→x visibility (`spp`
    samples; its noise subtracted): the error of the small image stands for the large one's.
    With `model` (budget_model.BudgetModel), each row also gets the error the model predicts
    from the scene's features at that small size (cheap: two frames, no reference); without a
    reference that prediction is the row's error. A doc like a sweep's, marked calibrated."""
    import time

    from ..truth.reference import ReferenceRenderer, ReferenceSettings

    t0 = time.perf_counter()
    eh = min(error_height, height)
    ew = max(1, round(width * eh / height))
    cand = [(m, c) for m, c in CALIBRATION if methods is None or m in methods]
    if model is not None and not reference:  # nothing else would give their errors
        cand = [(m, c) for m, c in cand if model.knows(config_label(m, c))]
    plan = [f"a reference at {ew}x{eh}, {spp} spp"] if reference else []
    if model is not None:
        plan.append(f"the scene's features at {ew}x{eh}")
    plan.append(f"each at {width}x{height} ({frames} frames)" + (f" and {ew}x{eh}" if reference else ""))
    progress(f"budget: {'calibrating' if reference else 'timing'} {len(cand)} configurations "
             f"on the scene: {', then '.join(plan)}")
    predicted = {}
    if model is not None:
        from .budget_model import scene_features

        predicted = model.predict(scene_features(gpu, scene, ew, eh))
    ref = (ReferenceRenderer(gpu, scene, ew, eh, ReferenceSettings(spp=spp, seed=1)).render()
           if reference else None)
    rows = []
    for i, (m, c) in enumerate(cand):
        label = config_label(m, c)
        row = {"method": m, "config": c, "label": label,
               "gpu_ms": time_configuration(gpu, scene, width, height, m, c, frames)}
        if label in predicted:
            row["predicted"] = predicted[label]
        if ref is not None:
            row.update(configuration_error(gpu, scene, ref, m, c))
        elif label in predicted:
            row.update({k: {"relmse_corrected": v} for k, v in predicted[label].items()})
        rows.append(row)
        err = "".join(f", {k} indirect relMSE {v:.3g}" for k, v in (
            ("predicted", row.get("predicted", {}).get("indirect")),
            ("measured", row["indirect"]["relmse_corrected"] if ref is not None else None))
            if v is not None)
        progress(f"budget: {'calibration' if reference else 'timing'} {i + 1}/{len(cand)}: "
                 f"{label} {row['gpu_ms']:.3g} ms{err}")
    return {"rows": rows, "size": [width, height], "calibrated": True,
            "reference": reference, "seconds": time.perf_counter() - t0}


def config_label(method: str, config: dict) -> str:
    return " ".join([method] + [f"{k}={v}" for k, v in config.items()]) if config else f"{method} defaults"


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
    g.add_argument("--budget-no-calibrate", action="store_true",
                   help="on a scene without sweep measurements, choose from the errors the scene "
                   "family's model predicts (and frame times measured on the scene) instead of "
                   "also measuring the errors against a short reference")


def apply_cli(args, scene, gpu, width: int, height: int, settings):
    """(method, settings) for the render command; prints what was chosen and why."""
    if args.budget_ms is None and args.budget_error is None:
        return args.method, settings
    import os

    c = choose(scene, args.scene, gpu.description, width, height, budget_ms=args.budget_ms,
               target_error=args.budget_error, metric=args.budget_metric, base=settings,
               fallback_method=args.method,
               sweep_dir=Path(os.environ.get("VSGL_SWEEP_DIR", SWEEP_DIR)),
               gpu=gpu, calibrate_on=None if args.budget_no_calibrate else gpu)
    print(c.message)
    return (c.method, c.settings) if c.measured else (args.method, settings)
