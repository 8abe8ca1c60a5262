"""Tests of the procedural patterns: shapes, ranges, tiling, determinism and
agreement between height and albedo."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from relief_wgpu import patterns
from relief_wgpu.errors import ParameterError
from relief_wgpu.patterns import PATTERN_DESCRIPTIONS, PATTERNS, Pattern, make_pattern

NAMES = list(PATTERNS)
EXPECTED_ORDER = ["bricks", "tiles", "bumps", "noise", "steps", "rivets", "flat"]


def luma(albedo: np.ndarray) -> np.ndarray:
    """Rec. 709 weights on the sRGB values: enough to rank dark against light."""
    rgb = albedo[..., :3].astype(np.float64)
    return rgb @ np.array([0.2126, 0.7152, 0.0722])


def seam_ok(a: np.ndarray, axis: int, *, smooth: bool = True) -> bool:
    """True when the wrap-around step (last -> first texel) along ``axis``
    looks like an ordinary neighbour step of the same image.

    Line by line, the wrap step must not exceed the largest interior step of
    that line. For ``smooth`` images the wrap steps must also be typical on
    average; piecewise-constant images (checker, terraces) skip that part,
    since their interior steps are mostly zero and a seam that falls on a cell
    boundary is a legitimate jump.
    """
    a = a.astype(np.float64)
    interior = np.abs(np.diff(a, axis=axis))
    wrap = np.abs(np.take(a, 0, axis=axis) - np.take(a, -1, axis=axis))
    ok = bool(np.all(wrap <= interior.max(axis=axis) + 1e-6))
    if smooth:
        ok = ok and bool(wrap.mean() <= 3.0 * interior.mean() + 1e-6)
    return ok


@pytest.fixture(scope="module")
def made() -> dict[tuple[str, int], Pattern]:
    """Each pattern at a power-of-two and a non-power-of-two size, built once."""
    return {(name, size): make_pattern(name, size) for name in NAMES for size in (64, 100)}


def test_registry_order_and_descriptions() -> None:
    assert NAMES == EXPECTED_ORDER
    assert list(PATTERN_DESCRIPTIONS) == EXPECTED_ORDER
    for name in NAMES:
        text = PATTERN_DESCRIPTIONS[name]
        assert isinstance(text, str) and text and "\n" not in text
        assert PATTERNS[name] is getattr(patterns, name)
    assert patterns.pattern_names() == EXPECTED_ORDER


@pytest.mark.parametrize("size", [64, 100])
@pytest.mark.parametrize("name", NAMES)
def test_shapes_dtypes_range(made, name: str, size: int) -> None:
    p = made[name, size]
    assert isinstance(p, Pattern) and p.name == name
    assert p.height.shape == (size, size) and p.height.dtype == np.float32
    assert p.albedo.shape == (size, size, 4) and p.albedo.dtype == np.uint8
    assert np.all(np.isfinite(p.height))
    assert p.height.min() >= 0.0 and p.height.max() <= 1.0
    assert np.all(p.albedo[..., 3] == 255)
    if name != "flat":
        # A pattern collapsed to (nearly) one value would pass everything else.
        assert p.height.std() > 0.05
        assert p.height.max() - p.height.min() > 0.5


@pytest.mark.parametrize("name", NAMES)
def test_deterministic(made, name: str) -> None:
    again = PATTERNS[name](64)
    assert np.array_equal(again.height, made[name, 64].height)
    assert np.array_equal(again.albedo, made[name, 64].albedo)


def test_seam_check_detects_a_seam() -> None:
    ramp = np.tile(np.linspace(0.0, 1.0, 32), (32, 1))
    assert not seam_ok(ramp, axis=1)
    assert not seam_ok(ramp, axis=1, smooth=False)
    assert seam_ok(ramp, axis=0)
    # A field with a non-integer number of periods per side has a seam.
    u = (np.arange(64) + 0.5) / 64
    wave = np.tile(np.sin(2 * np.pi * 2.25 * u), (64, 1))
    assert not seam_ok(wave, axis=1)
    assert seam_ok(np.tile(np.sin(2 * np.pi * 3 * u), (64, 1)), axis=1)


@pytest.mark.parametrize("size", [64, 100])
@pytest.mark.parametrize("name", NAMES)
def test_periodic_edges(made, name: str, size: int) -> None:
    """Column 0 continues column W-1 and row 0 continues row H-1, in height
    and in albedo, so tiled copies meet without a seam."""
    p = made[name, size]
    smooth = name not in ("flat", "steps")
    for axis in (0, 1):
        assert seam_ok(p.height, axis, smooth=smooth), f"{name}: height seam on axis {axis}"
        for c in range(3):
            assert seam_ok(p.albedo[..., c], axis, smooth=smooth), f"{name}: albedo seam on axis {axis}"


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("size", [8, 9, 33])
def test_small_and_odd_sizes(name: str, size: int) -> None:
    p = make_pattern(name, size)
    assert p.height.shape == (size, size) and p.albedo.shape == (size, size, 4)
    assert p.height.min() >= 0.0 and p.height.max() <= 1.0


def test_flat_is_exactly_one_with_oriented_checker(made) -> None:
    p = made["flat", 64]
    assert np.all(p.height == 1.0)
    y = luma(p.albedo)
    cell = 64 // 8
    light = y[0:cell, 0:cell]  # square (0, 0) is a light one
    dark = y[0:cell, cell : 2 * cell]
    assert light.min() > dark.max() + 50
    # Light squares redden along u and turn bluer along v, so a flipped or
    # transposed lookup cannot pass as correct texture mapping.
    red_far_u = p.albedo[0, 6 * cell + cell // 2, 0]  # square (6, 0)
    assert int(red_far_u) > int(p.albedo[0, 0, 0])
    blue_far_v = p.albedo[6 * cell + cell // 2, 0, 2]  # square (0, 6)
    assert int(blue_far_v) > int(p.albedo[0, 0, 2])


@pytest.mark.parametrize("name", [n for n in NAMES if n != "flat"])
def test_albedo_correlates_with_height(made, name: str) -> None:
    p = made[name, 100]
    r = np.corrcoef(p.height.ravel(), luma(p.albedo).ravel())[0, 1]
    assert r > 0.5


def test_bricks_mortar_darker_and_at_v0(made) -> None:
    p = made["bricks", 100]
    y = luma(p.albedo)
    mortar = p.height < 0.1
    tops = p.height > 0.9
    assert mortar.mean() > 0.05 and tops.mean() > 0.3
    assert y[mortar].mean() < y[tops].mean() - 30
    # v = 0 is a horizontal joint, and joints reach H ~ 0.
    assert p.height[0].max() < 0.1
    assert p.height[mortar].max() < 0.06


def test_tiles_grooves_darker_and_tops_vary(made) -> None:
    p = made["tiles", 100]
    y = luma(p.albedo)
    grooves = p.height < 0.1
    tops = p.height > 0.7
    assert grooves.any() and tops.any()
    assert y[grooves].mean() < y[tops].mean() - 50
    # 4x4 tiles: sample every tile's centre; not all at one height.
    centres = p.height[12::25, 12::25]
    assert centres.shape == (4, 4)
    assert centres.std() > 0.01


def test_bumps_profile(made) -> None:
    p = made["bumps", 64]
    # Dome centres at (k + 0.5) / 4, i.e. between texels 7 and 8.
    centre = p.height[7:9, 7:9]
    assert centre.min() > 0.99
    assert p.height[0, 0] == 0.0  # cell corners are the flat base
    # Along a row through the centre the profile is sqrt(1 - r^2).
    row = p.height[7, :16].astype(np.float64)
    u = (np.arange(16) + 0.5) / 64
    r = np.hypot(u - 0.125, (7.5 / 64) - 0.125) / (0.42 / 4)
    expected = np.sqrt(np.clip(1 - r * r, 0, None))
    assert np.allclose(row, expected, atol=1e-5)


def test_steps_are_six_sharp_levels(made) -> None:
    p = made["steps", 100]
    levels = np.unique(p.height)
    assert np.allclose(levels, np.linspace(0, 1, 6), atol=1e-6)
    y = luma(p.albedo)
    means = [y[np.isclose(p.height, lv)].mean() for lv in levels]
    assert all(a < b for a, b in itertools.pairwise(means))
    # Discontinuities: some neighbour steps are a whole level.
    assert np.abs(np.diff(p.height, axis=1)).max() >= 0.2 - 1e-6


def test_rivets_are_thin_isolated_domes(made) -> None:
    p = make_pattern("rivets", 256)
    h = p.height
    plate = np.isclose(h, 0.5)
    grooves = h < 0.2
    domes = h > 0.55
    assert plate.mean() > 0.5 and grooves.any() and domes.any()
    assert h.max() > 0.95
    # Thin: along any row, a dome spans a few texels and no more.
    padded = np.pad(domes, ((0, 0), (1, 1))).astype(np.int8)
    edges = np.diff(padded, axis=1)
    starts = np.argwhere(edges == 1)
    ends = np.argwhere(edges == -1)
    widths = ends[:, 1] - starts[:, 1]  # argwhere is row-major: runs pair up
    assert 2 <= widths.max() <= 6
    y = luma(p.albedo)
    assert y[grooves].mean() < y[plate].mean() < y[domes].mean()


def test_unknown_name_lists_valid_names() -> None:
    with pytest.raises(ParameterError) as info:
        make_pattern("brick", 64)
    message = str(info.value)
    assert "brick" in message
    for name in NAMES:
        assert name in message


@pytest.mark.parametrize("size", [7, 0, -5, 8193, 2.5, "64", True, None])
def test_bad_sizes(size) -> None:
    with pytest.raises(ParameterError):
        make_pattern("bricks", size)
    with pytest.raises(ParameterError):
        patterns.noise(size)


def test_numpy_integer_size() -> None:
    assert make_pattern("flat", np.int64(16)).height.shape == (16, 16)
