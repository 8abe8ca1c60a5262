"""The adapter, the device, offscreen targets and readback: the one place that talks to wgpu.

Adapter choice: a real GPU when there is one (discrete, then integrated, then
virtual), else a CPU adapter such as Mesa's lavapipe. ``RELIEF_WGPU_ADAPTER``
or ``--adapter NAME`` picks the first adapter whose name contains NAME
(case-insensitive). Only Vulkan adapters are considered when any exist, since
that is the backend the project is tested on (on Linux and Windows the instance is made with
the Vulkan backend alone).

Colour is rendered into ``rgba8unorm-srgb``: shading happens in linear light and
the hardware encodes to sRGB on store, so the bytes read back are the bytes a
PNG viewer expects. Albedo textures are uploaded as ``rgba8unorm-srgb`` too, so
sampling decodes them to linear. Aux buffers are ``rgba32float``.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from functools import cache

import numpy as np

from .errors import DeviceError

COLOR_FORMAT = "rgba8unorm-srgb"
DEPTH_FORMAT = "depth32float"
AUX_FORMAT = "rgba32float"

# Features a shader may use; each is requested only when the adapter has it.
# float32-filterable: bilinear r32float height fields (1.5x faster than r8 on lavapipe).
# subgroup + subgroup-barrier: naga lowers GLSL barrier() to a barrier that includes them.
WANTED_FEATURES = ("float32-filterable", "subgroup", "subgroup-barrier")

INSTALL_HINT = (
    "install a Vulkan driver: on Debian or Ubuntu `sudo apt-get install mesa-vulkan-drivers "
    "libvulkan1` gives lavapipe, a CPU Vulkan device (or run `make demo`, which installs it)"
)

_TYPE_RANK = {"DiscreteGPU": 0, "IntegratedGPU": 1, "VirtualGPU": 2, "CPU": 3, "Unknown": 4}


@dataclass(frozen=True)
class Gpu:
    """An adapter and the device made from it."""

    adapter: object
    device: object

    @property
    def info(self) -> dict:
        """The adapter's info dict (vendor, device, description, adapter_type, backend_type)."""
        return dict(self.adapter.info)

    @property
    def name(self) -> str:
        """A human-readable adapter name."""
        return self.adapter.info.get("device") or self.adapter.info.get("description") or "?"

    @property
    def is_lavapipe(self) -> bool:
        """True on Mesa's CPU Vulkan driver, the renderer the golden images come from."""
        return "llvmpipe" in self.name.lower() or self.adapter.info.get("vendor") == "llvmpipe"

    def has(self, feature: str) -> bool:
        """Whether the device was created with ``feature``."""
        return feature in self.device.features


def _adapter_label(adapter: object) -> str:
    info = adapter.info
    return f"{info.get('device', '?')} ({info.get('backend_type', '?')}, {info.get('adapter_type', '?')})"


def select_adapter(adapters: list, name: str | None) -> object:
    """Pick an adapter: by case-insensitive substring ``name`` if given, else the best GPU.

    Raises DeviceError when no adapter matches.
    """
    vulkan = [a for a in adapters if a.info.get("backend_type") == "Vulkan"]
    candidates = vulkan or list(adapters)
    if not candidates:
        raise DeviceError(f"no GPU or Vulkan adapter found: {no_adapter_help()}")
    if name:
        wanted = name.lower()
        matching = [
            a for a in candidates
            if wanted in " ".join(str(a.info.get(k, "")) for k in ("device", "description", "vendor")).lower()
        ]
        if not matching:
            found = "; ".join(_adapter_label(a) for a in candidates)
            raise DeviceError(f"no adapter matches {name!r} (from --adapter or RELIEF_WGPU_ADAPTER); found: {found}")
        candidates = matching
    return min(candidates, key=lambda a: _TYPE_RANK.get(a.info.get("adapter_type", "Unknown"), 4))


def no_adapter_help() -> str:
    """What was searched for a Vulkan driver, and what to do: unset a variable that hides the
    installed drivers, or install one."""
    for variable in ("VK_DRIVER_FILES", "VK_ICD_FILENAMES"):
        if os.environ.get(variable):
            return (f"{variable}={os.environ[variable]} restricts the Vulkan loader to those drivers: unset it to "
                    "use the installed ones")
    folders = [f for f in ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d")
               if os.path.isdir(f)]
    found = sorted(p for f in folders for p in os.listdir(f) if p.endswith(".json"))
    where = f"the Vulkan loader searched {', '.join(folders) or 'no driver folder'} ({', '.join(found) or 'no driver'})"
    return f"{where}; {INSTALL_HINT}"


@cache
def _adapters() -> tuple:
    """Every adapter of this process's wgpu instance (the instance is made once, Vulkan only)."""
    try:
        import wgpu
    except ImportError as exc:  # pragma: no cover - the package depends on wgpu
        raise DeviceError(f"wgpu is not installed ({exc}); run `make demo` or `pip install -e .`") from exc
    # lavapipe complains on stderr when XDG_RUNTIME_DIR is unset although offscreen work needs none.
    os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
    from .cffi_speedup import install

    install()  # most of a cold start is cffi parsing wgpu's descriptor types
    try:
        if sys.platform != "darwin":
            # Vulkan only: probing the GL backend as well costs about a second per process.
            from wgpu.backends.wgpu_native.extras import set_instance_extras

            set_instance_extras(backends=["Vulkan"])
        return tuple(wgpu.gpu.enumerate_adapters_sync())
    except Exception as exc:
        raise DeviceError(f"could not enumerate GPU adapters ({exc}); {no_adapter_help()}") from exc


@cache
def _device(adapter: object) -> Gpu:
    features = [f for f in WANTED_FEATURES if f in adapter.features]
    if os.environ.get("RELIEF_WGPU_NO_FLOAT32_FILTER") == "1":   # maps as a device without it makes them
        features = [f for f in features if f != "float32-filterable"]
    try:
        device = adapter.request_device_sync(required_features=features, label="relief-wgpu")
    except Exception as exc:
        raise DeviceError(f"could not create a device on {_adapter_label(adapter)}: {exc}") from exc
    return Gpu(adapter, device)


def get_gpu(adapter: str | None = None) -> Gpu:
    """The shared adapter and device, made once per process (per adapter name).

    ``adapter`` selects by substring; when None, ``RELIEF_WGPU_ADAPTER`` is read.
    """
    name = adapter or os.environ.get("RELIEF_WGPU_ADAPTER") or None
    return _device(select_adapter(list(_adapters()), name))


def mesa_version(gpu: Gpu) -> str | None:
    """The Mesa version of a lavapipe adapter ('22.3.6'), or None on other drivers."""
    match = re.search(r"Mesa (\d+\.\d+(?:\.\d+)?)", gpu.info.get("description", ""))
    return match.group(1) if match else None


@cache
def glslang_version() -> str | None:
    """glslangValidator's version string, or None when it is not installed (asked once per process:
    the SPIR-V cache key needs it for every shader, and the subprocess costs ~10 ms)."""
    try:
        out = subprocess.run(["glslangValidator", "--version"], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    match = re.search(r"Glslang Version: (\S+)", out.stdout)
    return match.group(1) if match else (out.stdout.splitlines() or ["unknown"])[0]


def wgpu_versions() -> tuple[str, str]:
    """(wgpu-py version, wgpu-native version)."""
    import wgpu
    import wgpu.backends.wgpu_native as native

    return wgpu.__version__, native.__version__


def _padded_bytes_per_row(width: int, bytes_per_pixel: int) -> int:
    # WebGPU requires buffer copy rows to be a multiple of 256 bytes.
    return (width * bytes_per_pixel + 255) // 256 * 256


def read_texture(
    device: object, texture: object, channels: int, dtype: type, aspect: str = "all", mip_level: int = 0,
    layer: int = 0,
) -> np.ndarray:
    """Copy one mip level (of one array layer) of a 2-D texture to the CPU as an (H, W, channels)
    array, row 0 at the top.

    Handles WebGPU's 256-byte row alignment by copying padded rows and dropping the pad.
    """
    import wgpu

    width, height = max(texture.size[0] >> mip_level, 1), max(texture.size[1] >> mip_level, 1)
    pixel_bytes = channels * np.dtype(dtype).itemsize
    stride = _padded_bytes_per_row(width, pixel_bytes)
    buffer = device.create_buffer(size=stride * height, usage=wgpu.BufferUsage.COPY_DST | wgpu.BufferUsage.MAP_READ)
    encoder = device.create_command_encoder()
    encoder.copy_texture_to_buffer(
        {"texture": texture, "mip_level": mip_level, "origin": (0, 0, layer), "aspect": aspect},
        {"buffer": buffer, "offset": 0, "bytes_per_row": stride, "rows_per_image": height},
        (width, height, 1),
    )
    device.queue.submit([encoder.finish()])
    buffer.map_sync(wgpu.MapMode.READ)
    try:
        raw = np.frombuffer(buffer.read_mapped(), dtype=np.uint8).reshape(height, stride)
        pixels = raw[:, : width * pixel_bytes].copy()
    finally:
        buffer.unmap()
        buffer.destroy()
    return pixels.view(dtype).reshape(height, width, channels)


def color_formats(aux: bool) -> tuple[str, ...]:
    """Formats of a target's colour attachments, in attachment order: colour[, aux 0, aux 1]."""
    return (COLOR_FORMAT, AUX_FORMAT, AUX_FORMAT) if aux else (COLOR_FORMAT,)


class OffscreenTarget:
    """Colour (sRGB) and depth of one size, and, when ``aux``, two float aux attachments.

    aux 0 holds (u, v, eye distance, hit flag) and aux 1 (world normal xyz, step count). The
    two rgba32float targets cost more than a cheap technique itself at 512² on lavapipe, so
    frames that need no aux buffers (the viewer, timing, plain PNGs) render without them.
    """

    def __init__(self, device: object, width: int, height: int, aux: bool = True) -> None:
        import wgpu

        self.device, self.width, self.height = device, width, height
        self.color_formats = color_formats(aux)
        # TEXTURE_BINDING: the viewer samples the colour target to scale it to the window.
        usage = wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC | wgpu.TextureUsage.TEXTURE_BINDING
        size = (width, height, 1)
        self.color = device.create_texture(size=size, format=COLOR_FORMAT, usage=usage, label="colour")
        self.aux = [device.create_texture(size=size, format=AUX_FORMAT, usage=usage, label=f"aux{i}")
                    for i in range(2 if aux else 0)]
        self.depth = device.create_texture(size=size, format=DEPTH_FORMAT, usage=usage, label="depth")
        self.color_view = self.color.create_view()
        self.aux_views = [t.create_view() for t in self.aux]
        self.depth_view = self.depth.create_view()

    def color_attachments(self, clear_color: tuple[float, float, float, float], clear: bool = True) -> list[dict]:
        """Attachment descriptors that clear colour to ``clear_color`` and aux to zero (no hit),
        or, with ``clear=False``, keep what the targets hold."""
        import wgpu

        load = wgpu.LoadOp.clear if clear else wgpu.LoadOp.load

        def attachment(view: object, value: tuple[float, ...]) -> dict:
            return {"view": view, "clear_value": value, "load_op": load, "store_op": wgpu.StoreOp.store}

        return [attachment(self.color_view, clear_color)] + [attachment(v, (0, 0, 0, 0)) for v in self.aux_views]

    def depth_attachment(self, clear: bool = True) -> dict:
        """A depth attachment cleared to the far plane (or kept, with ``clear=False``)."""
        import wgpu

        return {
            "view": self.depth_view,
            "depth_clear_value": 1.0,
            "depth_load_op": wgpu.LoadOp.clear if clear else wgpu.LoadOp.load,
            "depth_store_op": wgpu.StoreOp.store,
        }

    def copy_out(self, aux: bool) -> object:
        """A command buffer copying the colour (and, with ``aux``, both aux) attachments into this
        target's readback buffers, made once: submitted with the draw, one submit reads a frame."""
        import wgpu

        if not hasattr(self, "_readback"):
            self._readback: dict[int, tuple[object, int]] = {}
        encoder = self.device.create_command_encoder()
        attachments = [(self.color, 4)] + ([(t, 16) for t in self.aux] if aux else [])
        for index, (texture, pixel_bytes) in enumerate(attachments):
            stride = _padded_bytes_per_row(self.width, pixel_bytes)
            if index not in self._readback:
                buffer = self.device.create_buffer(size=stride * self.height,
                                                   usage=wgpu.BufferUsage.COPY_DST | wgpu.BufferUsage.MAP_READ)
                self._readback[index] = (buffer, stride)
            buffer, _ = self._readback[index]
            encoder.copy_texture_to_buffer(
                {"texture": texture, "mip_level": 0, "origin": (0, 0, 0)},
                {"buffer": buffer, "offset": 0, "bytes_per_row": stride, "rows_per_image": self.height},
                (self.width, self.height, 1))
        return encoder.finish()

    def read_copied(self, index: int, channels: int, dtype: type) -> np.ndarray:
        """Attachment ``index`` (0 colour, 1 and 2 aux) from the readback buffer that copy_out filled."""
        import wgpu

        buffer, stride = self._readback[index]
        buffer.map_sync(wgpu.MapMode.READ)
        try:
            raw = np.frombuffer(buffer.read_mapped(copy=False), dtype=np.uint8).reshape(self.height, stride)
            pixels = raw[:, : self.width * channels * np.dtype(dtype).itemsize].copy()
        finally:
            buffer.unmap()
        return pixels.view(dtype).reshape(self.height, self.width, channels)

    def read_depth(self) -> np.ndarray:
        """The depth attachment (window-space z in [0, 1]) as (H, W) float32."""
        return read_texture(self.device, self.depth, 1, np.float32, aspect="depth-only")[..., 0]
