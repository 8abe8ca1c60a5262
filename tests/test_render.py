"""The first technique-independent render: mesh -> uniforms -> pipeline -> target -> PNG."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import compare_golden, image_difference, small_camera

from relief_wgpu.camera import Camera
from relief_wgpu.renderer import Scene


def test_readback_is_top_row_first_and_background_outside(renderer):
    # Looking straight down (tilted a hair off the vertical so look-at has an up): the plane's
    # v = 0 edge (z = -0.5) is at the top of the image.
    cam = Camera(eye=(0, 2.0, 0.001), target=(0, 0, 0), fov=40, width=64, height=64)
    result = renderer.render(Scene(technique="texture", pattern="flat", camera=cam), aux=("uv",))
    uv = result.aux["uv"]
    assert np.isnan(uv[0, 0, 0]) and np.isnan(uv[-1, -1, 0])   # corners see the background
    column = uv[:, 32, 1]
    column = column[~np.isnan(column)]
    assert column[0] < 0.1 and column[-1] > 0.9                 # v grows down the image
    assert result.color.shape == (64, 64, 4) and result.color.dtype == np.uint8


def test_texture_golden(renderer):
    result = renderer.render(Scene(technique="texture", pattern="bricks", camera=small_camera()))
    compare_golden("texture-bricks-plane", result.color)


def test_golden_comparison_catches_a_real_change(renderer):
    """Negative test: a changed light must fail the comparison the goldens use."""
    from relief_wgpu.material import Light

    base = renderer.render(Scene(technique="texture", pattern="bricks", camera=small_camera()))
    moved = renderer.render(
        Scene(technique="texture", pattern="bricks", camera=small_camera(), light=Light(position=(-1.0, 0.5, -0.5)))
    )
    worst, mean = image_difference(moved.color, base.color)
    from conftest import GOLDEN_MAX, GOLDEN_MEAN

    assert worst > GOLDEN_MAX or mean > GOLDEN_MEAN
    with pytest.raises(pytest.fail.Exception):
        compare_golden("texture-bricks-plane", moved.color)


def test_both_compilers_give_the_same_image(renderer, glslang_renderer):
    scene = Scene(technique="texture", pattern="tiles", camera=small_camera())
    worst, mean = image_difference(renderer.render(scene).color, glslang_renderer.render(scene).color)
    assert worst <= 2 and mean < 0.05
