"""The plumbing every compute kernel in ``wgsl/`` shares: layout, pipeline, buffers, dispatch."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .gpu import Gpu
from .shaders import create_wgsl_module

# Binding kinds: ("uniform",), ("texture", sample_type, view_dimension),
# ("storage", format, view_dimension), ("sampler",).
Binding = tuple[str, ...]


def _layout_entry(index: int, binding: Binding) -> dict:
    import wgpu

    entry: dict = {"binding": index, "visibility": wgpu.ShaderStage.COMPUTE}
    kind = binding[0]
    if kind == "uniform":
        entry["buffer"] = {"type": "uniform"}
    elif kind == "texture":
        entry["texture"] = {"sample_type": binding[1], "view_dimension": binding[2]}
    elif kind == "storage":
        entry["storage_texture"] = {"access": "write-only", "format": binding[1], "view_dimension": binding[2]}
    elif kind == "sampler":
        entry["sampler"] = {"type": "filtering"}
    else:  # pragma: no cover - a programming error
        raise ValueError(f"unknown binding kind {kind!r}")
    return entry


class ComputeKernel:
    """One WGSL compute kernel (entry point ``main``) with its bindings 0..n-1 in group 0."""

    def __init__(self, gpu: Gpu, wgsl: str, bindings: Sequence[Binding]) -> None:
        device = gpu.device
        self.gpu = gpu
        self.layout = device.create_bind_group_layout(entries=[_layout_entry(i, b) for i, b in enumerate(bindings)])
        self.pipeline = device.create_compute_pipeline(
            layout=device.create_pipeline_layout(bind_group_layouts=[self.layout]),
            compute={"module": create_wgsl_module(device, wgsl), "entry_point": "main"},
            label=wgsl,
        )

    def dispatch(self, encoder: object, resources: Sequence[object], groups: tuple[int, int, int]) -> None:
        """Record one dispatch with ``resources`` bound at 0..n-1."""
        group = self.gpu.device.create_bind_group(
            layout=self.layout, entries=[{"binding": i, "resource": r} for i, r in enumerate(resources)]
        )
        cpass = encoder.begin_compute_pass()
        cpass.set_pipeline(self.pipeline)
        cpass.set_bind_group(0, group)
        cpass.dispatch_workgroups(*groups)
        cpass.end()

    def run(self, resources: Sequence[object], groups: tuple[int, int, int]) -> None:
        """Dispatch once and submit."""
        encoder = self.gpu.device.create_command_encoder()
        self.dispatch(encoder, resources, groups)
        self.gpu.device.queue.submit([encoder.finish()])


def workgroups(size: Sequence[int], local: Sequence[int]) -> tuple[int, int, int]:
    """Workgroup counts covering ``size`` with groups of ``local`` (padded to three axes)."""
    counts = [-(-int(s) // int(g)) for s, g in zip(size, local, strict=True)]
    return tuple(counts + [1] * (3 - len(counts)))  # type: ignore[return-value]


def uniform_words(gpu: Gpu, words: Sequence[int | float]) -> dict:
    """A uniform buffer binding of 32-bit words: Python floats become f32 bits, ints u32."""
    data = np.array(
        [np.float32(w).view(np.uint32) if isinstance(w, float) else np.uint32(w) for w in words], np.uint32
    )
    import wgpu

    buffer = gpu.device.create_buffer_with_data(data=data, usage=wgpu.BufferUsage.UNIFORM)
    return {"buffer": buffer, "offset": 0, "size": data.nbytes}


def storage_texture(gpu: Gpu, size: tuple[int, int, int], fmt: str, label: str, dimension: str = "2d",
                    mip_levels: int = 1) -> object:
    """A texture kernels write and techniques read (storage + sampled + copy-source)."""
    import wgpu

    usage = wgpu.TextureUsage.STORAGE_BINDING | wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_SRC
    return gpu.device.create_texture(size=size, format=fmt, dimension=dimension, mip_level_count=mip_levels,
                                     usage=usage, label=label)
