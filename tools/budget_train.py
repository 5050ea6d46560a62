#!/usr/bin/env python3
"""Teach the budget chooser what the scene family knows: per instance of tools/scene_family.py,
the scene's features (apps/budget_model.py scene_features) and every configuration of
budget.CALIBRATION's error against the one-bounce reference WITH y→x visibility (noise-
corrected relMSE, silhouettes masked: budget.configuration_error); then a fit of each
configuration's log(relMSE) to the features on the training instances, checked on the held-out
ones (every seed ≡ 3 mod 4: a quarter, fixed). Writes vsgl_wgpu/data/budget_model.json (the
model, its held-out accuracy and every instance's numbers) and docs/budget_model.md.

    .venv/bin/python tools/budget_train.py --instances 40 --time-limit 1800
    .venv/bin/python tools/budget_train.py --refit      # refit the instances already measured
    .venv/bin/python tools/budget_train.py --resume --first-seed 40 --instances 10   # add some

The shipped model's run grew by about 0.5 GB per instance and was killed at 21 GB, hence its
--resume chunks: every dropped renderer kept its resources in wgpu-native (fixed in
core/graph.py; tests/test_frame_loop.py test_renderers_release_their_gpu_memory).

Held-out checks: the median |log(predicted / measured)| per configuration and over all; and for
each target relMSE in TARGETS, on each held-out instance, the configuration the model picks (the
cheapest, by its frame time at the training size, predicted to meet the target; the most
accurate predicted where none is) — how often its measured error meets the target, against the
cheapest that truly does, where one does.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from vsgl_wgpu.apps import budget
from vsgl_wgpu.apps.budget_model import ERROR_FLOOR, MODEL_PATH, BudgetModel, SceneFeatures

# indirect relMSE targets of the regret check: the range the family's errors span at 48×36
TARGETS = (1e-3, 3e-3, 1e-2, 3e-2, 0.1)


def held_out_seed(seed: int) -> bool:
    return seed % 4 == 3


def measure(gpu, seed: int, width: int, height: int, spp: int) -> dict:
    """One instance: features, then each configuration's time (at the training size) and error."""
    import dataclasses

    import scene_family

    from vsgl_wgpu.apps.budget_model import scene_features
    from vsgl_wgpu.scene.loader import load_scene
    from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

    t0 = time.perf_counter()
    inst = scene_family.instance(seed)
    with tempfile.TemporaryDirectory() as tmp:
        scene = load_scene(inst.write(Path(tmp) / f"family{seed}.json"))
    x = scene_features(gpu, scene, width, height)
    ref = ReferenceRenderer(gpu, scene, width, height, ReferenceSettings(spp=spp, seed=1)).render()
    rows = {}
    for m, c in budget.CALIBRATION:
        e = budget.configuration_error(gpu, scene, ref, m, c, frames=1)
        rows[budget.config_label(m, c)] = {"gpu_ms": e.pop("gpu_ms"),
                                     **{k: v["relmse_corrected"] for k, v in e.items()}}
    return {"seed": seed, "features": dataclasses.asdict(x), "configs": rows,
            "comment": inst.scene["_comment"], "seconds": time.perf_counter() - t0}


def _arrays(instances: list[dict]):
    x = np.array([[r["features"][n] for n in SceneFeatures.names()] for r in instances])
    labels = list(instances[0]["configs"])
    err = {lab: {m: np.array([r["configs"][lab][m] for r in instances]) for m in budget.METRICS}
           for lab in labels}
    return x, labels, err


def evaluate(model: BudgetModel, test: list[dict]) -> dict:
    """Held-out accuracy and choice regret (see the module)."""
    floor = ERROR_FLOOR
    log_ratios, per_config = [], {}
    choices = {t: {"cases": 0, "met": 0, "feasible": 0, "met_feasible": 0, "time_ratio": []}
               for t in TARGETS}
    for r in test:
        p = model.predict(SceneFeatures(**r["features"]))
        for lab, c in r["configs"].items():
            lr = math.log(max(p[lab]["indirect"], floor) / max(c["indirect"], floor))
            log_ratios.append(lr)
            per_config.setdefault(lab, []).append(lr)
        for t in TARGETS:
            ok = [lab for lab in r["configs"] if p[lab]["indirect"] <= t]
            pick = (min(ok, key=lambda lab: r["configs"][lab]["gpu_ms"]) if ok
                    else min(r["configs"], key=lambda lab: p[lab]["indirect"]))
            truly = [lab for lab in r["configs"] if r["configs"][lab]["indirect"] <= t]
            s = choices[t]
            s["cases"] += 1
            met = r["configs"][pick]["indirect"] <= t
            s["met"] += met
            if truly:
                best = min(truly, key=lambda lab: r["configs"][lab]["gpu_ms"])
                s["feasible"] += 1
                s["met_feasible"] += met
                s["time_ratio"].append(r["configs"][pick]["gpu_ms"] / r["configs"][best]["gpu_ms"])
    for s in choices.values():
        s["time_ratio"] = float(np.median(s["time_ratio"])) if s["time_ratio"] else None
    return {"instances": len(test), "seeds": [r["seed"] for r in test],
            "median_abs_log_ratio": float(np.median(np.abs(log_ratios))),
            "p90_abs_log_ratio": float(np.percentile(np.abs(log_ratios), 90)),
            "per_config": {k: float(np.median(np.abs(v))) for k, v in per_config.items()},
            "choices": {str(t): s for t, s in choices.items()}}


def constant_baseline(train: list[dict], test: list[dict]) -> float:
    """Median |log ratio| of predicting every configuration's training median: what the
    features must beat to be worth computing."""
    _, labels, err = _arrays(train)
    med = {lab: float(np.median(np.log(np.maximum(err[lab]["indirect"], ERROR_FLOOR)))) for lab in labels}
    return float(np.median([abs(med[lab] - math.log(max(r["configs"][lab]["indirect"], ERROR_FLOOR)))
                            for r in test for lab in labels]))


def write_docs(doc: dict, out: Path) -> None:
    h = doc["model"]["held_out"]
    seeds = [r["seed"] for r in doc["instances"]]
    missing = sorted(set(range(min(seeds), max(seeds) + 1)) - set(seeds))
    L = ["# The budget chooser's error model", "",
         f"Measured by `{doc['command']}` ({doc['machine']}, {doc['seconds']:.0f} s)"
         + (f", fitted by `{doc['fit_command']}`. " if "fit_command" in doc else ". ") +
         f"{len(doc['instances'])} instances of `tools/scene_family.py` at {doc['size'][0]}×{doc['size'][1]}, "
         f"reference {doc['spp']} spp with y→x visibility; {len(doc['train_seeds'])} to fit, "
         f"{h['instances']} held out (seeds ≡ 3 mod 4: {', '.join(map(str, h['seeds']))}).", "",
         *([f"Seeds not measured in {min(seeds)}–{max(seeds)}: {', '.join(map(str, missing))}"
            + (f" ({doc['notes']})" if doc.get("notes") else "") + ".", ""] if missing else []),
         "What it predicts: for each configuration of `budget.CALIBRATION`, the noise-corrected "
         "relMSE (indirect and total image, silhouettes masked) on a scene it has never seen, "
         "from `SceneFeatures` (vsgl_wgpu/apps/budget_model.py: one RSM and one ISM frame at the "
         "error size, no reference): log(relMSE) linear in the standardised features, ridge "
         f"λ = {doc['ridge']:g}" + (" (chosen by leave-one-out on the training instances)" if "leave_one_out" in doc else "") + ". The budget chooser uses it on scenes without sweep measurements "
         "(apps/budget.py `choose`): `--budget-no-calibrate` chooses from the predicted errors, "
         "the default also measures them against a short reference and reports both.", "",
         "## Held-out accuracy (indirect relMSE)", "",
         f"Errors below {ERROR_FLOOR:g} (noise-corrected ones reach 0) count as {ERROR_FLOOR:g} in the "
         "fit and here: below it the reference's own noise decides, and no target that small is useful.", "",
         f"Median |log(predicted / measured)| over every held-out instance and configuration: "
         f"**{h['median_abs_log_ratio']:.2f}** (a factor ×{math.exp(h['median_abs_log_ratio']):.2f}); "
         f"90th percentile {h['p90_abs_log_ratio']:.2f} (×{math.exp(h['p90_abs_log_ratio']):.2f}). "
         f"Predicting each configuration's training median instead (no features): "
         f"{h['constant_baseline']:.2f} (×{math.exp(h['constant_baseline']):.2f}).", "",
         "| configuration | median abs log ratio | factor |", "|---|---|---|"]
    for k, v in h["per_config"].items():
        L.append(f"| {k} | {v:.2f} | ×{math.exp(v):.2f} |")
    L += ["", "## Choice regret on held-out instances", "",
          "Per target: the model's pick (the cheapest by frame time at the training size that it "
          "predicts meets the target; the most accurate predicted where none is); how often its "
          "measured error meets the target — over all held-out instances, and over those where "
          "some configuration does — and the median time of the pick over the cheapest that truly "
          "meets it (> 1: the model paid more than needed; < 1: it picked something cheaper, "
          "which then misses).", "",
          "| target | meets (all) | meets (where possible) | time / oracle's |", "|---|---|---|---|"]
    for t, s in h["choices"].items():
        tr = "—" if s["time_ratio"] is None else f"{s['time_ratio']:.2f}"
        L.append(f"| {t} | {s['met']}/{s['cases']} | {s['met_feasible']}/{s['feasible']} | {tr} |")
    L += ["", "## Instances", "", "| seed | set | " + " | ".join(SceneFeatures.names()) + " | "
          + " | ".join(doc["instances"][0]["configs"]) + " |",
          "|---|---|" + "---|" * (len(SceneFeatures.names()) + len(doc["instances"][0]["configs"]))]
    for r in doc["instances"]:
        L.append(f"| {r['seed']} | {'held out' if held_out_seed(r['seed']) else 'fit'} | "
                 + " | ".join(f"{r['features'][n]:.3g}" for n in SceneFeatures.names()) + " | "
                 + " | ".join(f"{c['indirect']:.3g}" for c in r["configs"].values()) + " |")
    out.write_text("\n".join(L) + "\n")


RIDGES = (0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0)  # the candidates of the leave-one-out choice


def leave_one_out(train: list[dict], ridge: float) -> float:
    """Median |log ratio| of each training instance predicted by a fit to the others."""
    out = []
    for i in range(len(train)):
        rest = train[:i] + train[i + 1:]
        x, _, err = _arrays(rest)
        m = BudgetModel.fit(x, err, ridge)
        p = m.predict(SceneFeatures(**train[i]["features"]))
        out += [abs(math.log(max(p[lab]["indirect"], ERROR_FLOOR) / max(c["indirect"], ERROR_FLOOR)))
                for lab, c in train[i]["configs"].items()]
    return float(np.median(out))


def fit(doc: dict, ridge: float | None) -> dict:
    """The model on the training instances, `ridge` chosen by leave-one-out on them where not
    given (the held-out instances play no part in it), checked on the held-out ones."""
    train = [r for r in doc["instances"] if not held_out_seed(r["seed"])]
    test = [r for r in doc["instances"] if held_out_seed(r["seed"])]
    if len(train) < 3 or not test:
        raise SystemExit(f"need ≥ 3 training and ≥ 1 held-out instances (have {len(train)} and {len(test)})")
    if ridge is None:
        loo = {lam: leave_one_out(train, lam) for lam in RIDGES}
        ridge = min(loo, key=loo.get)
        doc["leave_one_out"] = {str(k): v for k, v in loo.items()}
        print("ridge by leave-one-out: " + ", ".join(f"{k:g} → {v:.2f}" for k, v in loo.items()))
    x, _, err = _arrays(train)
    model = BudgetModel.fit(x, err, ridge)
    model.held_out = {**evaluate(model, test), "constant_baseline": constant_baseline(train, test)}
    doc.update(model=model.to_json(), ridge=ridge, train_seeds=[r["seed"] for r in train])
    return doc


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--instances", type=int, default=40)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--size", default="48x36")
    ap.add_argument("--spp", type=int, default=64, help="reference samples per pixel")
    ap.add_argument("--ridge", type=float, default=None,
                    help="ridge weight (default: the best of RIDGES by leave-one-out on the training instances)")
    ap.add_argument("--time-limit", type=float, default=None, metavar="S",
                    help="start no new instance after S seconds")
    ap.add_argument("--refit", action="store_true", help="refit the instances in --out, measure nothing")
    ap.add_argument("--resume", action="store_true", help="add instances to those measured in --out")
    ap.add_argument("--out", type=Path, default=MODEL_PATH)
    ap.add_argument("--docs", type=Path, default=ROOT / "docs" / "budget_model.md")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    if a.refit:
        doc = json.loads(a.out.read_text())
        doc["fit_command"] = "tools/budget_train.py " + " ".join(argv if argv is not None else sys.argv[1:])
    else:
        from sweep import machine_line

        from vsgl_wgpu.core.device import get_gpu

        gpu = get_gpu()
        w, h = (int(v) for v in a.size.lower().split("x"))
        command = "tools/budget_train.py " + " ".join(argv if argv is not None else sys.argv[1:])
        doc = {"command": command, "machine": machine_line(gpu), "size": [w, h], "spp": a.spp,
               "instances": []}
        if a.resume:  # more instances for a measurement a stop cut short (same size and spp)
            doc = json.loads(a.out.read_text())
            doc["command"] += f"; {command}"
            w, h = doc["size"]
            a.spp, t0 = doc["spp"], t0 - doc["seconds"]
        done = {r["seed"] for r in doc["instances"]}
        for seed in (s for s in range(a.first_seed, a.first_seed + a.instances) if s not in done):
            if a.time_limit is not None and time.perf_counter() - t0 > a.time_limit:
                print(f"time limit: stopping after {len(doc['instances'])} instances", flush=True)
                break
            r = measure(gpu, seed, w, h, a.spp)
            doc["instances"].append(r)
            print(f"seed {seed} ({r['seconds']:.0f} s, {time.perf_counter() - t0:.0f} s in all): "
                  + ", ".join(f"{k} {c['indirect']:.3g}" for k, c in r["configs"].items()), flush=True)
            doc["seconds"] = time.perf_counter() - t0
            a.out.write_text(json.dumps(doc, indent=1))  # what is measured survives a stop
    doc["instances"].sort(key=lambda r: r["seed"])  # a resumed measurement may fill gaps
    doc = fit(doc, a.ridge)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(doc, indent=1))
    write_docs(doc, a.docs)
    h = doc["model"]["held_out"]
    print(f"wrote {a.out} and {a.docs}: held-out median |log ratio| {h['median_abs_log_ratio']:.2f} "
          f"(no features: {h['constant_baseline']:.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
