"""Ground truth: a CPU ray caster of the exact relief surface of DESIGN §3 on the standard plane.

The surface is P(u, v) = (u − 0.5, −s·(1 − H(u, v)), v − 0.5) with H bilinear (texel centres at
((i + 0.5)/W, (j + 0.5)/H), clamp-to-edge). A camera ray enters the relief where it crosses the
polygon (y = 0) inside the tile; from there it is marched in steps of at most ``step_texels``
texels of uv travel until it first falls below the surface, and the bracketing interval is then
bisected to float64 precision. A step is cut where the ray crosses a patch border (one texel at
most: a border per axis), and along each piece the ray's height above the bilinear patch is a
quadratic, known exactly from three samples: the first piece whose quadratic reaches the surface
holds the first hit, so no crossing is missed however thin (an earlier version sampled the step
ends only, and a ray dipping below a crest between two samples, 0.015-0.09 texel long, was
counted a miss or a later hit: error charged to exact tracers). A ray that leaves the tile before
hitting misses, as on the GPU.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .camera import Camera

# A ray point this close above the surface (world units) touches it.
TOUCH = 1e-12


@dataclass(frozen=True)
class ReferenceHits:
    """Per-pixel results in the layout of the aux buffers: NaN where the ray misses."""

    uv: np.ndarray      # (H, W, 2) float32
    depth: np.ndarray   # (H, W) float32, Euclidean distance from the eye
    point: np.ndarray   # (H, W, 3) float64 world-space hit points


def bilinear(height: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """H at (u, v) with texel centres at (i + 0.5)/W and clamp-to-edge, as the GPU samples it."""
    rows, cols = height.shape
    x = np.clip(u * cols - 0.5, 0.0, cols - 1.0)
    y = np.clip(v * rows - 0.5, 0.0, rows - 1.0)
    x0 = np.minimum(np.floor(x).astype(np.int64), cols - 2) if cols > 1 else np.zeros_like(x, np.int64)
    y0 = np.minimum(np.floor(y).astype(np.int64), rows - 2) if rows > 1 else np.zeros_like(y, np.int64)
    x1, y1 = np.minimum(x0 + 1, cols - 1), np.minimum(y0 + 1, rows - 1)
    fx, fy = x - x0, y - y0
    top = height[y0, x0] * (1 - fx) + height[y0, x1] * fx
    bottom = height[y1, x0] * (1 - fx) + height[y1, x1] * fx
    return top * (1 - fy) + bottom * fy


def _first_dip(a: np.ndarray, b: np.ndarray, fa: np.ndarray, fm: np.ndarray,
               fb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Whether the ray reaches the surface along [a, b], a piece within one patch on which the gap
    is a quadratic (fa, fm, fb at a, the middle and b), and where a bracket from a (above) ends on
    or below it with one crossing between: its lowest point where it is convex, else b."""
    curve, slope = 2.0 * fa - 4.0 * fm + 2.0 * fb, -3.0 * fa + 4.0 * fm - fb   # f(s) = fa + slope s + curve s^2
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(curve > 0, np.clip(-slope / (2.0 * curve), 0.0, 1.0), 1.0)
    lowest = fa + slope * vertex + curve * vertex ** 2
    return (lowest <= TOUCH) & (b > a), a + vertex * (b - a)


def _border(x0: np.ndarray, x1: np.ndarray, t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """Where between t0 and t1 the texel coordinate going from x0 to x1 crosses an integer (a
    patch border; one at most), else t0."""
    k = np.maximum(np.floor(x0), np.floor(x1))
    crosses = np.floor(x0) != np.floor(x1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(crosses, t0 + (k - x0) / (x1 - x0) * (t1 - t0), t0)


def trace(
    height: np.ndarray, depth_scale: float, camera: Camera, step_texels: float = 0.5, bisections: int = 40
) -> ReferenceHits:
    """First hit of every camera ray with the relief surface of ``height`` on the standard plane
    (``step_texels`` at most 1: a step crosses one patch border per axis at most)."""
    if not 0 < step_texels <= 1:
        raise ValueError(f"step_texels must be in (0, 1] (got {step_texels})")
    h = np.asarray(height, np.float64)
    texels = max(h.shape)
    origin, dirs = camera.rays()
    shape = dirs.shape[:2]
    d = dirs.reshape(-1, 3)
    uv_out = np.full((d.shape[0], 2), np.nan)
    point_out = np.full((d.shape[0], 3), np.nan)

    def gap(t: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Ray height minus surface height (> 0: above the surface)."""
        p = origin + t[:, None] * d[rows]
        return p[:, 1] + depth_scale * (1.0 - bilinear(h, p[:, 0] + 0.5, p[:, 2] + 0.5))

    def inside(t: np.ndarray, rows: np.ndarray) -> np.ndarray:
        p = origin + t[:, None] * d[rows]
        return (np.abs(p[:, 0]) <= 0.5) & (np.abs(p[:, 2]) <= 0.5)

    down = d[:, 1] < 0
    rows = np.nonzero(down)[0]
    t_top = -origin[1] / d[rows, 1]
    keep = (t_top > 0) & inside(t_top, rows)
    rows, t_top = rows[keep], t_top[keep]
    t_bottom = (-depth_scale - origin[1]) / d[rows, 1]
    # Steps sized so that uv moves at most step_texels texels per step.
    uv_length = (t_bottom - t_top) * np.hypot(d[rows, 0], d[rows, 2])
    n_steps = np.maximum(np.ceil(uv_length * texels / step_texels).astype(np.int64), 1)
    dt = (t_bottom - t_top) / n_steps

    active = np.arange(rows.size)
    t_prev = t_top.copy()
    lo = np.full(rows.size, np.nan)
    hi = np.full(rows.size, np.nan)
    # H = 1 at the entry point: a hit on the polygon itself (the tolerance absorbs the rounding
    # of the entry point's y, which is zero only in exact arithmetic).
    at_top = gap(t_top, rows) <= TOUCH
    lo[at_top] = hi[at_top] = t_top[at_top]
    active = active[~at_top]
    rows_h, cols_h = h.shape
    k = 0
    while active.size:
        k += 1
        t0, t = t_prev[active], t_top[active] + k * dt[active]
        r = rows[active]
        p0, p1 = origin + t0[:, None] * d[r], origin + t[:, None] * d[r]
        splits = np.sort(np.stack([t0, _border((p0[:, 0] + 0.5) * cols_h - 0.5, (p1[:, 0] + 0.5) * cols_h - 0.5, t0, t),
                                   _border((p0[:, 2] + 0.5) * rows_h - 0.5, (p1[:, 2] + 0.5) * rows_h - 0.5, t0, t),
                                   t]), axis=0)
        below = np.zeros(active.size, bool)
        start, end = np.full(active.size, np.nan), np.full(active.size, np.nan)
        at = [gap(t_split, r) for t_split in splits]   # the pieces' ends, each shared by two pieces
        for (a, b), (fa, fb) in zip(itertools.pairwise(splits), itertools.pairwise(at), strict=True):
            # the step's pieces, one patch each, in order
            dips, bracket_end = _first_dip(a, b, fa, gap(0.5 * (a + b), r), fb)
            first = dips & ~below
            start[first], end[first] = a[first], bracket_end[first]
            below |= dips
        # A ray that leaves the tile above the surface never comes back: a miss. One that meets
        # it in a step that ends outside crossed in between; bisection tells where.
        left = ~below & ~inside(t, r)
        hit = active[below]
        lo[hit], hi[hit] = start[below], end[below]
        t_prev[active] = t
        done = below | left | (k >= n_steps[active])
        active = active[~done]

    found = ~np.isnan(hi)
    idx = np.nonzero(found)[0]
    a, b, r = lo[idx], hi[idx], rows[idx]
    for _ in range(bisections):
        m = 0.5 * (a + b)
        above = gap(m, r) > TOUCH
        a = np.where(above, m, a)
        b = np.where(above, b, m)
    p = origin + b[:, None] * d[r]
    in_tile = (np.abs(p[:, 0]) <= 0.5) & (np.abs(p[:, 2]) <= 0.5)
    p, r = p[in_tile], r[in_tile]
    point_out[r] = p
    uv_out[r] = np.stack([p[:, 0] + 0.5, p[:, 2] + 0.5], axis=-1)
    depth = np.linalg.norm(point_out - origin, axis=-1)
    return ReferenceHits(
        uv=uv_out.reshape(*shape, 2).astype(np.float32),
        depth=depth.reshape(shape).astype(np.float32),
        point=point_out.reshape(*shape, 3),
    )
