"""What the scene family teaches the budget chooser: each configuration's error on a scene it
has never seen, predicted from cheap features of the scene, view and lights.

`scene_features` renders one small frame of RSM and one of ISM (no reference) and reads what
drives the methods' errors apart (docs/visibility.md): how much of the indirect light is
occluded (ISM's indirect energy against RSM's, which has no visibility), how glossy the visible
surfaces and the RSM's lit surfaces are (VSGL's lobes and RSM's diffuse VPLs differ there), how
strong the indirect light is against the direct, how close a light is to a surface (grazing and
near lights: the RSM samples such a surface badly), the triangle count, how much of the image
the scene covers, and how far RSM's image is from ISM's (per pixel: a method without y→x
visibility is wrong wherever the two differ, so this stands in for the reference that the
no-visibility methods' error is measured against). `BudgetModel` holds, per configuration of
`budget.CALIBRATION` and per metric, a ridge-regularised linear fit of log(noise-corrected
relMSE) to those features, fitted by `tools/budget_train.py` on family instances and checked
on held-out ones; the fit and its held-out accuracy ship as vsgl_wgpu/data/budget_model.json
(docs/budget_model.md).
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.data import shipped_path

MODEL_PATH = shipped_path("data", "budget_model.json")
# relMSE below this is fitted as this: noise-corrected errors reach 0 (log(0) is −∞), and below
# it a 64-spp reference's own noise (docs/budget_model.md) leaves the figure meaningless
ERROR_FLOOR = 1e-4


@dataclass(frozen=True)
class SceneFeatures:
    occlusion: float  # 1 − ISM's indirect energy / RSM's: the indirect light's share that is shadowed
    glossy_pixels: float  # fraction of covered pixels with a glossy material
    glossy_flux: float  # fraction of the RSM's flux leaving glossy surfaces
    indirect_direct: float  # log10 of RSM's indirect energy / the direct energy on covered pixels, in ±3
    shadowed: float  # fraction of covered pixels without direct light (indirect only)
    light_gap: float  # log10 of the nearest light's distance to a surface / the scene's diagonal
    triangles: float  # log10 of the triangle count
    coverage: float  # fraction of pixels covered by the scene
    # log10 of RSM's indirect relMSE against ISM's (silhouettes masked), in [−5, 1]: where
    # energies balance (occlusion ≈ 0) the light may still be moved around, not only removed
    visibility_gap: float

    def vector(self) -> np.ndarray:
        return np.array([getattr(self, f.name) for f in dataclasses.fields(self)], np.float64)

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]


def _segment_distance(p, u, v) -> np.ndarray:
    d = v - u
    t = np.clip(((p - u) * d).sum(-1) / np.maximum((d * d).sum(-1), 1e-30), 0.0, 1.0)
    return np.linalg.norm(p - (u + t[:, None] * d), axis=-1)


def surface_distance(p: np.ndarray, triangles: np.ndarray) -> float:
    """Distance from the point p to the nearest of the (T, 3, 3) triangles: to the plane where
    p projects inside a triangle, else to its nearest edge."""
    p = np.asarray(p, np.float64)
    a, b, c = (np.asarray(triangles[:, i], np.float64) for i in range(3))
    n = np.cross(b - a, c - a)
    nn = np.maximum((n * n).sum(-1), 1e-30)
    h = ((p - a) * n).sum(-1) / nn
    q = p - h[:, None] * n
    inside = np.ones(len(a), bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= (np.cross(v - u, q - u) * n).sum(-1) >= 0
    edge = np.minimum(np.minimum(_segment_distance(p, a, b), _segment_distance(p, b, c)),
                      _segment_distance(p, c, a))
    return float(np.where(inside, np.abs(h) * np.sqrt(nn), edge).min())


def _mean(img: np.ndarray, mask: np.ndarray) -> float:
    return float(img[mask].mean()) if mask.any() else 0.0


def scene_features(gpu, scene, width: int, height: int) -> SceneFeatures:
    """The features of the scene as its camera and lights stand, from one RSM frame and one ISM
    frame at width×height (each method at its defaults)."""
    from ..frame.renderer import Renderer
    from ..truth.metrics import relmse, silhouette_mask
    from .budget import render_settings

    rsm = Renderer(gpu, scene, width, height, "rsm", render_settings("rsm", {}))
    rsm.frame()
    img = rsm.images()
    g = rsm.graph
    position, normal = g.read_texture(rsm.gbuffer.position), g.read_texture(rsm.gbuffer.normal)
    covered = position[..., 3] > 0
    unsilhouetted = silhouette_mask(position, normal)
    lit_covered = covered & (img.direct.max(-1) > 0)
    glossy = normal[..., 3] < 1.0 - 1e-3  # diffuse weight < 1
    flux = glossy_flux = 0.0
    for view in rsm.rsms:
        f = g.read_texture(view.flux)[..., :3].astype(np.float64).sum(-1)
        f *= g.read_texture(view.position)[..., 3] > 0
        flux += float(f.sum())
        glossy_flux += float(f[g.read_texture(view.normal)[..., 3] < 1.0 - 1e-3].sum())
    e_rsm, e_dir = _mean(img.indirect, covered), _mean(img.direct, covered)
    del rsm
    ism = Renderer(gpu, scene, width, height, "ism", render_settings("ism", {}))
    ism.frame()
    ism_indirect = ism.images().indirect
    e_ism = _mean(ism_indirect, covered)
    gap_relmse = relmse(img.indirect, ism_indirect, unsilhouetted) if unsilhouetted.any() else 0.0
    lo, hi = scene.bounds
    diag = float(np.linalg.norm(hi - lo)) or 1.0
    gaps = [surface_distance(light.position, scene.triangles) for light in scene.lights
            if hasattr(light, "position")]
    gap = min(gaps) if gaps else diag  # a directional light is at no surface
    return SceneFeatures(
        occlusion=float(np.clip(1.0 - e_ism / e_rsm, -1.0, 1.0)) if e_rsm > 0 else 0.0,
        glossy_pixels=_mean(glossy.astype(np.float64), covered),
        glossy_flux=glossy_flux / flux if flux > 0 else 0.0,
        # clipped: a camera seeing no direct light at all would otherwise put it at ±10
        indirect_direct=float(np.clip(math.log10(max(e_rsm, 1e-12) / max(e_dir, 1e-12)), -3, 3)),
        shadowed=1.0 - float(lit_covered.sum()) / max(int(covered.sum()), 1),
        light_gap=math.log10(max(gap / diag, 1e-5)),
        triangles=math.log10(max(len(scene.triangles), 1)),
        coverage=float(covered.mean()),
        visibility_gap=float(np.clip(math.log10(max(gap_relmse, 1e-5)), -5.0, 1.0)),
    )


@dataclass
class BudgetModel:
    """log(relMSE) of each configuration (by label) and metric ≈ w₀ + w·(x − mean)/std over
    the SceneFeatures x; `held_out` is the fit's accuracy on instances it was not fitted to."""

    features: list[str]
    mean: np.ndarray
    std: np.ndarray
    weights: dict[str, dict[str, np.ndarray]]  # label → metric → (1 + features,)
    held_out: dict  # "median_abs_log_ratio", "meets_target", ... (tools/budget_train.py)

    def knows(self, label: str) -> bool:
        return label in self.weights

    def predict(self, x: SceneFeatures) -> dict[str, dict[str, float]]:
        """label → metric → predicted noise-corrected relMSE."""
        v = (x.vector() - self.mean) / self.std
        return {label: {m: float(math.exp(w[0] + w[1:] @ v)) for m, w in per.items()}
                for label, per in self.weights.items()}

    def accuracy(self) -> str:
        """One phrase for messages: how far its held-out predictions were from the measurement."""
        h = self.held_out
        return (f"held-out median error ×{math.exp(h['median_abs_log_ratio']):.2g} on "
                f"{h['instances']} family instances")

    @classmethod
    def fit(cls, x: np.ndarray, errors: dict[str, dict[str, np.ndarray]], ridge: float = 1.0,
            held_out: dict | None = None) -> BudgetModel:
        """Least squares on standardised features with `ridge` × |w|² added (not on w₀): with
        tens of instances and eight features, the plain fit would chase each instance's noise."""
        x = np.asarray(x, np.float64)
        mean, std = x.mean(0), x.std(0)
        std = np.where(std > 1e-9, std, 1.0)
        a = np.hstack([np.ones((len(x), 1)), (x - mean) / std])
        reg = ridge * np.eye(a.shape[1])
        reg[0, 0] = 0.0
        weights = {label: {m: np.linalg.solve(a.T @ a + reg, a.T @ np.log(np.maximum(e, ERROR_FLOOR)))
                           for m, e in per.items()} for label, per in errors.items()}
        return cls(SceneFeatures.names(), mean, std, weights, held_out or {})

    def to_json(self) -> dict:
        return {"features": self.features, "mean": self.mean.tolist(), "std": self.std.tolist(),
                "weights": {k: {m: w.tolist() for m, w in per.items()} for k, per in self.weights.items()},
                "held_out": self.held_out}

    @classmethod
    def from_json(cls, doc: dict) -> BudgetModel:
        if doc["features"] != SceneFeatures.names():
            raise ValueError(f"budget model features {doc['features']} are not SceneFeatures' "
                             f"{SceneFeatures.names()}: retrain it (tools/budget_train.py)")
        return cls(doc["features"], np.array(doc["mean"]), np.array(doc["std"]),
                   {k: {m: np.array(w) for m, w in per.items()} for k, per in doc["weights"].items()},
                   doc.get("held_out", {}))


def load_model(path: Path | str = MODEL_PATH) -> BudgetModel | None:
    """The shipped model, or None where there is none (a checkout that never trained one)."""
    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return BudgetModel.from_json(doc["model"]) if "model" in doc else None
