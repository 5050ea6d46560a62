"""VSGL visibility's interleave classes (wgsl/vsgl/vsgl_visibility_classes.wgsl): the slots of
each class's VSGLs, for vsgl_shade_visible.wgsl to loop over a pixel's class alone."""

from __future__ import annotations

import re

from ...core.graph import Buffer, FrameGraph
from ...core.passes import add_compute
from ...core.shaders import load_shader
from .vsgl_build import VSGL_BYTES, Vsgls

SHADER = "vsgl/vsgl_visibility_classes.wgsl"


def header_words() -> int:
    """The words before the slots (the counts and offsets), read from the shader's includes so
    that the buffer cannot drift from VSGL_CLASS_SLOTS of wgsl/common/vsgl.wgsl."""
    return int(re.search(r"const VSGL_CLASS_SLOTS: u32 = (\d+)u;", load_shader(SHADER)).group(1))


def vsgl_visibility_classes_pass(g: FrameGraph, ism_params, vsgls: Vsgls) -> Buffer:
    """Counts, offsets and slots of every class, for every VSGL the lights buffer can hold."""
    slots = vsgls.lights.size // VSGL_BYTES
    classes = g.buffer("vsgl_visibility.classes", 4 * (header_words() + slots))
    bindings = {"ism": ism_params, "vsgls": vsgls.lights, "cut": vsgls.cut, "classes": classes}
    for entry in ("count_classes", "place_classes"):
        add_compute(g, f"vsgl_{entry}", SHADER, bindings, entry_point=entry,
                    workgroups=(1, 1, 1))
    return classes
