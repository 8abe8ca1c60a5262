"""Compute kernels equal their numpy references."""

from __future__ import annotations

import numpy as np
import pytest

from relief_wgpu import patterns
from relief_wgpu.gpu import read_texture
from relief_wgpu.precompute import SurfaceMaps, normal_map_reference, offset_map_reference
from relief_wgpu.textures import upload_height


@pytest.mark.parametrize("pattern, size, scale, wrap", [("bricks", 64, 0.08, True), ("noise", 48, 0.3, False),
                                                        ("steps", 33, 0.05, True)])
def test_surface_maps_equal_numpy_reference(gpu, pattern, size, scale, wrap):
    height = patterns.make_pattern(pattern, size).height
    normal, offset = SurfaceMaps(gpu).run(upload_height(gpu, height), scale, wrap)
    gpu_normal = read_texture(gpu.device, normal, 4, np.float16).astype(np.float32)
    gpu_offset = read_texture(gpu.device, offset, 4, np.float16).astype(np.float32)
    # Tolerance: half a float16 ulp at 1.0 (2^-11) plus float32 arithmetic differences.
    assert np.abs(gpu_normal - normal_map_reference(height, scale, wrap)).max() <= 6e-4
    assert np.abs(gpu_offset - offset_map_reference(height, scale, wrap)).max() <= 6e-4


def test_normal_map_reference_is_the_height_gradient():
    # A ramp H = u has dH/du = 1, so the normal is (-s, 0, 1) normalised everywhere inside.
    u = (np.arange(32) + 0.5) / 32
    height = np.tile(u, (32, 1))
    n = normal_map_reference(height, 0.5, wrap=False)[4:-4, 4:-4, :3] * 2 - 1
    expected = np.array([-0.5, 0.0, 1.0]) / np.hypot(0.5, 1.0)
    assert np.allclose(n, expected, atol=1e-6)
