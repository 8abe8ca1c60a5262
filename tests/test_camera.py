"""The camera of DESIGN §3, checked against what the GPU pipeline rasterises."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import small_camera

from relief_wgpu.camera import Camera
from relief_wgpu.errors import ParameterError
from relief_wgpu.renderer import Scene


def plane_hits(camera: Camera) -> np.ndarray:
    """uv where each pixel's ray meets y = 0 (NaN off the unit square), in numpy."""
    origin, dirs = camera.rays()
    t = -origin[1] / dirs[..., 1]
    p = origin + t[..., None] * dirs
    uv = np.stack([p[..., 0] + 0.5, p[..., 2] + 0.5], axis=-1)
    outside = (t <= 0) | np.any((uv < 0) | (uv > 1), axis=-1)
    uv[outside] = np.nan
    return uv


def test_view_looks_down_minus_z_and_projection_maps_near_far():
    cam = Camera(eye=(0, 0, 2), target=(0, 0, 0), width=100, height=50)
    assert np.allclose(cam.view @ [0, 0, 0, 1], [0, 0, -2, 1])
    near = cam.projection @ [0, 0, -cam.near, 1]
    far = cam.projection @ [0, 0, -cam.far, 1]
    assert near[2] / near[3] == pytest.approx(0.0, abs=1e-9)
    assert far[2] / far[3] == pytest.approx(1.0, abs=1e-9)
    # The target is at the image centre; +y world is up, i.e. a smaller row.
    assert np.allclose(cam.project([[0, 0, 0]]), [[50, 25]])
    assert cam.project([[0, 0.1, 0]])[0, 1] < 25


def test_rays_pass_through_projected_pixel_centres():
    cam = Camera(eye=(0.3, 1.0, 1.2), target=(0.05, 0, -0.1), fov=50, width=64, height=48)
    origin, dirs = cam.rays()
    points = origin + 2.0 * dirs[[0, 10, 47], [0, 33, 63]]
    assert np.allclose(cam.project(points), [[0.5, 0.5], [33.5, 10.5], [63.5, 47.5]], atol=1e-9)


def test_pipeline_rasterises_where_the_numpy_camera_predicts(renderer):
    cam = small_camera(eye=(0.2, 0.8, 1.0), target=(0.0, 0.0, -0.05), fov=40)
    result = renderer.render(Scene(technique="texture", pattern="flat", camera=cam), aux=("uv", "depth"))
    expected = plane_hits(cam)
    gpu_uv = result.aux["uv"]
    both = ~np.isnan(expected[..., 0]) & ~np.isnan(gpu_uv[..., 0])
    # Coverage may differ only on the plane's one-pixel border.
    assert np.mean(np.isnan(expected[..., 0]) != np.isnan(gpu_uv[..., 0])) < 0.02
    texels = 256
    assert np.max(np.abs(gpu_uv[both] - expected[both])) * texels < 0.05
    # A known world point lands on the pixel whose uv is that point's uv.
    px = cam.project([[0.1, 0.0, 0.2]])[0]
    i, j = int(px[0]), int(px[1])
    assert np.allclose(gpu_uv[j, i], expected[j, i], atol=1e-4)
    assert np.allclose(expected[j, i], [0.6, 0.7], atol=2.0 / cam.width)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"eye": (0, 0, 0)}, "eye and target coincide"),
        ({"eye": (0, float("nan"), 1)}, "eye must be three finite numbers"),
        ({"fov": 0.0}, "fov must be between"),
        ({"width": 0}, "image width"),
        ({"eye": (0, 2, 0)}, "parallel to \\+y"),
    ],
)
def test_bad_camera_parameters_are_named(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        Camera(**kwargs)


@pytest.mark.parametrize("value, size", [(64, (64, 64)), ("64", (64, 64)), ("320x240", (320, 240)), ("8X4", (8, 4))])
def test_sizes_parse_from_n_or_w_x_h(value, size):
    from relief_wgpu.camera import parse_size

    assert parse_size(value) == size


@pytest.mark.parametrize("value", ["0x4", "big", "1x2x3", 20000, True, "-3"])
def test_bad_sizes_say_what_is_accepted(value):
    from relief_wgpu.camera import parse_size

    with pytest.raises(ParameterError, match="size"):
        parse_size(value)
