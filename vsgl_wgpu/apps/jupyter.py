"""The interactive demo as a notebook widget: rendercanvas's Jupyter backend (`jupyter-rfb`)
drives the same `Demo` as the window, whose draw and event handlers are backend-agnostic."""

from __future__ import annotations

from pathlib import Path


def demo_canvas(scene: str | Path = "cornell_box.json", method: str = "vsgl",
                size: tuple[int, int] = (480, 360), canvas_class=None, **settings):
    """A canvas showing the demo of `scene`; make it a cell's last expression to display it.
    `canvas_class` defaults to rendercanvas.jupyter.RenderCanvas (tests pass the offscreen one);
    keyword settings as for vsgl_wgpu.render."""
    from ..api import as_scene, make_settings
    from ..core.device import get_gpu
    from .demo import Demo

    if canvas_class is None:
        try:
            from rendercanvas.jupyter import RenderCanvas as canvas_class
        except ImportError as exc:
            raise ImportError("the notebook demo needs jupyter-rfb: pip install jupyter-rfb") from exc
    canvas = canvas_class(size=size, title="vsgl_wgpu demo", update_mode="continuous")
    canvas._vsgl_demo = Demo(get_gpu(), as_scene(scene), canvas, make_settings(**settings),
                             method=method)  # kept alive with its canvas
    return canvas
