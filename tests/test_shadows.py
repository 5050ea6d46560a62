"""Shadows that converge to the reference's: a shadow map per light view, sized from the
receivers' footprint on screen, its test averaged over each pixel's area as the reference
averages its samples (common/shadow.wgsl). Against the reference's direct image (exact shadow
rays), silhouettes masked."""

import pytest

from conftest import SCENES, mask_of

SIZE = (96, 96)


@pytest.fixture(scope="module")
def reference(gpu):
    from vsgl_wgpu.truth.reference import ReferenceRenderer, ReferenceSettings

    cache = {}

    def render(scene):
        if scene.path not in cache:
            cache[scene.path] = ReferenceRenderer(gpu, scene, *SIZE,
                                                  ReferenceSettings(spp=128, seed=2)).render()
        return cache[scene.path]

    return render


def direct_error(gpu, scene, ref, **shadow):
    from vsgl_wgpu.frame.renderer import Renderer, RenderSettings
    from vsgl_wgpu.frame.uniforms import ShadowSettings
    from vsgl_wgpu.truth.metrics import noise_relmse, relmse

    r = Renderer(gpu, scene, *SIZE, "direct",
                 RenderSettings(rsm_size=64, shadow=ShadowSettings(**shadow)))
    r.frame()
    mask = mask_of(r)
    return (relmse(r.images().direct, ref.direct, mask),
            noise_relmse(ref.variance["direct"], ref.direct, mask), r)


@pytest.mark.parametrize("name", ["cornell_box", "two_lights", "sun"])
def test_default_shadows_match_the_reference_for_every_light_type(gpu, reference, name):
    """Measured (docs/shadows.md, 128², 256 spp): 3.9e-4, 3.9e-4 and 2.7e-4 relMSE at the
    defaults for a spot, a spot + point light and the sun, 2e-5 to 4e-5 of it the reference's
    noise; here at 96², where edge pixels are a larger share of the image."""
    from vsgl_wgpu.scene.loader import load_scene

    scene = load_scene(SCENES / f"{name}.json")
    err, noise, r = direct_error(gpu, scene, reference(scene))
    assert err <= noise + 1e-3, (err, noise, r.shadow_sizes)


def test_shadows_converge_as_the_map_grows(gpu, reference):
    """A fixed map side from 128 to 1024 texels: the error falls toward the reference's noise
    (without the pixel-area average it stalls at ~2e-3, the pixel centres' aliasing)."""
    from vsgl_wgpu.scene.loader import load_scene

    scene = load_scene(SCENES / "cornell_box.json")
    ref = reference(scene)
    (e1, noise, _), (e2, _, _) = (direct_error(gpu, scene, ref, size=s) for s in (128, 1024))
    assert e2 - noise < 0.35 * (e1 - noise), (e1, e2, noise)
    assert e2 <= noise + 4e-4
    point = direct_error(gpu, scene, ref, size=1024, pixel_rays=1)[0]
    assert point > 2 * e2  # one ray per pixel: the centre's hard edge, not the pixel's average


def test_shadow_maps_are_sized_from_the_view(gpu):
    """Twice the image height, twice the shadow map side (up to the cap)."""
    from vsgl_wgpu.frame.renderer import Renderer, RenderSettings
    from vsgl_wgpu.scene.loader import load_scene

    scene = load_scene(SCENES / "cornell_box.json")
    small = Renderer(gpu, scene, 64, 64, "direct", RenderSettings(rsm_size=64)).shadow_sizes[0]
    large = Renderer(gpu, scene, 128, 128, "direct", RenderSettings(rsm_size=64)).shadow_sizes[0]
    assert large == pytest.approx(2 * small, rel=0.2)
