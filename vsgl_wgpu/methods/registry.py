"""The registered methods. The command line, the demo's keys, the sweep and temporal tools and
the budget chooser read `REGISTRY`; a new method is a folder `methods/<name>/` whose
`method.py` defines `METHOD` (a `base.Method`), plus its name here.

    direct: G-buffer → RSM (as shadow map) → direct → composite
    rsm:    ... → RSM gather (low-res, or full-res) [→ interleave blur] [→ interpolation →
            refinement of the pixels that could not be interpolated] → composite
    vsgl:   ... → RSM mip pyramid → VSGL build (a level, a cut or FIS kernels) → VSGL shading
            → composite
    ism:    ... → points → VPLs from the RSM flux CDF → splats → pull-push → ISM shading
            [→ interleave blur] → composite
"""

from importlib import import_module

from .base import FrameInputs, Method

NAMES = ("direct", "rsm", "vsgl", "ism")

REGISTRY: dict[str, Method] = {
    m.name: m for m in (import_module(f".{n}.method", __package__).METHOD for n in NAMES)}
METHODS = tuple(REGISTRY)

__all__ = ["FrameInputs", "Method", "REGISTRY", "METHODS"]
