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
