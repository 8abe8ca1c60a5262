"""Maps derived from the height field on the GPU by compute kernels in ``wgsl/``, each with
the small numpy reference its test compares against.

* ``surface_maps.wgsl``: the normal map and the offset map (course: "Normal Displacement Storage").
"""

from __future__ import annotations

import numpy as np

from .gpu import Gpu
from .shaders import create_wgsl_module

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
        import wgpu

        self.gpu = gpu
        device = gpu.device
        self.layout = device.create_bind_group_layout(
            entries=[
                {"binding": 0, "visibility": wgpu.ShaderStage.COMPUTE, "buffer": {"type": "uniform"}},
                {"binding": 1, "visibility": wgpu.ShaderStage.COMPUTE,
                 "texture": {"sample_type": "unfilterable-float", "view_dimension": "2d"}},
                *[
                    {"binding": b, "visibility": wgpu.ShaderStage.COMPUTE,
                     "storage_texture": {"access": "write-only", "format": MAP_FORMAT, "view_dimension": "2d"}}
                    for b in (2, 3)
                ],
            ]
        )
        self.pipeline = device.create_compute_pipeline(
            layout=device.create_pipeline_layout(bind_group_layouts=[self.layout]),
            compute={"module": create_wgsl_module(device, "surface_maps.wgsl"), "entry_point": "main"},
            label="surface_maps",
        )

    def run(self, height_texture: object, scale: float, wrap: bool) -> tuple[object, object]:
        """(normal map, offset map) textures (rgba16float) of ``height_texture``'s size."""
        import wgpu

        device = self.gpu.device
        width, rows = height_texture.size[:2]
        usage = wgpu.TextureUsage.STORAGE_BINDING | wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_SRC
        normal, offset = (
            device.create_texture(size=(width, rows, 1), format=MAP_FORMAT, usage=usage, label=label)
            for label in ("normal map", "offset map")
        )
        params = np.zeros(4, np.uint32)
        params[0] = np.float32(scale).view(np.uint32)
        params[1] = 1 if wrap else 0
        buffer = device.create_buffer_with_data(data=params, usage=wgpu.BufferUsage.UNIFORM)
        group = device.create_bind_group(
            layout=self.layout,
            entries=[
                {"binding": 0, "resource": {"buffer": buffer, "offset": 0, "size": 16}},
                {"binding": 1, "resource": height_texture.create_view(base_mip_level=0, mip_level_count=1)},
                {"binding": 2, "resource": normal.create_view()},
                {"binding": 3, "resource": offset.create_view()},
            ],
        )
        encoder = device.create_command_encoder()
        cpass = encoder.begin_compute_pass()
        cpass.set_pipeline(self.pipeline)
        cpass.set_bind_group(0, group)
        cpass.dispatch_workgroups(-(-width // WORKGROUP), -(-rows // WORKGROUP), 1)
        cpass.end()
        device.queue.submit([encoder.finish()])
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
        import wgpu

        self.gpu = gpu
        device = gpu.device
        compute = wgpu.ShaderStage.COMPUTE

        def texture(binding: int) -> dict:
            return {"binding": binding, "visibility": compute,
                    "texture": {"sample_type": "unfilterable-float", "view_dimension": "2d"}}

        def storage(binding: int, fmt: str) -> dict:
            return {"binding": binding, "visibility": compute,
                    "storage_texture": {"access": "write-only", "format": fmt, "view_dimension": "2d"}}

        def uniform(binding: int) -> dict:
            return {"binding": binding, "visibility": compute, "buffer": {"type": "uniform"}}

        def pipeline(name: str, entries: list[dict]) -> tuple[object, object]:
            layout = device.create_bind_group_layout(entries=entries)
            pipe = device.create_compute_pipeline(
                layout=device.create_pipeline_layout(bind_group_layouts=[layout]),
                compute={"module": create_wgsl_module(device, f"{name}.wgsl"), "entry_point": "main"},
                label=name,
            )
            return layout, pipe

        self.footprint = pipeline("footprint_max", [uniform(0), texture(1), storage(2, "r32float")])
        self.reduce = pipeline("maxmip_reduce", [texture(0), storage(1, "r32float")])
        self.cones = pipeline("cone_map", [uniform(0), texture(1), storage(2, "rgba32float")])

    def _dispatch(self, encoder: object, stage: tuple[object, object], entries: list[dict], size: tuple[int, int]):
        layout, pipe = stage
        group = self.gpu.device.create_bind_group(layout=layout, entries=entries)
        cpass = encoder.begin_compute_pass()
        cpass.set_pipeline(pipe)
        cpass.set_bind_group(0, group)
        cpass.dispatch_workgroups(-(-size[0] // WORKGROUP), -(-size[1] // WORKGROUP), 1)
        cpass.end()

    def run(self, height_texture: object, wrap: bool, max_ratio: float = MAX_CONE_RATIO) -> tuple[object, object]:
        """(max-mip: r32float power-of-two square, all levels; cone map: rgba32float (ratio, apex, max))."""
        import wgpu

        device = self.gpu.device
        width, rows = height_texture.size[:2]
        side = maxmip_size(width, rows)
        levels = int(np.log2(side)) + 1
        usage = wgpu.TextureUsage.STORAGE_BINDING | wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_SRC
        maxmip = device.create_texture(size=(side, side, 1), format="r32float", mip_level_count=levels, usage=usage,
                                       label="max-mip")
        cones = device.create_texture(size=(width, rows, 1), format="rgba32float", usage=usage, label="cone map")

        def ubo(values: list) -> dict:
            data = np.array(values, np.uint32)
            buffer = device.create_buffer_with_data(data=data, usage=wgpu.BufferUsage.UNIFORM)
            return {"buffer": buffer, "offset": 0, "size": data.nbytes}

        def level_view(k: int) -> object:
            return maxmip.create_view(base_mip_level=k, mip_level_count=1)

        encoder = device.create_command_encoder()
        height_view = height_texture.create_view(base_mip_level=0, mip_level_count=1)
        self._dispatch(encoder, self.footprint, [
            {"binding": 0, "resource": ubo([int(wrap), 0, 0, 0])},
            {"binding": 1, "resource": height_view},
            {"binding": 2, "resource": level_view(0)},
        ], (side, side))
        for k in range(1, levels):
            self._dispatch(encoder, self.reduce, [
                {"binding": 0, "resource": level_view(k - 1)},
                {"binding": 1, "resource": level_view(k)},
            ], (side >> k, side >> k))
        ratio_bits = int(np.float32(max_ratio).view(np.uint32))
        self._dispatch(encoder, self.cones, [
            {"binding": 0, "resource": ubo([ratio_bits, levels, int(wrap), 0])},
            {"binding": 1, "resource": maxmip.create_view()},
            {"binding": 2, "resource": cones.create_view()},
        ], (width, rows))
        device.queue.submit([encoder.finish()])
        return maxmip, cones


# -- distance map ------------------------------------------------------------------------------

DEFAULT_SLICES = 16  # Donnelly's demo: a 16-slice distance map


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
        import wgpu

        self.gpu = gpu
        device = gpu.device
        compute = wgpu.ShaderStage.COMPUTE
        self.layout = device.create_bind_group_layout(entries=[
            {"binding": 0, "visibility": compute, "buffer": {"type": "uniform"}},
            {"binding": 1, "visibility": compute,
             "texture": {"sample_type": "unfilterable-float", "view_dimension": "2d"}},
            {"binding": 2, "visibility": compute,
             "storage_texture": {"access": "write-only", "format": "r32float", "view_dimension": "3d"}},
        ])
        self.pipeline = device.create_compute_pipeline(
            layout=device.create_pipeline_layout(bind_group_layouts=[self.layout]),
            compute={"module": create_wgsl_module(device, "distance_map.wgsl"), "entry_point": "main"},
            label="distance_map",
        )

    def run(self, maxmip: object, size: tuple[int, int], scale: float, slices: int, wrap: bool) -> object:
        """The (W, H, slices) r32float distance map for depth ``scale`` (texture-uv units per slab)."""
        import wgpu

        device = self.gpu.device
        width, rows = size
        usage = wgpu.TextureUsage.STORAGE_BINDING | wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_SRC
        volume = device.create_texture(size=(width, rows, slices), format="r32float", dimension="3d", usage=usage,
                                       label="distance map")
        params = np.array([np.float32(scale).view(np.uint32), maxmip.mip_level_count, int(wrap), 0], np.uint32)
        buffer = device.create_buffer_with_data(data=params, usage=wgpu.BufferUsage.UNIFORM)
        group = device.create_bind_group(layout=self.layout, entries=[
            {"binding": 0, "resource": {"buffer": buffer, "offset": 0, "size": 16}},
            {"binding": 1, "resource": maxmip.create_view()},
            {"binding": 2, "resource": volume.create_view()},
        ])
        encoder = device.create_command_encoder()
        cpass = encoder.begin_compute_pass()
        cpass.set_pipeline(self.pipeline)
        cpass.set_bind_group(0, group)
        cpass.dispatch_workgroups(-(-width // 4), -(-rows // 4), -(-slices // 4))
        cpass.end()
        device.queue.submit([encoder.finish()])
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
        import wgpu

        self.gpu = gpu
        device = gpu.device
        compute = wgpu.ShaderStage.COMPUTE
        self.layout = device.create_bind_group_layout(entries=[
            {"binding": 0, "visibility": compute, "buffer": {"type": "uniform"}},
            {"binding": 1, "visibility": compute,
             "texture": {"sample_type": "float", "view_dimension": "2d"}},
            {"binding": 2, "visibility": compute,
             "storage_texture": {"access": "write-only", "format": "rg32float", "view_dimension": "2d"}},
            {"binding": 3, "visibility": compute, "sampler": {"type": "filtering"}},
        ])
        self.samplers = {
            wrap: device.create_sampler(address_mode_u="repeat" if wrap else "clamp-to-edge",
                                        address_mode_v="repeat" if wrap else "clamp-to-edge",
                                        mag_filter="linear", min_filter="linear")
            for wrap in (False, True)
        }
        self.pipeline = device.create_compute_pipeline(
            layout=device.create_pipeline_layout(bind_group_layouts=[self.layout]),
            compute={"module": create_wgsl_module(device, "relaxed_cone_map.wgsl"), "entry_point": "main"},
            label="relaxed_cone_map",
        )

    def run(self, height_texture: object, wrap: bool, directions: int = RELAXED_DIRECTIONS,
            max_ratio: float = MAX_RELAXED_RATIO) -> object:
        """The relaxed cone map: rg32float (H, ratio), the height map's size."""
        import wgpu

        device = self.gpu.device
        width, rows = height_texture.size[:2]
        usage = wgpu.TextureUsage.STORAGE_BINDING | wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_SRC
        cones = device.create_texture(size=(width, rows, 1), format="rg32float", usage=usage, label="relaxed cones")
        params = np.array([np.float32(max_ratio).view(np.uint32), directions, int(wrap), 0], np.uint32)
        buffer = device.create_buffer_with_data(data=params, usage=wgpu.BufferUsage.UNIFORM)
        group = device.create_bind_group(layout=self.layout, entries=[
            {"binding": 0, "resource": {"buffer": buffer, "offset": 0, "size": 16}},
            {"binding": 1, "resource": height_texture.create_view(base_mip_level=0, mip_level_count=1)},
            {"binding": 2, "resource": cones.create_view()},
            {"binding": 3, "resource": self.samplers[wrap]},
        ])
        encoder = device.create_command_encoder()
        cpass = encoder.begin_compute_pass()
        cpass.set_pipeline(self.pipeline)
        cpass.set_bind_group(0, group)
        cpass.dispatch_workgroups(-(-width // WORKGROUP), -(-rows // WORKGROUP), 1)
        cpass.end()
        device.queue.submit([encoder.finish()])
        return cones
