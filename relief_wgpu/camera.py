"""The camera of DESIGN §3: look-at with +y up, vertical field of view, pixel centres, row 0 on top.

Matrices are numpy float64 (4, 4) acting on column vectors; they are handed to
GLSL column-major (the transpose of numpy's row-major memory), which
:func:`gpu_matrix` does. The projection maps eye-space depth to WebGPU's
clip-space z in [0, 1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .errors import ParameterError

UP = np.array([0.0, 1.0, 0.0])


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = UP) -> np.ndarray:
    """World-to-eye matrix of a right-handed camera at ``eye`` looking at ``target`` (down -z)."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    forward = target - eye
    if np.linalg.norm(forward) < 1e-12:
        raise ParameterError("eye and target coincide; move the eye (--eye) away from the target (--target)")
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    if np.linalg.norm(right) < 1e-9:
        raise ParameterError("the view direction is parallel to +y (up); tilt --eye slightly off the vertical")
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = right, true_up, -forward
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def perspective(fov_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """Eye-to-clip matrix with vertical field of view ``fov_deg`` and clip z in [0, 1]."""
    f = 1.0 / math.tan(math.radians(fov_deg) / 2.0)
    proj = np.zeros((4, 4))
    proj[0, 0] = f / aspect
    proj[1, 1] = f
    proj[2, 2] = far / (near - far)
    proj[2, 3] = near * far / (near - far)
    proj[3, 2] = -1.0
    return proj


def gpu_matrix(matrix: np.ndarray) -> np.ndarray:
    """``matrix`` as float32 in GLSL's column-major memory order."""
    return np.ascontiguousarray(np.asarray(matrix, np.float32).T)


MAX_SIDE = 16384


def parse_size(value: object) -> tuple[int, int]:
    """An image size from N (square) or "WxH"; ParameterError saying the accepted forms otherwise."""
    if isinstance(value, int) and not isinstance(value, bool):
        numbers = [value, value]
    else:
        parts = str(value).lower().split("x")
        if not all(p.strip().isdigit() for p in parts) or len(parts) > 2:
            raise ParameterError(f"size must be N or WxH (got {value!r})")
        numbers = [int(p) for p in parts] * (2 if len(parts) == 1 else 1)
    if min(numbers) < 1 or max(numbers) > MAX_SIDE:
        raise ParameterError(f"size sides must be from 1 to {MAX_SIDE} (got {value!r})")
    return numbers[0], numbers[1]


def is_number(value: object) -> bool:
    """Whether ``value`` is a real number: Python's, numpy's (a 0-d array too), not a bool or a string."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


MAX_COORDINATE = 1e6   # a float32 step is 0.125 there: coarser than any relief


def _vector(name: str, value: object) -> np.ndarray:
    # three numbers: not a string ("0,1,1"), None, bools or a nested list
    items = np.asarray(value, dtype=object) if not isinstance(value, str) else np.zeros(0)
    numbers = items.shape == (3,) and all(is_number(v) for v in items)
    vec = items.astype(float) if numbers else np.zeros(0)
    if vec.shape != (3,) or not np.all(np.isfinite(vec)):
        raise ParameterError(f"{name} must be three finite numbers x,y,z (got {value!r})")
    if np.abs(vec).max() > MAX_COORDINATE:
        raise ParameterError(f"{name} {value!r} lies beyond {MAX_COORDINATE:g} units of the origin, where the GPU's "
                             "32-bit floats cannot place the relief: scale the scene down")
    return vec


def _read_only(matrix: np.ndarray) -> np.ndarray:
    matrix.flags.writeable = False
    return matrix


@dataclass(frozen=True)
class Camera:
    """A pinhole camera; pixel (i, j) is sampled at (i + 0.5, j + 0.5), row 0 at the top."""

    eye: tuple[float, float, float] = (0.0, 0.9, 1.1)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    fov: float = 45.0
    width: int = 512
    height: int = 512
    near: float = 0.01
    far: float = 100.0
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)  # DESIGN §3: +y; cube-map faces need others

    def __post_init__(self) -> None:
        eye, target = _vector("eye", self.eye), _vector("target", self.target)
        object.__setattr__(self, "eye", tuple(eye))
        object.__setattr__(self, "target", tuple(target))
        object.__setattr__(self, "up", tuple(_vector("up", self.up)))
        for name in ("fov", "near", "far"):
            if not is_number(getattr(self, name)):
                raise ParameterError(f"camera {name} must be a number (got {getattr(self, name)!r})")
        if not (math.isfinite(self.fov) and 1.0 <= self.fov <= 170.0):
            raise ParameterError(f"fov must be between 1 and 170 degrees (got {self.fov})")
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= MAX_SIDE:
                raise ParameterError(f"image {name} (--size) must be an integer from 1 to {MAX_SIDE} (got {value!r})")
        if not (0 < self.near < self.far and math.isfinite(self.far)):
            raise ParameterError(f"need 0 < near < far (got near={self.near}, far={self.far})")
        look_at(eye, target, np.array(self.up))  # validates the direction

    @property
    def aspect(self) -> float:
        """Width over height."""
        return self.width / self.height

    @cached_property
    def view(self) -> np.ndarray:
        """World-to-eye matrix (computed once, read-only: the camera is immutable)."""
        return _read_only(look_at(np.array(self.eye), np.array(self.target), np.array(self.up)))

    @cached_property
    def projection(self) -> np.ndarray:
        """Eye-to-clip matrix (computed once, read-only, like view)."""
        return _read_only(perspective(self.fov, self.aspect, self.near, self.far))

    def rays(self) -> tuple[np.ndarray, np.ndarray]:
        """(origin (3,), unit directions (H, W, 3)) of the world-space rays through every pixel centre."""
        j, i = np.mgrid[0 : self.height, 0 : self.width]
        ndc_x = 2.0 * (i + 0.5) / self.width - 1.0
        ndc_y = 1.0 - 2.0 * (j + 0.5) / self.height
        tan_half = math.tan(math.radians(self.fov) / 2.0)
        eye_dirs = np.stack([ndc_x * tan_half * self.aspect, ndc_y * tan_half, -np.ones_like(ndc_x)], axis=-1)
        world = eye_dirs @ np.linalg.inv(self.view)[:3, :3].T
        return np.array(self.eye), world / np.linalg.norm(world, axis=-1, keepdims=True)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates (x right, y down, continuous; pixel centres at +0.5) of world ``points`` (N, 3)."""
        pts = np.asarray(points, float).reshape(-1, 3)
        clip = np.c_[pts, np.ones(len(pts))] @ (self.projection @ self.view).T
        ndc = clip[:, :2] / clip[:, 3:4]
        return np.stack([(ndc[:, 0] + 1.0) * 0.5 * self.width, (1.0 - ndc[:, 1]) * 0.5 * self.height], axis=-1)
