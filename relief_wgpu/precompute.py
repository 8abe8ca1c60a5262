"""Maps derived from the height field on the GPU by compute kernels in ``wgsl/``, each with
the small numpy reference its test compares against.

* ``surface_maps.wgsl``: the normal map and the offset map (course: "Normal Displacement Storage").
"""

from __future__ import annotations

import numpy as np

from .compute import ComputeKernel, storage_texture, uniform_words, workgroups
from .gpu import Gpu

WORKGROUP = 8


def _normals_reference(height: np.ndarray, scale: float, wrap: bool) -> np.ndarray:
    h = height.astype(np.float64)
    rows, cols = h.shape
    mode = "wrap" if wrap else "edge"
    padded = np.pad(h, 1, mode=mode)
    dh_du = (padded[1:-1, 2:] - padded[1:-1, :-2]) * 0.5 * cols
    dh_dv = (padded[2:, 1:-1] - padded[:-2, 1:-1]) * 0.5 * rows
    n = np.stack([-scale * dh_du, -scale * dh_dv, np.ones_like(h)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


MAP_FORMAT = "rgba16float"


def normal_map_reference(height: np.ndarray, scale: float, wrap: bool) -> np.ndarray:
    """numpy reference of the normal map: (H, W, 4) float32, rgb = n * 0.5 + 0.5, a = 1."""
    n = _normals_reference(height, scale, wrap)
    return np.concatenate([n * 0.5 + 0.5, np.ones((*height.shape, 1))], axis=-1).astype(np.float32)


def offset_map_reference(height: np.ndarray, scale: float, wrap: bool) -> np.ndarray:
    """numpy reference of the offset map: (H, W, 4) float32, rg = n.xy * 0.5 + 0.5, b = 0, a = 1."""
    n = _normals_reference(height, scale, wrap)
    out = np.zeros((*height.shape, 4), np.float32)
    out[..., :2] = n[..., :2] * 0.5 + 0.5
    out[..., 3] = 1.0
    return out


class SurfaceMaps:
    """The compiled ``surface_maps.wgsl`` kernel of one device."""

    def __init__(self, gpu: Gpu) -> None:
        self.gpu = gpu
        self.kernel = ComputeKernel(gpu, "surface_maps.wgsl", [
            ("uniform",), ("texture", "unfilterable-float", "2d"),
            ("storage", MAP_FORMAT, "2d"), ("storage", MAP_FORMAT, "2d"),
        ])

    def run(self, height_texture: object, scale: float, wrap: bool) -> tuple[object, object]:
        """(normal map, offset map) textures (rgba16float) of ``height_texture``'s size."""
        width, rows = height_texture.size[:2]
        normal, offset = (storage_texture(self.gpu, (width, rows, 1), MAP_FORMAT, label)
                          for label in ("normal map", "offset map"))
        self.kernel.run([
            uniform_words(self.gpu, [float(scale), int(wrap), 0, 0]),
            height_texture.create_view(base_mip_level=0, mip_level_count=1),
            normal.create_view(),
            offset.create_view(),
        ], workgroups((width, rows), (WORKGROUP, WORKGROUP)))
        return normal, offset


# -- max-mip pyramid and cone map ------------------------------------------------------------

MAX_CONE_RATIO = 0.25  # uv of cone radius per unit of H where nothing is higher: 64 texels at 256²


def footprint_max_reference(height: np.ndarray, wrap: bool) -> np.ndarray:
    """numpy reference of footprint_max.wgsl (unpadded): the bilinear surface's max per texel footprint."""
    h = height.astype(np.float64)
    padded = np.pad(h, 1, mode="wrap" if wrap else "edge")
    rows, cols = h.shape

    def at(dy: int, dx: int) -> np.ndarray:
        return padded[1 + dy : 1 + dy + rows, 1 + dx : 1 + dx + cols]

    m = h.copy()
    for dy in (-1, 1):
        for dx in (-1, 1):
            m = np.maximum(m, np.maximum(0.5 * (h + at(0, dx)), 0.5 * (h + at(dy, 0))))
            m = np.maximum(m, 0.25 * (h + at(0, dx) + at(dy, 0) + at(dy, dx)))
    return m


def maxmip_size(width: int, rows: int) -> int:
    """Side of the power-of-two square the max-mip is padded to."""
    return 1 << int(np.ceil(np.log2(max(width, rows, 1))))


def maxmip_reference(height: np.ndarray, wrap: bool) -> list[np.ndarray]:
    """numpy reference of the max-mip levels (padded with 1.0 to a power-of-two square)."""
    side = maxmip_size(height.shape[1], height.shape[0])
    level = np.ones((side, side))
    level[: height.shape[0], : height.shape[1]] = footprint_max_reference(height, wrap)
    levels = [level]
    while levels[-1].shape[0] > 1:
        f = levels[-1]
        levels.append(np.maximum(np.maximum(f[0::2, 0::2], f[1::2, 0::2]), np.maximum(f[0::2, 1::2], f[1::2, 1::2])))
    return levels


def cone_map_reference(height: np.ndarray, wrap: bool, max_ratio: float = MAX_CONE_RATIO) -> np.ndarray:
    """Brute-force (Θ(N⁴)) exact cone map of cone_map.wgsl's definition: (H, W, 3) = (ratio, apex, max)."""
    m = footprint_max_reference(height, wrap)
    rows, cols = m.shape
    padded = np.pad(m, 1, mode="wrap" if wrap else "edge")
    apex = np.max([padded[1 + dy : 1 + dy + rows, 1 + dx : 1 + dx + cols] for dy in (-1, 0, 1) for dx in (-1, 0, 1)],
                  axis=0)
    jj, ii = np.mgrid[0:rows, 0:cols]
    ratio = np.full(m.shape, max_ratio)
    for y in range(rows):
        for x in range(cols):
            dx, dy = np.abs(ii - x), np.abs(jj - y)
            if wrap:
                dx, dy = np.minimum(dx, cols - dx), np.minimum(dy, rows - dy)
            gap = np.hypot(np.maximum(dx - 1, 0) / cols, np.maximum(dy - 1, 0) / rows)
            higher = (m > apex[y, x]) & (np.maximum(dx, dy) >= 2)
            if higher.any():
                ratio[y, x] = min(max_ratio, float(np.min(gap[higher] / (m[higher] - apex[y, x]))))
    return np.stack([ratio, apex, m], axis=-1)


class ConeMaps:
    """The footprint-max, max-mip and cone-map kernels of one device."""

    def __init__(self, gpu: Gpu) -> None:
        self.gpu = gpu
        texture = ("texture", "unfilterable-float", "2d")
        r32, rgba32 = ("storage", "r32float", "2d"), ("storage", "rgba32float", "2d")
        self.footprint = ComputeKernel(gpu, "footprint_max.wgsl", [("uniform",), texture, r32])
        self.reduce = ComputeKernel(gpu, "maxmip_reduce.wgsl", [texture, r32])
        self.cones = ComputeKernel(gpu, "cone_map.wgsl", [("uniform",), texture, rgba32])

    def run(self, height_texture: object, wrap: bool, max_ratio: float = MAX_CONE_RATIO) -> tuple[object, object]:
        """(max-mip: r32float power-of-two square, all levels; cone map: rgba32float (ratio, apex, max))."""
        width, rows = height_texture.size[:2]
        side = maxmip_size(width, rows)
        levels = int(np.log2(side)) + 1
        maxmip = storage_texture(self.gpu, (side, side, 1), "r32float", "max-mip", mip_levels=levels)
        cones = storage_texture(self.gpu, (width, rows, 1), "rgba32float", "cone map")

        def level(k: int) -> object:
            return maxmip.create_view(base_mip_level=k, mip_level_count=1)

        local = (WORKGROUP, WORKGROUP)
        encoder = self.gpu.device.create_command_encoder()
        self.footprint.dispatch(encoder, [
            uniform_words(self.gpu, [int(wrap), 0, 0, 0]),
            height_texture.create_view(base_mip_level=0, mip_level_count=1),
            level(0),
        ], workgroups((side, side), local))
        for k in range(1, levels):
            self.reduce.dispatch(encoder, [level(k - 1), level(k)], workgroups((side >> k, side >> k), local))
        self.cones.dispatch(encoder, [
            uniform_words(self.gpu, [float(max_ratio), levels, int(wrap), 0]),
            maxmip.create_view(),
            cones.create_view(),
        ], workgroups((width, rows), local))
        self.gpu.device.queue.submit([encoder.finish()])
        return maxmip, cones


# -- window max-mip ----------------------------------------------------------------------------

def _window_cells(m: np.ndarray, k: int, shape: tuple[int, int], wrap: bool, dx: int, dy: int) -> np.ndarray:
    """Level-``k`` max-mip ``m`` at every cell + (dx, dy), addressed as window_max.wgsl's cell_max does."""
    rows, cols = shape
    n = m.shape[0]
    y, x = np.mgrid[0:n, 0:n]
    x, y = x + dx, y + dy
    if not wrap:
        return m[np.clip(y, 0, (rows - 1) >> k), np.clip(x, 0, (cols - 1) >> k)]
    if k == 0:
        return m[y % rows, x % cols]
    if rows == cols == n << k:   # a power-of-two square: its cells wrap
        return m[y % n, x % n]
    off = (x < 0) | (y < 0) | ((x << k) >= cols) | ((y << k) >= rows)
    return np.where(off, np.inf, m[np.clip(y, 0, n - 1), np.clip(x, 0, n - 1)])


def window_max_reference(height: np.ndarray, wrap: bool) -> list[np.ndarray]:
    """numpy reference of window_max.wgsl, all levels: (side_k, side_k, 4), the max over each cell
    and its neighbours toward (+x +y, -x +y, +x -y, -x -y)."""
    levels = maxmip_reference(height, wrap)
    top = levels[-1][0, 0]
    out = []
    for k, m in enumerate(levels):
        quadrants = [np.max([_window_cells(m, k, height.shape, wrap, ex, ey) for ex, ey in
                             ((0, 0), (sx, 0), (0, sy), (sx, sy))], axis=0)
                     for sx, sy in ((1, 1), (-1, 1), (1, -1), (-1, -1))]
        out.append(np.minimum(np.stack(quadrants, axis=-1), top))   # off a tile: the whole map's maximum
    return out


class WindowMaxMaps:
    """The window_max.wgsl kernel of one device (it reads a max-mip made by :class:`ConeMaps`)."""

    def __init__(self, gpu: Gpu) -> None:
        self.gpu = gpu
        self.kernel = ComputeKernel(gpu, "window_max.wgsl", [
            ("uniform",), ("texture", "unfilterable-float", "2d"), ("storage", "rgba32float", "2d"),
        ])

    def run(self, maxmip: object, size: tuple[int, int], wrap: bool) -> object:
        """The rgba32float window max-mip, the max-mip's size and levels, of a ``size`` (W, H) map."""
        side, levels = maxmip.size[0], maxmip.mip_level_count
        window = storage_texture(self.gpu, (side, side, 1), "rgba32float", "window max-mip", mip_levels=levels)
        encoder = self.gpu.device.create_command_encoder()
        for k in range(levels):
            self.kernel.dispatch(encoder, [
                uniform_words(self.gpu, [int(wrap), k, size[0], size[1]]),
                maxmip.create_view(),
                window.create_view(base_mip_level=k, mip_level_count=1),
            ], workgroups((side >> k, side >> k), (WORKGROUP, WORKGROUP)))
        self.gpu.device.queue.submit([encoder.finish()])
        return window


# -- patch map ---------------------------------------------------------------------------------

def patch_corners_reference(height: np.ndarray, wrap: bool) -> np.ndarray:
    """numpy reference of patch_corners.wgsl: (H + 1, W + 1, 4), texel q the corners of patch q - 1."""
    padded = np.pad(height.astype(np.float32), 1, mode="wrap" if wrap else "edge")
    return np.stack([padded[:-1, :-1], padded[:-1, 1:], padded[1:, :-1], padded[1:, 1:]], axis=-1)


class PatchMaps:
    """The patch_corners.wgsl kernel of one device."""

    def __init__(self, gpu: Gpu) -> None:
        self.gpu = gpu
        self.kernel = ComputeKernel(gpu, "patch_corners.wgsl", [
            ("uniform",), ("texture", "unfilterable-float", "2d"), ("storage", "rgba32float", "2d"),
        ])

    def run(self, height_texture: object, wrap: bool) -> object:
        """The (W + 1) x (H + 1) rgba32float patch map of ``height_texture``."""
        width, rows = height_texture.size[:2]
        patches = storage_texture(self.gpu, (width + 1, rows + 1, 1), "rgba32float", "patch map")
        self.kernel.run([
            uniform_words(self.gpu, [int(wrap), 0, 0, 0]),
            height_texture.create_view(base_mip_level=0, mip_level_count=1),
            patches.create_view(),
        ], workgroups((width + 1, rows + 1), (WORKGROUP, WORKGROUP)))
        return patches


# -- distance map ------------------------------------------------------------------------------

def distance_map_reference(height: np.ndarray, scale: float, slices: int, wrap: bool) -> np.ndarray:
    """Brute-force numpy reference of distance_map.wgsl's bound, exact over all columns: (slices, H, W)."""
    m = footprint_max_reference(height, wrap)
    rows, cols = m.shape
    tops = (1.0 - m).ravel()
    jj, ii = np.mgrid[0:rows, 0:cols]
    jj, ii = jj.ravel(), ii.ravel()
    out = np.zeros((slices, rows, cols))
    for y in range(rows):
        for x in range(cols):
            dx, dy = np.abs(ii - x), np.abs(jj - y)
            if wrap:
                dx, dy = np.minimum(dx, cols - dx), np.minimum(dy, rows - dy)
            gx, gy = np.maximum(dx - 1, 0) / cols, np.maximum(dy - 1, 0) / rows
            for k in range(slices):
                bottom = (k + 1) / slices
                gz = np.maximum(tops - bottom, 0.0) * scale
                floor = max(1.0 - bottom, 0.0) * scale
                out[k, y, x] = min(floor, float(np.min(np.sqrt(gx**2 + gy**2 + gz**2))))
    return out


class DistanceMaps:
    """The distance_map.wgsl kernel of one device (it reads a max-mip made by :class:`ConeMaps`)."""

    def __init__(self, gpu: Gpu) -> None:
        self.gpu = gpu
        self.kernel = ComputeKernel(gpu, "distance_map.wgsl", [
            ("uniform",), ("texture", "unfilterable-float", "2d"), ("storage", "r32float", "3d"),
        ])

    def run(self, maxmip: object, size: tuple[int, int], scale: float, slices: int, wrap: bool) -> object:
        """The (W, H, slices) r32float distance map for depth ``scale`` (texture-uv units per slab)."""
        width, rows = size
        volume = storage_texture(self.gpu, (width, rows, slices), "r32float", "distance map", dimension="3d")
        self.kernel.run([
            uniform_words(self.gpu, [float(scale), maxmip.mip_level_count, int(wrap), 0]),
            maxmip.create_view(),
            volume.create_view(),
        ], workgroups((width, rows, slices), (4, 4, 4)))
        return volume


# -- relaxed cone map ---------------------------------------------------------------------------

RELAXED_DIRECTIONS = 32
MAX_RELAXED_RATIO = 0.5  # uv per unit of H: a relaxed cone may be wider than a safe one


def relaxed_cone_reference(height: np.ndarray, wrap: bool, directions: int = RELAXED_DIRECTIONS,
                           max_ratio: float = MAX_RELAXED_RATIO) -> np.ndarray:
    """numpy reference of relaxed_cone_map.wgsl's sampled construction, all texels at once: (H, W)."""
    from .reference import bilinear as bilinear_uv

    rows, cols = height.shape
    texel = 1.0 / max(rows, cols)
    step = 0.5
    padded = np.pad(height.astype(np.float64), 1, mode="wrap")

    def depth(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        if wrap:  # sample a one-texel wrapped border so bilinear mixes across the seam
            x, y = np.mod(x - 0.5, cols) + 0.5, np.mod(y - 0.5, rows) + 0.5
            return 1.0 - bilinear_uv(padded, (x + 1) / (cols + 2), (y + 1) / (rows + 2))
        return 1.0 - bilinear_uv(height, x / cols, y / rows)

    yy, xx = np.mgrid[0:rows, 0:cols]
    cx, cy = xx + 0.5, yy + 0.5
    apex = 1.0 - height.astype(np.float64)
    ratio = np.full(height.shape, max_ratio)
    for angle in 2 * np.pi * (np.arange(directions) + 0.5) / directions:
        dx, dy = np.cos(angle), np.sin(angle)
        behind = depth(cx, cy)
        here = depth(cx + step * dx, cy + step * dy)
        active = np.ones(height.shape, bool)
        k = 1
        while True:
            r = k * step
            x, y = cx + r * dx, cy + r * dy
            active &= r * texel < ratio * apex
            if not wrap:
                active &= (x >= 0) & (y >= 0) & (x <= cols) & (y <= rows)
            if not active.any():
                break
            ahead = depth(x + step * dx, y + step * dy)
            leaves = active & (here < apex) & ((ahead - behind) / (2 * step) > here / r)
            ratio = np.where(leaves, np.minimum(ratio, r * texel / np.maximum(apex - here, 1e-300)), ratio)
            behind, here = here, ahead
            k += 1
    return ratio


class RelaxedConeMaps:
    """The relaxed_cone_map.wgsl kernel of one device."""

    def __init__(self, gpu: Gpu) -> None:
        self.gpu = gpu
        self.kernel = ComputeKernel(gpu, "relaxed_cone_map.wgsl", [
            ("uniform",), ("texture", "float", "2d"), ("storage", "rg32float", "2d"), ("sampler",),
        ])
        mode = {False: "clamp-to-edge", True: "repeat"}
        self.samplers = {
            wrap: gpu.device.create_sampler(address_mode_u=mode[wrap], address_mode_v=mode[wrap],
                                            mag_filter="linear", min_filter="linear")
            for wrap in (False, True)
        }

    def run(self, height_texture: object, wrap: bool, directions: int = RELAXED_DIRECTIONS,
            max_ratio: float = MAX_RELAXED_RATIO) -> object:
        """The relaxed cone map: rg32float (H, ratio), the height map's size."""
        width, rows = height_texture.size[:2]
        cones = storage_texture(self.gpu, (width, rows, 1), "rg32float", "relaxed cones")
        self.kernel.run([
            uniform_words(self.gpu, [float(max_ratio), directions, int(wrap), 0]),
            height_texture.create_view(base_mip_level=0, mip_level_count=1),
            cones.create_view(),
            self.samplers[wrap],
        ], workgroups((width, rows), (WORKGROUP, WORKGROUP)))
        return cones
