"""The CPU ground truth is exact where we can compute the answer, and converged elsewhere."""

from __future__ import annotations

import numpy as np
from test_camera import plane_hits

from relief_wgpu import patterns, reference
from relief_wgpu.camera import Camera


def test_constant_height_hits_the_sunken_plane_exactly():
    cam = Camera(eye=(0.1, 0.7, 0.8), width=48, height=48)
    s, level = 0.1, 0.25
    hits = reference.trace(np.full((16, 16), level), s, cam)
    origin, dirs = cam.rays()
    depth = -s * (1 - level)
    entry = plane_hits(cam)  # where the ray crosses y = 0 inside the tile
    t = (depth - origin[1]) / dirs[..., 1]
    p = origin + t[..., None] * dirs
    expected = np.stack([p[..., 0] + 0.5, p[..., 2] + 0.5], axis=-1)
    inside = ~np.isnan(entry[..., 0]) & np.all((expected >= 0) & (expected <= 1), axis=-1)
    assert np.array_equal(~np.isnan(hits.uv[..., 0]), inside)
    assert np.allclose(hits.uv[inside], expected[inside], atol=1e-6)
    assert np.allclose(hits.depth[inside], t[inside], rtol=1e-6)


def test_flat_field_hits_the_polygon():
    cam = Camera(width=32, height=32)
    hits = reference.trace(np.ones((8, 8)), 0.08, cam)
    expected = plane_hits(cam)
    assert np.array_equal(np.isnan(hits.uv), np.isnan(expected))
    assert np.allclose(hits.uv[~np.isnan(expected)], expected[~np.isnan(expected)], atol=1e-9)


def test_bilinear_matches_texel_centres_and_clamps():
    h = np.arange(12, dtype=float).reshape(3, 4)
    assert reference.bilinear(h, np.array([0.5 / 4]), np.array([0.5 / 3]))[0] == 0.0
    assert reference.bilinear(h, np.array([1.0]), np.array([1.0]))[0] == 11.0  # clamp-to-edge
    assert reference.bilinear(h, np.array([1.0 / 4]), np.array([0.5 / 3]))[0] == 0.5


def test_march_is_converged():
    """A march four times finer changes (almost) nothing: the default march is converged."""
    cam = Camera(eye=(0.0, 0.65, 1.1), width=96, height=96)
    height = patterns.make_pattern("bricks", 128).height
    coarse = reference.trace(height, 0.08, cam)
    fine = reference.trace(height, 0.08, cam, step_texels=0.03125)
    both = ~np.isnan(coarse.uv[..., 0]) & ~np.isnan(fine.uv[..., 0])
    error = np.linalg.norm(coarse.uv[both] - fine.uv[both], axis=-1) * 128
    assert np.mean(np.isnan(coarse.uv[..., 0]) != np.isnan(fine.uv[..., 0])) < 1e-3
    assert np.mean(error > 1e-3) < 2e-3   # grazing pixels on thin brick edges, 7 of 4555 here


def test_a_thin_crossing_between_two_samples_is_found():
    """Found from outside: the reference sampled every eighth of a texel, so a ray dipping below a
    crest between two samples was a miss or a later hit, charged to the exact tracers as their
    error (a 1x300 noise map: 0.158 texel mean). Each patch's quadratic is now solved: the answer
    does not depend on the step."""
    height = np.random.default_rng(7).random((1, 300))
    cam = Camera(eye=(0.0, 0.12, 1.2), target=(0.0, 0.0, 0.2), width=64, height=64)
    default = reference.trace(height, 0.08, cam)
    fine = reference.trace(height, 0.08, cam, step_texels=0.05)
    assert np.array_equal(default.uv, fine.uv, equal_nan=True)
    assert (~np.isnan(default.uv[..., 0])).sum() > 300
