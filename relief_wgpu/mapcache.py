"""On-disk cache of the precomputed acceleration maps (max-mip pyramid and cone map).

The key is the SHA-256 of the height field's bytes and shape, the map parameters and the text
of the kernels that build them, so editing a kernel invalidates its maps. The maps are in units
of H and texels, so the depth scale is not part of the key: changing ``--depth-scale`` reuses
them. Files live in ``~/.cache/relief-wgpu/maps`` (``RELIEF_WGPU_CACHE`` moves the root) and are
written atomically; an unreadable entry is rebuilt.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from .gpu import Gpu, read_texture
from .precompute import MAX_CONE_RATIO, ConeMaps
from .shaders import cache_dir, load_wgsl

KERNELS = ("footprint_max.wgsl", "maxmip_reduce.wgsl", "cone_map.wgsl")


def cone_maps_key(height: np.ndarray, wrap: bool, max_ratio: float = MAX_CONE_RATIO) -> str:
    """The cache key of the cone and max-mip maps of ``height``."""
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(height, np.float32).tobytes())
    digest.update(f"{height.shape}|wrap={wrap}|ratio={max_ratio}".encode())
    for kernel in KERNELS:
        digest.update(load_wgsl(kernel).encode())
    return digest.hexdigest()


def _upload_levels(gpu: Gpu, levels: list[np.ndarray], fmt: str, label: str) -> object:
    import wgpu

    h, w = levels[0].shape[:2]
    texture = gpu.device.create_texture(
        size=(w, h, 1), format=fmt, mip_level_count=len(levels),
        usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST | wgpu.TextureUsage.COPY_SRC, label=label,
    )
    for k, data in enumerate(levels):
        data = np.ascontiguousarray(data, np.float32)
        gpu.device.queue.write_texture(
            {"texture": texture, "mip_level": k, "origin": (0, 0, 0)}, data,
            {"offset": 0, "bytes_per_row": data.nbytes // data.shape[0], "rows_per_image": data.shape[0]},
            (data.shape[1], data.shape[0], 1),
        )
    return texture


class ConeMapCache:
    """Cone and max-mip maps by height field: from disk when cached, else built on the GPU and stored."""

    def __init__(self, gpu: Gpu, root: Path | None = None) -> None:
        self.gpu = gpu
        self.root = root or cache_dir() / "maps"
        self._kernels: ConeMaps | None = None
        self.built = 0  # how many map sets this cache computed (the rest came from disk)

    def path(self, key: str) -> Path:
        """Where the maps of ``key`` are stored."""
        return self.root / f"cone-{key}.npz"

    def get(self, height: np.ndarray, height_texture: object, wrap: bool) -> tuple[object, object]:
        """(max-mip texture, cone-map texture) of ``height``."""
        path = self.path(cone_maps_key(height, wrap))
        if path.is_file():
            try:
                with np.load(path) as stored:
                    levels = [stored[f"maxmip{k}"] for k in range(int(stored["levels"]))]
                    cones = stored["cones"]
                return (_upload_levels(self.gpu, levels, "r32float", "max-mip"),
                        _upload_levels(self.gpu, [cones], "rgba32float", "cone map"))
            except (OSError, KeyError, ValueError):
                pass  # a damaged entry is rebuilt below
        if self._kernels is None:
            self._kernels = ConeMaps(self.gpu)
        maxmip, cones = self._kernels.run(height_texture, wrap)
        self.built += 1
        device = self.gpu.device
        count = maxmip.mip_level_count
        arrays = {f"maxmip{k}": read_texture(device, maxmip, 1, np.float32, mip_level=k)[..., 0] for k in range(count)}
        arrays["cones"] = read_texture(device, cones, 4, np.float32)
        arrays["levels"] = np.array(count)
        self._store(path, arrays)
        return maxmip, cones

    def _store(self, path: Path, arrays: dict[str, np.ndarray]) -> None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            with open(tmp, "wb") as f:
                np.savez(f, **arrays)
            os.replace(tmp, path)
        except OSError:
            pass  # a read-only cache only costs time
