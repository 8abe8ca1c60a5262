"""Upload of images to GPU textures, with mipmaps built on the GPU (``wgsl/downsample.wgsl``).

Albedo is ``rgba8unorm-srgb`` and its mips are averaged in linear light (averaging
sRGB bytes darkens edges). Height fields are ``r32float`` when the device can
filter it (``float32-filterable``), else ``r16float``; their mips are plain box
averages of H. Mip levels of a non-power-of-two image halve with floor, as
WebGPU expects, each texel averaging the source texels it covers.
:func:`mip_chain` is the numpy reference of the GPU's levels (and builds the small
environment maps' levels on the CPU).
"""

from __future__ import annotations

import weakref

import numpy as np

from .gpu import Gpu


def _downsample(image: np.ndarray) -> np.ndarray:
    """Half-size box filter (floor sizes); works for odd sizes by weighting the covered texels."""
    h, w = image.shape[:2]
    nh, nw = max(h // 2, 1), max(w // 2, 1)
    rows = np.minimum((np.arange(nh)[:, None] * h) // nh + np.arange(-(-h // nh))[None, :], h - 1)
    cols = np.minimum((np.arange(nw)[:, None] * w) // nw + np.arange(-(-w // nw))[None, :], w - 1)
    # Average the block of source texels under each destination texel.
    block = image[rows[:, :, None, None], cols[None, None, :, :]]
    return block.mean(axis=(1, 3))


def mip_chain(image: np.ndarray) -> list[np.ndarray]:
    """``image`` (float, (H, W[, C])) and its successively halved box-filtered levels down to 1x1."""
    levels = [image]
    while levels[-1].shape[0] > 1 or levels[-1].shape[1] > 1:
        levels.append(_downsample(levels[-1]))
    return levels


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """sRGB-encoded values in [0, 1] to linear light."""
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    """Linear light in [0, 1] to sRGB encoding."""
    c = np.clip(c, 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1 / 2.4) - 0.055)


def upload_levels(gpu: Gpu, levels: list[np.ndarray], fmt: str, label: str, depth: int = 1,
                  dimension: str = "2d", mip_level_count: int | None = None, usage: int = 0) -> object:
    """A texture from its mip levels: each (H, W[, C]), or with ``depth`` > 1 (D, H, W[, C]) for the
    layers of an array/cube texture or the slices of a 3-D one. Copy-source too, for readback.
    ``mip_level_count`` (default: as many as given) leaves room for levels made on the GPU, and
    ``usage`` adds to the texture's usages."""
    import wgpu

    first = levels[0]
    h, w = first.shape[1:3] if depth > 1 else first.shape[:2]
    texture = gpu.device.create_texture(
        size=(w, h, depth), format=fmt, dimension=dimension, mip_level_count=mip_level_count or len(levels),
        usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST | wgpu.TextureUsage.COPY_SRC | usage,
        label=label,
    )
    for level, data in enumerate(levels):
        data = np.ascontiguousarray(data)
        lh, lw = data.shape[1:3] if depth > 1 else data.shape[:2]
        gpu.device.queue.write_texture(
            {"texture": texture, "mip_level": level, "origin": (0, 0, 0)},
            data,
            {"offset": 0, "bytes_per_row": data.nbytes // (lh * depth), "rows_per_image": lh},
            (lw, lh, depth),
        )
    return texture


def mip_count(width: int, height: int) -> int:
    """Levels of a full mip chain down to 1x1 (sizes halve with floor)."""
    return max(width, height).bit_length()


_DOWNSAMPLE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()   # device -> {format: pipeline}


def _downsample_pipeline(gpu: Gpu, fmt: str) -> object:
    from .shaders import create_wgsl_module

    pipelines = _DOWNSAMPLE.setdefault(gpu.device, {})
    if fmt not in pipelines:
        module = create_wgsl_module(gpu.device, "downsample.wgsl")
        pipelines[fmt] = gpu.device.create_render_pipeline(
            layout="auto", label=f"downsample {fmt}",
            vertex={"module": module, "entry_point": "vs"},
            fragment={"module": module, "entry_point": "fs", "targets": [{"format": fmt}]},
            primitive={"topology": "triangle-list"},
        )
    return pipelines[fmt]


def upload_mipmapped(gpu: Gpu, image: np.ndarray, fmt: str, label: str) -> object:
    """A 2-D texture of ``image`` (H, W[, C], in ``fmt``'s texel layout) whose mip levels the GPU
    averages from it, one render pass per level (as :func:`mip_chain` does on the CPU)."""
    import wgpu

    h, w = image.shape[:2]
    levels = mip_count(w, h)
    texture = upload_levels(gpu, [image], fmt, label, mip_level_count=levels,
                            usage=wgpu.TextureUsage.RENDER_ATTACHMENT)
    pipeline = _downsample_pipeline(gpu, fmt)
    encoder = gpu.device.create_command_encoder()
    for level in range(1, levels):
        source = texture.create_view(base_mip_level=level - 1, mip_level_count=1)
        group = gpu.device.create_bind_group(layout=pipeline.get_bind_group_layout(0),
                                             entries=[{"binding": 0, "resource": source}])
        rpass = encoder.begin_render_pass(color_attachments=[{
            "view": texture.create_view(base_mip_level=level, mip_level_count=1),
            "load_op": "clear", "store_op": "store", "clear_value": (0, 0, 0, 0),
        }])
        rpass.set_pipeline(pipeline)
        rpass.set_bind_group(0, group)
        rpass.draw(3)
        rpass.end()
    gpu.device.queue.submit([encoder.finish()])
    return texture


def rgba16(rgb: np.ndarray) -> np.ndarray:
    """Linear RGB (..., 3) as opaque rgba16float texels."""
    return np.concatenate([rgb, np.ones((*rgb.shape[:-1], 1))], -1).astype(np.float16)


def upload_albedo(gpu: Gpu, rgba: np.ndarray, label: str = "albedo") -> object:
    """An sRGB RGBA uint8 image (H, W, 4) as an ``rgba8unorm-srgb`` texture with mipmaps."""
    return upload_mipmapped(gpu, rgba, "rgba8unorm-srgb", label)


def height_format(gpu: Gpu) -> str:
    """The height-field texture format this device can filter."""
    return "r32float" if gpu.has("float32-filterable") else "r16float"


def relaxed_format(gpu: Gpu) -> str:
    """The relaxed cone map's texture format (its shader filters it): 32-bit floats where the
    device can filter them, else 16-bit."""
    return "rg32float" if gpu.has("float32-filterable") else "rg16float"


def upload_relaxed(gpu: Gpu, cones: np.ndarray) -> object:
    """A relaxed cone map (H, W, 2) float, (height, cone ratio), in :func:`relaxed_format`."""
    fmt = relaxed_format(gpu)
    return upload_levels(gpu, [cones.astype(np.float32 if fmt == "rg32float" else np.float16)], fmt, "relaxed cones")


def upload_height(gpu: Gpu, height: np.ndarray, label: str = "height") -> object:
    """A height field (H, W) float in [0, 1] as a filterable float texture with box-filtered mips."""
    fmt = height_format(gpu)
    return upload_mipmapped(gpu, height.astype(np.float32 if fmt == "r32float" else np.float16), fmt, label)


def upload_linear(gpu: Gpu, rgba: np.ndarray, label: str) -> object:
    """Linear data (H, W, 4) float in [0, 1] (roughness, occlusion, ...) as ``rgba8unorm`` with
    box-filtered mips: averaged as stored, not as light."""
    return upload_mipmapped(gpu, np.round(np.clip(rgba, 0.0, 1.0) * 255.0).astype(np.uint8), "rgba8unorm", label)


def upload_normal_map(gpu: Gpu, rgba: np.ndarray, label: str = "normal map (material)") -> object:
    """A supplied normal map (H, W, 4) float, rgb = n * 0.5 + 0.5, as ``rgba16float``, one level: the
    shaders read normals at level 0, as they read the derived normal map."""
    return upload_levels(gpu, [rgba.astype(np.float16)], "rgba16float", label)
