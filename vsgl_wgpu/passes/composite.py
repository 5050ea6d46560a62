"""Composite (direct + indirect) and tone map (exposure, sRGB) into the displayed image.
A method without indirect light leaves INDIRECT unwritten, which the graph reads as zeros."""

from ..resources import DIRECT, DISPLAY, INDIRECT, TOTAL
from .base import ComputePass


def composite_pass(frame) -> ComputePass:
    return ComputePass(
        name="composite",
        shader="composite.wgsl",
        frame=frame,
        reads=(DIRECT, INDIRECT),
        writes=(TOTAL, DISPLAY),
    )
