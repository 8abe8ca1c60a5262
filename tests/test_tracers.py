"""The precomputed-map tracers against the CPU reference (bricks: smooth bevels, sharp grooves)."""

from __future__ import annotations

import numpy as np
import pytest

from relief_wgpu import patterns, reference
from relief_wgpu.accuracy import measure, view_camera
from relief_wgpu.renderer import Scene

SIZE = 128


@pytest.mark.parametrize("angle", [30.0, 60.0])
def test_maxmip_is_exact(renderer, angle):
    result = measure(renderer, "maxmip", "bricks", angle, size=SIZE)
    assert result.mean_texels <= 0.05 and result.p95_texels <= 0.01
    assert result.disagree < 0.002


@pytest.mark.parametrize("angle", [60.0, 80.0])
def test_cone_never_overshoots(renderer, angle):
    """Each cone step is safe: the hit is never deeper along the ray than the reference's."""
    camera = view_camera(angle, SIZE)
    result = renderer.render(Scene(technique="cone", pattern="bricks", camera=camera), aux=("depth",))
    truth = reference.trace(patterns.make_pattern("bricks").height, 0.08, camera)
    both = ~np.isnan(result.aux["depth"]) & ~np.isnan(truth.depth)
    deeper_texels = (result.aux["depth"][both] - truth.depth[both]) * 256  # 1 world unit = 256 texels
    assert both.mean() > 0.15
    assert deeper_texels.max() <= 0.01


@pytest.mark.parametrize("tracer, pattern, angle", [("maxmip", "bricks", 80.0), ("cone", "bricks", 80.0),
                                                    ("maxmip", "noise", 60.0), ("relaxed_cone", "noise", 60.0)])
def test_tracers_need_fewer_fetches_than_relief_at_equal_error(renderer, tracer, pattern, angle):
    """The cheapest relief budget that matches the tracer's error fetches more. (Not everywhere:
    on bricks at 60 deg relief's linear search stops at the flat tops after a few fetches and beats
    relaxed_cone; the accuracy table in the README shows both.)"""
    fast = measure(renderer, tracer, pattern, angle, size=SIZE)
    for steps in (8, 16, 32, 64, 128, 256, 512):
        relief = measure(renderer, "relief", pattern, angle, size=SIZE, steps=steps)
        if relief.mean_texels <= fast.mean_texels:
            break
    # Relief either matched the tracer's error only by fetching more, or never matched it even
    # with 512 steps, where it still fetches more.
    assert relief.mean_steps > fast.mean_steps, (relief, fast)


def test_relaxed_cone_with_15_plus_8_steps_is_within_half_a_texel_at_60(renderer):
    result = measure(renderer, "relaxed_cone", "bricks", 60.0, size=SIZE)
    assert result.mean_texels <= 0.5 and result.mean_steps <= 15 + 8


def test_tiled_tracers_refuse_non_power_of_two_maps(renderer):
    from relief_wgpu.errors import ParameterError

    with pytest.raises(ParameterError, match="power-of-two height map"):
        renderer.render(Scene(technique="maxmip", pattern="bricks", pattern_size=100, tiling=2.0,
                              camera=view_camera(30.0, 32)))


@pytest.mark.parametrize("name", ["cone", "sphere", "maxmip"])
def test_safe_tracers_never_overshoot(renderer, name):
    camera = view_camera(60.0, SIZE)
    result = renderer.render(Scene(technique=name, pattern="rivets", camera=camera), aux=("depth",))
    truth = reference.trace(patterns.make_pattern("rivets").height, 0.08, camera)
    both = ~np.isnan(result.aux["depth"]) & ~np.isnan(truth.depth)
    assert ((result.aux["depth"][both] - truth.depth[both]) * 256).max() <= 0.01


def test_sphere_is_accurate_at_moderate_angles(renderer):
    result = measure(renderer, "sphere", "bricks", 30.0, size=SIZE)
    assert result.p95_texels <= 0.01 and result.mean_texels <= 0.1
