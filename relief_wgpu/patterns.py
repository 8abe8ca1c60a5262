"""Deterministic procedural height maps and matching albedo textures.

Every pattern is a function ``f(size: int = 256) -> Pattern`` that evaluates an
analytic description at texel centres ``((i + 0.5) / size, (j + 0.5) / size)``,
with row ``j`` being texture coordinate ``v`` and column ``i`` being ``u``.

Conventions shared by all patterns:

* ``height`` is float32 in [0, 1]; H = 1 lies on the polygon and H = 0 lies
  ``depth_scale`` below it.
* ``albedo`` is uint8 RGBA, sRGB-encoded (the colours below are chosen directly
  as sRGB values), alpha 255, and its features line up with the height field.
* Every pattern is periodic in ``u`` and ``v`` with period 1: the feature
  counts per side are integers and the noise lattices wrap, so ``--tiling K``
  shows no seams.
* Randomness comes only from ``np.random.default_rng(fixed seed)``, so two calls
  give identical arrays.
"""

from __future__ import annotations

import operator
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from relief_wgpu.errors import ParameterError

MIN_SIZE = 8
MAX_SIZE = 8192


@dataclass(frozen=True, eq=False)
class Pattern:
    """A procedural input: ``height`` (size, size) float32 in [0, 1] and
    ``albedo`` (size, size, 4) uint8 sRGB RGBA."""

    # eq=False: the generated __eq__ would compare arrays and raise on bool().
    name: str
    height: np.ndarray
    albedo: np.ndarray


# --------------------------------------------------------------------------
# helpers


def _check_size(size: int) -> int:
    """Return ``size`` as an int, or raise ParameterError."""
    # bool is an int subclass; "--size True" is never meant as 1.
    if isinstance(size, bool):
        raise ParameterError(f"pattern size must be an integer, got {size!r}")
    try:
        n = operator.index(size)
    except TypeError:
        raise ParameterError(f"pattern size must be an integer, got {size!r}") from None
    if not MIN_SIZE <= n <= MAX_SIZE:
        raise ParameterError(f"pattern size {n} (--pattern-size) is out of range: use {MIN_SIZE} to {MAX_SIZE}")
    return n


def _grid(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Texel-centre coordinates: ``u`` of shape (1, size), ``v`` of (size, 1)."""
    c = (np.arange(size, dtype=np.float64) + 0.5) / size
    return c[None, :], c[:, None]


def _min_width(uv_width: float, size: int, texels: float, cap: float) -> float:
    """Widen a feature to ``texels`` texels so it cannot vanish between texel
    centres at small sizes (at 256 and above the uv width wins), but never
    past ``cap`` uv, so a groove cannot swallow the cell it borders."""
    return min(max(uv_width, texels / size), cap)


def _smoothstep(e0: float, e1: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _cells(u: np.ndarray, v: np.ndarray, nx: int, ny: int):
    """Integer cell indices (wrapped) and fractional positions in a grid."""
    x = u * nx
    y = v * ny
    ix = np.floor(x)
    iy = np.floor(y)
    return ix.astype(np.int64) % nx, iy.astype(np.int64) % ny, x - ix, y - iy


def _value_noise(u: np.ndarray, v: np.ndarray, cells: int, rng: np.random.Generator) -> np.ndarray:
    """Periodic value noise in [0, 1] on a ``cells`` x ``cells`` wrapped lattice."""
    lattice = rng.random((cells, cells)).astype(np.float32)
    x = (u * cells).astype(np.float32)
    y = (v * cells).astype(np.float32)
    x0 = np.floor(x)
    y0 = np.floor(y)
    fx = x - x0
    fy = y - y0
    # Quintic fade keeps the derivative (hence the shading normal) continuous
    # across lattice lines; plain bilinear shows a grid in the lighting.
    fx = fx * fx * fx * (fx * (fx * 6 - 15) + 10)
    fy = fy * fy * fy * (fy * (fy * 6 - 15) + 10)
    # The modulo is what makes the noise tile: lattice index `cells` is 0.
    i0 = x0.astype(np.int64) % cells
    j0 = y0.astype(np.int64) % cells
    i1 = (i0 + 1) % cells
    j1 = (j0 + 1) % cells
    top = lattice[j0, i0] * (1 - fx) + lattice[j0, i1] * fx
    bottom = lattice[j1, i0] * (1 - fx) + lattice[j1, i1] * fx
    return top * (1 - fy) + bottom * fy


def _fbm(
    u: np.ndarray,
    v: np.ndarray,
    *,
    base_cells: int,
    octaves: int,
    seed: int,
    gain: float = 0.5,
) -> np.ndarray:
    """Fractal sum of periodic value noise, normalised to [0, 1]."""
    rng = np.random.default_rng(seed)
    total = np.zeros(np.broadcast_shapes(u.shape, v.shape), dtype=np.float32)
    amp = 1.0
    for octave in range(octaves):
        # Doubling an integer lattice keeps every octave periodic with period 1.
        total += amp * _value_noise(u, v, base_cells << octave, rng)
        amp *= gain
    lo = float(total.min())
    hi = float(total.max())
    if hi - lo < 1e-12:
        return np.zeros_like(total)
    return (total - lo) / (hi - lo)


def _mix(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Per-texel blend of colours: ``a`` and ``b`` broadcast to (..., 3)."""
    t = np.asarray(t)[..., None]
    return np.asarray(a) * (1 - t) + np.asarray(b) * t


def _rgba8(rgb: np.ndarray) -> np.ndarray:
    """sRGB floats in [0, 1], shape (H, W, 3), to opaque uint8 RGBA."""
    h, w, _ = rgb.shape
    out = np.empty((h, w, 4), dtype=np.uint8)
    out[..., :3] = np.rint(np.clip(rgb, 0.0, 1.0) * 255.0).astype(np.uint8)
    out[..., 3] = 255
    return out


def _pattern(name: str, height: np.ndarray, rgb: np.ndarray) -> Pattern:
    h = np.clip(height, 0.0, 1.0).astype(np.float32)
    return Pattern(name=name, height=np.ascontiguousarray(h), albedo=_rgba8(rgb))


# --------------------------------------------------------------------------
# patterns


def bricks(size: int = 256) -> Pattern:
    """Running-bond bricks: mortar grooves at H ~ 0, brick tops near 1 with a
    sharp step out of the mortar and a rounded bevel up to the top."""
    n = _check_size(size)
    u, v = _grid(n)
    nx, ny = 4, 8  # ny even: the half-brick offset must repeat across v = 1
    y = v * ny
    row = np.floor(y).astype(np.int64) % ny
    fy = y - np.floor(y)
    x = u * nx + 0.5 * (row % 2)
    col = np.floor(x).astype(np.int64) % nx
    fx = x - np.floor(x)

    # Distances to the brick's border in uv units, so joints are equally wide
    # on horizontal and vertical edges of the 2:1 bricks.
    d = np.minimum(np.minimum(fx, 1 - fx) / nx, np.minimum(fy, 1 - fy) / ny)
    mortar_half = _min_width(0.010, n, 0.6, 0.2 / ny)
    bevel = _min_width(0.018, n, 1.0, 0.2 / ny)

    rng = np.random.default_rng(1001)
    per_brick = rng.random((ny, nx, 3))
    top = 0.94 + 0.06 * per_brick[row, col, 0]
    grain = _fbm(u, v, base_cells=16, octaves=4, seed=1002)

    t = np.clip((d - mortar_half) / bevel, 0.0, 1.0)
    profile = np.sqrt(1.0 - (1.0 - t) ** 2)  # quarter-round bevel
    edge = 0.45  # the sharp riser out of the mortar
    brick_h = edge + (top - edge) * profile - 0.03 * grain
    in_mortar = d < mortar_half
    height = np.where(in_mortar, 0.04 * grain, brick_h)

    base = np.array([0.62, 0.28, 0.20])
    tone = 0.80 + 0.35 * per_brick[row, col, 1]
    hue = np.stack(
        [np.ones_like(tone), 0.9 + 0.2 * per_brick[row, col, 2], np.ones_like(tone)],
        axis=-1,
    )
    brick_rgb = base * hue * tone[..., None]
    # Darker bevels read as ambient occlusion and keep colour edges on the
    # geometric edges.
    brick_rgb = brick_rgb * (0.80 + 0.20 * profile + 0.10 * (grain - 0.5))[..., None]
    mortar_rgb = np.array([0.20, 0.19, 0.18]) * (0.85 + 0.3 * grain)[..., None]
    rgb = np.where(in_mortar[..., None], mortar_rgb, brick_rgb)
    return _pattern("bricks", height, rgb)


def tiles(size: int = 256) -> Pattern:
    """Square tiles separated by grooves; each tile top is a slightly tilted
    plane at its own height."""
    n = _check_size(size)
    u, v = _grid(n)
    count = 4
    ix, iy, fx, fy = _cells(u, v, count, count)
    d = np.minimum(np.minimum(fx, 1 - fx), np.minimum(fy, 1 - fy)) / count
    groove_half = _min_width(0.008, n, 0.6, 0.1 / count)
    chamfer = _min_width(0.006, n, 1.0, 0.1 / count)

    rng = np.random.default_rng(2001)
    per_tile = rng.random((count, count, 4))
    # base in [0.80, 0.92] plus a tilt of at most +-0.04 per axis keeps tops
    # within [0.72, 1] without clipping flattening any of them.
    base = 0.80 + 0.12 * per_tile[iy, ix, 0]
    tilt_u = (per_tile[iy, ix, 1] - 0.5) * 0.16
    tilt_v = (per_tile[iy, ix, 2] - 0.5) * 0.16
    plane = base + tilt_u * (fx - 0.5) + tilt_v * (fy - 0.5)
    floor_h = 0.06
    t = np.clip((d - groove_half) / chamfer, 0.0, 1.0)
    height = floor_h + (plane - floor_h) * t

    palette = np.array(
        [
            [0.86, 0.82, 0.72],  # cream
            [0.52, 0.66, 0.78],  # blue
            [0.74, 0.52, 0.40],  # terracotta
            [0.62, 0.73, 0.56],  # green
        ]
    )
    pick = np.minimum((per_tile[iy, ix, 3] * len(palette)).astype(np.int64), 3)
    tile_rgb = palette[pick] * (0.92 + 0.5 * (plane - 0.86))[..., None]
    grout = np.array([0.17, 0.17, 0.17])
    rgb = _mix(grout, tile_rgb, t)
    return _pattern("tiles", height, rgb)


def bumps(size: int = 256) -> Pattern:
    """A 4x4 grid of hemispheres, H = sqrt(1 - r^2), on a base at H = 0."""
    n = _check_size(size)
    u, v = _grid(n)
    count = 4
    _, _, fx, fy = _cells(u, v, count, count)
    radius = 0.42  # in cell units: leaves a flat floor between the domes
    r2 = ((fx - 0.5) ** 2 + (fy - 0.5) ** 2) / radius**2
    height = np.sqrt(np.maximum(0.0, 1.0 - r2))

    floor_rgb = np.array([0.24, 0.29, 0.37])
    dome_rgb = np.array([0.88, 0.72, 0.36])
    on_dome = _smoothstep(0.0, 0.12, height)
    rgb = _mix(floor_rgb, dome_rgb, on_dome) * (0.75 + 0.25 * height)[..., None]
    return _pattern("bumps", height, rgb)


def noise(size: int = 256) -> Pattern:
    """Smooth fBm value noise (4 octaves from a 4x4 lattice, so the finest
    lattice cell is 8 texels at size 256), normalised to [0, 1], with a
    terrain-like colour ramp."""
    n = _check_size(size)
    u, v = _grid(n)
    height = _fbm(u, v, base_cells=4, octaves=4, seed=4001)
    stops = np.array([0.0, 0.35, 0.7, 1.0])
    colours = np.array(
        [
            [0.16, 0.20, 0.30],
            [0.36, 0.40, 0.30],
            [0.58, 0.50, 0.38],
            [0.90, 0.88, 0.82],
        ]
    )
    rgb = np.stack([np.interp(height, stops, colours[:, c]) for c in range(3)], axis=-1)
    return _pattern("noise", height, rgb)


def steps(size: int = 256) -> Pattern:
    """Sharp terraces with 6 levels (0, 0.2, ..., 1): a 2x2 checker of
    stepped square pyramids and stepped round cones."""
    n = _check_size(size)
    u, v = _grid(n)
    count = 2
    ix, iy, fx, fy = _cells(u, v, count, count)
    dx = np.abs(fx - 0.5) * 2
    dy = np.abs(fy - 0.5) * 2
    square = np.maximum(dx, dy)
    round_ = np.minimum(np.sqrt(dx * dx + dy * dy), 1.0)
    dist = np.where((ix + iy) % 2 == 0, square, round_)
    levels = 6
    # Every cell's outer ring is level 0, so cells meet (and tile) at H = 0.
    level = np.minimum(np.floor((1.0 - dist) * levels), levels - 1)
    height = level / (levels - 1)

    palette = np.array(
        [
            [0.14, 0.16, 0.28],
            [0.22, 0.30, 0.46],
            [0.26, 0.48, 0.52],
            [0.45, 0.62, 0.42],
            [0.75, 0.72, 0.38],
            [0.95, 0.88, 0.62],
        ]
    )
    rgb = palette[level.astype(np.int64)]
    return _pattern("steps", height, rgb)


def rivets(size: int = 256) -> Pattern:
    """Riveted metal panels: a flat plate at H = 0.5 cut by recessed grooves
    (panel seams and an inset square per panel, floor at 0.15), with rows of
    small domes a few texels across rising to H = 1."""
    # The plate sits at 0.5 rather than 1: a dome must rise above the plate,
    # and nothing can rise above H = 1 (the polygon).
    n = _check_size(size)
    u, v = _grid(n)
    plate, floor_h = 0.5, 0.15
    panels = 2
    pu = (u * panels) % 1.0  # panel-local coordinates in [0, 1)
    pv = (v * panels) % 1.0
    panel = 1.0 / panels
    groove_half = _min_width(0.006, n, 0.6, 0.01)
    chamfer = _min_width(0.004, n, 0.75, 0.01)

    seam = np.minimum(np.minimum(pu, 1 - pu), np.minimum(pv, 1 - pv)) * panel
    inset_at = panel * (0.5 - 1.0 / 8.0)  # 1/16 uv inside the seam
    cheb = np.maximum(np.abs(pu - 0.5), np.abs(pv - 0.5)) * panel
    inset = np.abs(cheb - inset_at)
    groove_d = np.minimum(seam, inset)
    t = np.clip((groove_d - groove_half) / chamfer, 0.0, 1.0)
    height = floor_h + (plate - floor_h) * t

    # Rivets at the centres of a 1/16 uv lattice, in the band between the seam
    # and the inset groove: the ring of lattice cells next to each seam.
    lattice = 16
    per_panel = lattice // panels
    cu, cv, fu, fv = _cells(u, v, lattice, lattice)
    lu = cu % per_panel
    lv = cv % per_panel
    ring = (lu == 0) | (lu == per_panel - 1) | (lv == 0) | (lv == per_panel - 1)
    radius = _min_width(0.009, n, 1.6, 0.4 / lattice)
    r2 = ((fu - 0.5) ** 2 + (fv - 0.5) ** 2) / (lattice * radius) ** 2
    dome = np.where(ring, np.sqrt(np.maximum(0.0, 1.0 - r2)), 0.0)
    on_rivet = dome > 0
    height = np.where(on_rivet, plate + (1.0 - plate) * dome, height)

    brushed = _fbm(u, v, base_cells=8, octaves=3, seed=6001)
    metal = np.array([0.55, 0.57, 0.60]) * (0.9 + 0.15 * brushed)[..., None]
    groove_rgb = np.array([0.13, 0.13, 0.14])
    rgb = _mix(groove_rgb, metal, t)
    rivet_rgb = np.array([0.82, 0.76, 0.60]) * (0.8 + 0.2 * dome)[..., None]
    rgb = np.where(on_rivet[..., None], rivet_rgb, rgb)
    return _pattern("rivets", height, rgb)


def flat(size: int = 256) -> Pattern:
    """H = 1 everywhere with an 8x8 checker albedo; light squares carry a red
    ramp along u and a blue ramp along v so flips and transposes show."""
    n = _check_size(size)
    u, v = _grid(n)
    count = 8
    ix, iy, _, _ = _cells(u, v, count, count)
    light = ((ix + iy) % 2 == 0)[..., None]
    light_rgb = np.stack(
        np.broadcast_arrays(0.55 + 0.06 * ix, np.full_like(ix, 0.85, dtype=np.float64), 0.55 + 0.06 * iy),
        axis=-1,
    )
    dark_rgb = np.array([0.12, 0.14, 0.20])
    rgb = np.where(light, light_rgb, dark_rgb)
    height = np.ones((n, n), dtype=np.float32)
    return _pattern("flat", height, rgb)


# --------------------------------------------------------------------------
# registry: the single list of patterns, in presentation order

_REGISTRY: tuple[tuple[str, Callable[[int], Pattern], str], ...] = (
    ("bricks", bricks, "running-bond bricks with mortar grooves and bevelled edges"),
    ("tiles", tiles, "square tiles with grooves, each top tilted at its own height"),
    ("bumps", bumps, "grid of smooth hemispheres on a flat base"),
    ("noise", noise, "smooth fBm value noise, normalised to [0, 1]"),
    ("steps", steps, "sharp 6-level terraces (square and round stepped pyramids)"),
    ("rivets", rivets, "small thin domes on a grooved metal plate"),
    ("flat", flat, "H = 1 everywhere with a checker albedo (plain texture mapping)"),
)

PATTERNS: dict[str, Callable[[int], Pattern]] = {name: fn for name, fn, _ in _REGISTRY}
PATTERN_DESCRIPTIONS: dict[str, str] = {name: text for name, _, text in _REGISTRY}


def pattern_names() -> list[str]:
    """The registered pattern names, in registry order."""
    return list(PATTERNS)


def make_pattern(name: str, size: int = 256) -> Pattern:
    """Build the pattern called ``name`` at ``size`` x ``size`` texels.

    Raises ParameterError for an unknown name (listing the valid ones) and for
    a size outside [8, 8192].
    """
    return PATTERNS[check_pattern_name(name)](_check_size(size))


def check_pattern_name(name: str) -> str:
    """``name`` if it is a pattern, else a ParameterError listing the valid ones."""
    if not isinstance(name, str) or name not in PATTERNS:
        raise ParameterError(f"unknown pattern {name!r}: choose one of {', '.join(PATTERNS)}")
    return name
