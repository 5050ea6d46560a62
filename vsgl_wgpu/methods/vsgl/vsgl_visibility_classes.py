"""VSGL visibility's interleave classes (wgsl/vsgl/vsgl_visibility_classes.wgsl): the slots of
each class's VSGLs, for vsgl_shade_visible.wgsl to loop over a pixel's class alone."""

from __future__ import annotations

from ...core.graph import Buffer, FrameGraph
from ...core.passes import add_compute
from .vsgl_build import VSGL_BYTES, Vsgls

SHADER = "vsgl/vsgl_visibility_classes.wgsl"
HEADER_WORDS = 32  # VSGL_CLASS_SLOTS of wgsl/common/vsgl.wgsl: 16 counts, 16 offsets


def vsgl_visibility_classes_pass(g: FrameGraph, ism_params, vsgls: Vsgls) -> Buffer:
    """Counts, offsets and slots of every class, for every VSGL the lights buffer can hold."""
    slots = vsgls.lights.size // VSGL_BYTES
    classes = g.buffer("vsgl_visibility.classes", 4 * (HEADER_WORDS + slots))
    bindings = {"ism": ism_params, "vsgls": vsgls.lights, "cut": vsgls.cut, "classes": classes}
    for entry in ("count_classes", "place_classes"):
        add_compute(g, f"vsgl_{entry}", SHADER, bindings, entry_point=entry,
                    workgroups=(1, 1, 1))
    return classes
