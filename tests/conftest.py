import json
import os
from pathlib import Path

import pytest

os.environ.setdefault("XDG_RUNTIME_DIR", f"/tmp/runtime-{os.getuid()}")
Path(os.environ["XDG_RUNTIME_DIR"]).mkdir(mode=0o700, exist_ok=True)

ROOT = Path(__file__).resolve().parent.parent

# Property tests (test_properties.py): the same examples on every run (derandomized), no
# example database in the tree, no per-example deadline (a first render compiles shaders);
# HYPOTHESIS_PROFILE=explore searches at random, longer.
from hypothesis import settings as _hypothesis_settings  # noqa: E402

# CI does not shrink a failure (minutes per render-heavy example): it reports the example found.
from hypothesis import Phase  # noqa: E402

_hypothesis_settings.register_profile("ci", derandomize=True, database=None, deadline=None,
                                      print_blob=True,
                                      phases=[Phase.explicit, Phase.reuse, Phase.generate])
_hypothesis_settings.register_profile("explore", database=None, deadline=None, max_examples=200)
_hypothesis_settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
SCENES = ROOT / "scenes"


@pytest.fixture(scope="session")
def gpu():
    from vsgl_wgpu.core.device import get_gpu

    return get_gpu()


@pytest.fixture
def write_scene(tmp_path):
    """Write a scene dict as JSON in tmp_path and return its path."""

    def write(doc: dict, name: str = "scene.json") -> Path:
        path = tmp_path / name
        path.write_text(json.dumps(doc))
        return path

    return write


def plane_scene(size: float = 8.0, albedo=(0.5, 0.5, 0.5), roughness=None, light=None,
                extra_meshes=(), camera=None, **material) -> dict:
    """A square plane at y = 0 under a spot pointing down: the analytic test bed."""
    s = size / 2
    return {
        "camera": camera or {"eye": [0.0, 2.5, 1.8], "target": [0.0, 0.0, 0.0], "up": [0, 1, 0],
                             "fov_y_deg": 60},
        "light": light or {"type": "spot", "position": [0.0, 1.0, 0.0], "target": [0.0, 0.0, 0.0],
                           "intensity": [1.0, 2.0, 0.5], "cutoff_deg": 40, "beam_width_deg": 25},
        "meshes": [
            {"name": "plane", "quad": {"corners": [[-s, 0, -s], [s, 0, -s], [s, 0, s], [-s, 0, s]]},
             "albedo": list(albedo), "roughness": roughness, **material},
            *extra_meshes,
        ],
    }


def render_method(gpu, scene, method: str, size, rsm_size: int, **method_settings):
    """Render one frame of `method`; keyword arguments set that method's settings dataclass."""
    from vsgl_wgpu.frame.renderer import Renderer, RenderSettings

    extra = {}
    if method_settings:
        cls = type(getattr(RenderSettings(), method))
        extra[method] = cls(**method_settings)
    r = Renderer(gpu, scene, *size, method, RenderSettings(rsm_size=rsm_size, **extra))
    r.frame()
    return r, r.images()


def mask_of(r):
    """The silhouette mask of a renderer's G-buffer (vsgl_wgpu.metrics.silhouette_mask)."""
    from vsgl_wgpu.truth.metrics import silhouette_mask

    return silhouette_mask(r.graph.read_texture("gbuffer.position"),
                           r.graph.read_texture("gbuffer.normal"))
