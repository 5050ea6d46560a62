"""Reflective shadow map: the spot's raster of position, normal and reflected flux per texel
(also the shadow map of the direct pass)."""

from ..resources import RSM_DEPTH, RSM_FLUX, RSM_NORMAL, RSM_POSITION
from .base import SceneRasterPass


def rsm_pass(frame, scene) -> SceneRasterPass:
    return SceneRasterPass(
        name="rsm",
        shader="rsm.wgsl",
        frame=frame,
        scene=scene,
        writes=(RSM_POSITION, RSM_NORMAL, RSM_FLUX, RSM_DEPTH),
    )
