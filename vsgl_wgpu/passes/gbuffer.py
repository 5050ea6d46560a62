"""G-buffer: the camera's raster of position, face normal (toward the eye), albedo and α."""

from ..resources import GBUFFER_DEPTH, GBUFFER_MATERIAL, GBUFFER_NORMAL, GBUFFER_POSITION
from .base import SceneRasterPass


def gbuffer_pass(frame, scene) -> SceneRasterPass:
    return SceneRasterPass(
        name="gbuffer",
        shader="gbuffer.wgsl",
        frame=frame,
        scene=scene,
        writes=(GBUFFER_POSITION, GBUFFER_NORMAL, GBUFFER_MATERIAL, GBUFFER_DEPTH),
    )
