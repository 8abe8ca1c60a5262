"""On-disk cache of the precomputed acceleration maps: max-mip + cone map, relaxed cones, distances.

The key is the SHA-256 of the height field's bytes and shape, the map parameters and the text
of the kernels that build them, so editing a kernel invalidates its maps. The max-mip and cone
map are in units of H and texels, so the depth scale is not part of their key (changing
``--depth-scale`` reuses them); the distance map is Euclidean and so belongs to one depth scale,
which is in its key. Files live in ``~/.cache/relief-wgpu/maps`` (``RELIEF_WGPU_CACHE`` moves the
root) and are written atomically; an unreadable entry is rebuilt.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from .gpu import Gpu, read_texture
from .precompute import (
    MAX_CONE_RATIO,
    MAX_RELAXED_RATIO,
    RELAXED_DIRECTIONS,
    ConeMaps,
    DistanceMaps,
    RelaxedConeMaps,
)
from .shaders import cache_dir, load_wgsl
from .textures import upload_levels

CONE_KERNELS = ("footprint_max.wgsl", "maxmip_reduce.wgsl", "cone_map.wgsl")
DISTANCE_KERNELS = (*CONE_KERNELS, "distance_map.wgsl")


def _key(height: np.ndarray, kernels: tuple[str, ...], parameters: str) -> str:
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(height, np.float32).tobytes())
    digest.update(f"{height.shape}|{parameters}".encode())
    for kernel in kernels:
        digest.update(load_wgsl(kernel).text.encode())
    return digest.hexdigest()


def cone_maps_key(height: np.ndarray, wrap: bool, max_ratio: float = MAX_CONE_RATIO) -> str:
    """The cache key of the cone and max-mip maps of ``height``."""
    return _key(height, CONE_KERNELS, f"wrap={wrap}|ratio={max_ratio}")


def relaxed_cone_key(height: np.ndarray, wrap: bool) -> str:
    """The cache key of the relaxed cone map of ``height``."""
    return _key(height, ("relaxed_cone_map.wgsl",),
                f"wrap={wrap}|ratio={MAX_RELAXED_RATIO}|directions={RELAXED_DIRECTIONS}")


def distance_map_key(height: np.ndarray, scale: float, slices: int, wrap: bool) -> str:
    """The cache key of the distance map of ``height`` at depth ``scale`` (texture-uv per slab)."""
    return _key(height, DISTANCE_KERNELS, f"wrap={wrap}|scale={np.float32(scale)!r}|slices={slices}")


def read_volume(gpu: Gpu, texture: object) -> np.ndarray:
    """A 3-D r32float texture as a (slices, H, W) array."""
    cols, rows, slices = texture.size
    data = gpu.device.queue.read_texture({"texture": texture, "mip_level": 0, "origin": (0, 0, 0)},
                                         {"offset": 0, "bytes_per_row": cols * 4, "rows_per_image": rows},
                                         (cols, rows, slices))
    return np.frombuffer(data, np.float32).reshape(slices, rows, cols).copy()


class MapCache:
    """Precomputed maps by height field: from disk when cached, else built on the GPU and stored."""

    def __init__(self, gpu: Gpu, root: Path | None = None) -> None:
        self.gpu = gpu
        self.root = root or cache_dir() / "maps"
        self._kernels: ConeMaps | None = None
        self._distance_kernel: DistanceMaps | None = None
        self._relaxed_kernel: RelaxedConeMaps | None = None
        self.built = 0  # how many map sets this cache computed (the rest came from disk)

    def path(self, key: str, kind: str = "cone") -> Path:
        """Where the maps of ``key`` are stored."""
        return self.root / f"{kind}-{key}.npz"

    def relaxed(self, height: np.ndarray, height_texture: object, wrap: bool) -> object:
        """The relaxed cone map texture of ``height``."""
        path = self.path(relaxed_cone_key(height, wrap), "relaxed")
        if path.is_file():
            try:
                with np.load(path) as stored:
                    return upload_levels(self.gpu, [stored["relaxed"]], "rg32float", "relaxed cones")
            except (OSError, KeyError, ValueError):
                pass
        if self._relaxed_kernel is None:
            self._relaxed_kernel = RelaxedConeMaps(self.gpu)
        cones = self._relaxed_kernel.run(height_texture, wrap)
        self.built += 1
        self._store(path, {"relaxed": read_texture(self.gpu.device, cones, 2, np.float32)})
        return cones

    def distance(self, height: np.ndarray, maxmip: object, scale: float, slices: int, wrap: bool) -> object:
        """The distance-map texture of ``height`` at depth ``scale`` (its max-mip already built)."""
        path = self.path(distance_map_key(height, scale, slices, wrap), "distance")
        if path.is_file():
            try:
                with np.load(path) as stored:
                    volume = stored["distance"]
                    return upload_levels(self.gpu, [volume], "r32float", "distance map", depth=volume.shape[0],
                                         dimension="3d")
            except (OSError, KeyError, ValueError):
                pass
        if self._distance_kernel is None:
            self._distance_kernel = DistanceMaps(self.gpu)
        volume = self._distance_kernel.run(maxmip, (height.shape[1], height.shape[0]), scale, slices, wrap)
        self.built += 1
        self._store(path, {"distance": read_volume(self.gpu, volume)})
        return volume

    def cones(self, height: np.ndarray, height_texture: object, wrap: bool) -> tuple[object, object]:
        """(max-mip texture, cone-map texture) of ``height``."""
        path = self.path(cone_maps_key(height, wrap))
        if path.is_file():
            try:
                with np.load(path) as stored:
                    levels = [stored[f"maxmip{k}"] for k in range(int(stored["levels"]))]
                    cones = stored["cones"]
                return (upload_levels(self.gpu, levels, "r32float", "max-mip"),
                        upload_levels(self.gpu, [cones], "rgba32float", "cone map"))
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
