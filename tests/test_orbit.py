"""The demo's orbit camera and light controller: pure maths, no window, no GPU."""

import math

import numpy as np
import pytest
from conftest import SCENES

from vsgl_wgpu.apps.orbit import (NEW_LIGHT_MARGIN_REL, NEW_SUN_AZIMUTH_DEG, NEW_SUN_TILT_DEG,
                                  PITCH_LIMIT, Orbit, move_light, placed_light, project)
from vsgl_wgpu.scene.loader import Camera, DirectionalLight, PointLight, SpotLight, load_scene

W, H = 320, 240


def cam(eye=(1.0, 2.0, 5.0), target=(0.2, 0.5, -0.3), up=(0, 1, 0), fov=40.0):
    return Camera(np.array(eye, float), np.array(target, float), np.array(up, float), fov)


@pytest.mark.parametrize("up", [(0, 1, 0), (0, 0, 1), (0.3, 1, 0.2)])
def test_round_trip_from_camera(up):
    c = cam(up=up)
    o = Orbit.from_camera(c)
    c2 = o.camera()
    assert np.allclose(c2.eye, c.eye, atol=1e-12)
    assert np.allclose(c2.target, c.target)
    assert c2.fov_y_deg == c.fov_y_deg
    # the view basis is unchanged (up kept)
    for a, b in zip(c.basis(), c2.basis()):
        assert np.allclose(a, b, atol=1e-12)


def test_cornell_camera_round_trip():
    scene = load_scene(SCENES / "cornell_box.json")
    o = Orbit.from_camera(scene.camera)
    assert np.allclose(o.camera().eye, scene.camera.eye, atol=1e-9)


def test_rotate_keeps_distance_and_pivot_and_turns_about_up():
    o = Orbit.from_camera(cam())
    o2 = o.rotate(50, 0)
    assert np.allclose(o2.pivot, o.pivot)
    assert math.isclose(np.linalg.norm(o2.eye - o2.pivot), o.distance)
    # horizontal drag: the height of the eye above the pivot is unchanged, the yaw changed by
    # exactly dx · k (dragging right swings the eye the other way)
    up = np.array([0.0, 1.0, 0.0])
    assert math.isclose(np.dot(o2.eye - o2.pivot, up), np.dot(o.eye - o.pivot, up))
    assert math.isclose(o2.yaw, o.yaw - 50 * o.rotate_rad_per_px)
    # dragging right moves the eye to the camera's left (−r)
    r, _, _ = o.basis()
    assert np.dot(o2.eye - o.eye, r) < 0
    # vertical drag down raises the eye (look more from above)
    o3 = o.rotate(0, 40)
    assert np.dot(o3.eye - o.eye, up) > 0
    assert math.isclose(o3.pitch, o.pitch + 40 * o.rotate_rad_per_px)


def test_rotation_is_additive_and_reversible():
    o = Orbit.from_camera(cam())
    a = o.rotate(30, -12).rotate(-7, 20)
    b = o.rotate(23, 8)
    assert np.allclose(a.eye, b.eye, atol=1e-12)
    back = b.rotate(-23, -8)
    assert np.allclose(back.eye, o.eye, atol=1e-12)


def test_pitch_is_clamped_short_of_the_pole():
    o = Orbit.from_camera(cam()).rotate(0, 1e6)
    assert math.isclose(o.pitch, PITCH_LIMIT)
    c = o.camera()
    r, u, f = c.basis()  # still a valid frame
    assert np.all(np.isfinite(r)) and math.isclose(np.linalg.norm(r), 1.0)
    o = Orbit.from_camera(cam()).rotate(0, -1e6)
    assert math.isclose(o.pitch, -PITCH_LIMIT)


def test_pan_grabs_the_point_under_the_pointer():
    o = Orbit.from_camera(cam())
    c0 = o.camera()
    centre = project(c0, c0.target, W, H)
    assert np.allclose(centre, (W / 2, H / 2))
    # any point at the pivot's depth moves by exactly the pointer's displacement
    r, u, f = c0.basis()
    p = c0.target + 0.3 * r - 0.2 * u
    before = project(c0, p, W, H)
    o2 = o.pan(37, -21, H)
    c2 = o2.camera()
    assert np.allclose(project(c2, c0.target, W, H), centre + (37, -21), atol=1e-9)
    assert np.allclose(project(c2, p, W, H), before + (37, -21), atol=1e-9)
    # the view direction and distance are unchanged by a pan
    assert np.allclose(c2.basis()[2], f)
    assert math.isclose(o2.distance, o.distance)


def test_zoom_scales_the_distance_and_is_clamped():
    o = Orbit.from_camera(cam())
    closer = o.zoom(-100)  # wheel up (glfw: dy = -100 per notch)
    assert math.isclose(closer.distance, o.distance * math.exp(-0.1))
    assert np.allclose(closer.pivot, o.pivot)
    assert np.allclose(closer.direction(), o.direction())
    assert math.isclose(o.zoom(-100).zoom(100).distance, o.distance)
    assert math.isclose(o.zoom(-1e9).distance, o.min_distance)
    assert math.isclose(o.zoom(1e9).distance, o.max_distance)


def test_drag_point_moves_the_light_in_the_image_plane():
    o = Orbit.from_camera(cam())
    c = o.camera()
    p = np.array([0.7, 1.5, -1.0])
    q = o.drag_point(p, 12, 30, H)
    assert np.allclose(project(c, q, W, H), project(c, p, W, H) + (12, 30), atol=1e-9)
    _, _, f = c.basis()
    assert math.isclose(np.dot(q - c.eye, f), np.dot(p - c.eye, f))  # same depth


def test_step_axes_are_horizontal_and_orthonormal():
    o = Orbit.from_camera(cam()).rotate(10, 30)
    right, fwd, up = o.step_axes()
    assert np.allclose(up, (0, 1, 0))
    for v in (right, fwd):
        assert math.isclose(np.linalg.norm(v), 1.0) and abs(np.dot(v, up)) < 1e-12
    assert abs(np.dot(right, fwd)) < 1e-12
    _, _, f = o.basis()
    assert np.dot(fwd, f) > 0


def test_move_light_keeps_the_cone_and_refuses_degenerate_moves():
    scene = load_scene(SCENES / "cornell_box.json")
    light = scene.light
    moved = move_light(light, position=light.position + (0.1, 0, 0))
    assert np.allclose(moved.position, light.position + (0.1, 0, 0))
    assert np.array_equal(moved.target, light.target)
    assert moved.cutoff_deg == light.cutoff_deg and np.array_equal(moved.intensity, light.intensity)
    assert move_light(light, position=light.target) is light


def test_move_light_moves_a_point_light():
    light = PointLight(np.array([0.1, 0.5, 0.2]), np.array([1.0, 2.0, 3.0]))
    moved = move_light(light, position=(0.3, 0.4, 0.2))
    assert isinstance(moved, PointLight) and np.allclose(moved.position, (0.3, 0.4, 0.2))
    assert np.array_equal(moved.intensity, light.intensity)


def test_turn_moves_the_sky_point_with_the_pointer():
    o = Orbit.from_camera(cam())
    c = o.camera()
    r, u, f = c.basis()
    sky = f + 0.2 * r + 0.1 * u  # where the light comes from, in front of the camera
    d = -sky / np.linalg.norm(sky)
    k = o.rotate_rad_per_px
    turned = o.turn(d, 20 * k, 10 * k)
    assert math.isclose(np.linalg.norm(turned), 1.0)
    assert math.isclose(np.dot(turned, d), math.cos(math.hypot(20, 10) * k), rel_tol=1e-3)
    before, after = project(c, c.eye - d, W, H), project(c, c.eye - turned, W, H)
    assert after[0] > before[0] + 5 and after[1] > before[1] + 2  # right and down
    # deltas add up, and turning back restores the direction
    assert np.allclose(o.turn(o.turn(d, 0.1, 0.0), -0.1, 0.0), d, atol=1e-12)


@pytest.mark.parametrize("name", ["cornell_box", "sun"])
def test_placed_lights_light_what_the_camera_sees_like_the_first_light(name):
    scene = load_scene(SCENES / f"{name}.json")
    lo, hi = (b.astype(np.float64) for b in scene.bounds)
    o = Orbit.from_camera(scene.camera).rotate(25, 0)
    like = scene.light
    if isinstance(like, DirectionalLight):
        e_like = like.irradiance
    else:
        e_like = like.intensity / np.sum((like.target - like.position) ** 2)
    for kind in (SpotLight, PointLight):
        light = placed_light(kind, o, scene.bounds, like)
        assert type(light) is kind
        margin = NEW_LIGHT_MARGIN_REL * (hi - lo) - 1e-9
        assert np.all(light.position >= lo + margin) and np.all(light.position <= hi - margin)
        assert light.position[1] > (lo[1] + hi[1]) / 2  # above the middle, y up
        floor = np.array([light.position[0], lo[1], light.position[2]])
        assert np.allclose(light.intensity / np.sum((floor - light.position) ** 2), e_like)
        if kind is SpotLight:
            assert np.allclose(light.target, floor)  # straight down
            assert 0 < light.beam_width_deg < light.cutoff_deg < 90
    sun = placed_light(DirectionalLight, o, scene.bounds, like)
    assert np.allclose(sun.irradiance, e_like)
    assert math.isclose(np.linalg.norm(sun.direction), 1.0)
    assert math.isclose(-sun.direction[1], math.cos(math.radians(NEW_SUN_TILT_DEG)))
    right, fwd, _ = o.step_axes()
    assert np.dot(sun.direction, fwd) > 0  # away from the camera: it lights what faces it
    assert math.isclose(math.degrees(math.atan2(np.dot(sun.direction, right),
                                                np.dot(sun.direction, fwd))), NEW_SUN_AZIMUTH_DEG)


def test_a_light_placed_over_a_plane_is_above_it():
    lo, hi = np.array([-4.0, 0.0, -4.0]), np.array([4.0, 0.0, 4.0])
    o = Orbit.from_camera(cam(eye=(0, 2.5, 1.8), target=(0, 0, 0)))
    like = PointLight(np.array([0.0, 1.0, 0.0]), np.array([1.0, 1.0, 1.0]))
    light = placed_light(SpotLight, o, (lo, hi), like)
    assert light.position[1] > 0.5 and light.target[1] == 0.0
    assert np.allclose(light.intensity, light.position[1] ** 2)  # E = 1 on the plane, like `like`
