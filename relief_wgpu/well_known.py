"""Uniforms a program may declare without being given a value: the course's, glslViewer's and
Shadertoy's names, computed from the camera, the light, the clock and the bound textures.

Matrices follow GL: the projection maps eye depth to clip z in [-1, 1] (the dialect maps it to
WebGPU's [0, 1] after the user's ``main``), and values are handed over column-major.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .camera import Camera
from .environment import rotation
from .glsl_names import COMPAT_MATRICES, COMPAT_VARIANTS

COURSE_DEPTH_SCALE = 0.08   # the slides' alpha: depth scale in texel units of the height map
COURSE_LIGHT = (0.6, 1.2, 0.9)


@dataclass(frozen=True)
class Frame:
    """What the well-known uniforms are computed from."""

    camera: Camera
    light: tuple[float, float, float] = COURSE_LIGHT
    time: float = 0.0
    frame: int = 0
    mouse: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    model: np.ndarray = field(default_factory=lambda: np.eye(4))
    texture_sizes: dict[str, tuple[int, ...]] = field(default_factory=dict)   # name -> (w, h[, d])

    @property
    def gl_projection(self) -> np.ndarray:
        """The camera's projection with GL's clip z in [-1, 1]."""
        p = self.camera.projection.copy()
        p[2] = 2.0 * p[2] - p[3]
        return p

    @property
    def model_view(self) -> np.ndarray:
        """View times model."""
        return self.camera.view @ self.model

    def height_texels(self) -> int:
        """The height map's width in texels (the slides' alpha and texel are in its units)."""
        size = self.texture_sizes.get("heightMap")
        return size[0] if size else 256


def _normal_matrix(frame: Frame) -> np.ndarray:
    return np.linalg.inv(frame.model_view[:3, :3]).T


Entry = tuple[tuple[str, ...], Callable[[Frame, str], np.ndarray]]


# name -> (allowed types, value for each type). A value is a float array; a matrix is the (rows, columns)
# matrix as written in mathematics, packed column-major by the caller.
def _matrix(get: Callable[[Frame], np.ndarray]) -> Entry:
    def value(frame: Frame, type_name: str) -> np.ndarray:
        m = get(frame)
        n = 3 if type_name == "mat3" else 4
        out = np.eye(n)
        k = min(n, m.shape[0])
        out[:k, :k] = m[:k, :k]
        return out
    return ("mat4", "mat3"), value


def _point(get: Callable[[Frame], np.ndarray]) -> Entry:
    def value(frame: Frame, type_name: str) -> np.ndarray:
        p = get(frame)
        return np.append(p, 1.0) if type_name == "vec4" else p
    return ("vec3", "vec4"), value


def _fixed(type_name: str, get: Callable[[Frame], object]) -> Entry:
    return (type_name,), lambda frame, _: np.asarray(get(frame), float)


WELL_KNOWN: dict[str, Entry] = {
    # the course's
    "projectionMatrix": _matrix(lambda f: f.gl_projection),
    "viewMatrix": _matrix(lambda f: f.camera.view),
    "modelMatrix": _matrix(lambda f: f.model),
    "modelViewMatrix": _matrix(lambda f: f.model_view),
    "modelViewProjectionMatrix": _matrix(lambda f: f.gl_projection @ f.model_view),
    "normalMatrix": _matrix(_normal_matrix),
    "modelCubeMapMatrix": _matrix(lambda f: rotation((0.0, 30.0, 0.0))),
    "eye": _point(lambda f: np.array(f.camera.eye)),
    "lightPosition": _point(lambda f: np.array(f.light)),
    "alpha": _fixed("float", lambda f: COURSE_DEPTH_SCALE * f.height_texels()),
    "texel": _fixed("vec2", lambda f: (1.0 / f.height_texels(), 1.0 / f.height_texels())),
    # glslViewer's
    "u_time": _fixed("float", lambda f: f.time),
    "u_delta": _fixed("float", lambda f: 1.0 / 60.0),
    "u_frame": _fixed("int", lambda f: f.frame),
    "u_resolution": _fixed("vec2", lambda f: (f.camera.width, f.camera.height)),
    "u_mouse": _fixed("vec2", lambda f: f.mouse[:2]),
    "u_date": _fixed("vec4", lambda f: (2000.0, 0.0, 1.0, f.time)),
    "u_camera": _point(lambda f: np.array(f.camera.eye)),
    "u_light": _point(lambda f: np.array(f.light)),
    "u_projectionMatrix": _matrix(lambda f: f.gl_projection),
    "u_viewMatrix": _matrix(lambda f: f.camera.view),
    "u_modelMatrix": _matrix(lambda f: f.model),
    "u_modelViewProjectionMatrix": _matrix(lambda f: f.gl_projection @ f.model_view),
    "u_normalMatrix": _matrix(_normal_matrix),
    # LearnOpenGL's
    "model": _matrix(lambda f: f.model),
    "view": _matrix(lambda f: f.camera.view),
    "projection": _matrix(lambda f: f.gl_projection),
    "viewPos": _point(lambda f: np.array(f.camera.eye)),
    "lightPos": _point(lambda f: np.array(f.light)),
    # Shadertoy's
    "iTime": _fixed("float", lambda f: f.time),
    "iTimeDelta": _fixed("float", lambda f: 1.0 / 60.0),
    "iFrame": _fixed("int", lambda f: f.frame),
    "iFrameRate": _fixed("float", lambda f: 60.0),
    "iResolution": _fixed("vec3", lambda f: (f.camera.width, f.camera.height, 1.0)),
    "iMouse": _fixed("vec4", lambda f: f.mouse),
    "iDate": _fixed("vec4", lambda f: (2000.0, 0.0, 1.0, f.time)),
    "iSampleRate": _fixed("float", lambda f: 44100.0),   # Shadertoy's sound rate
    # the GLSL 1.10 fixed-function matrices, as the dialect names them
    **{f"relief_{name}{variant}": _matrix(lambda f, get=get, apply=apply: apply(get(f)))
       for name, get in zip(COMPAT_MATRICES, (lambda f: f.model_view, lambda f: f.gl_projection,
                                              lambda f: f.gl_projection @ f.model_view), strict=True)
       for variant, apply in zip(COMPAT_VARIANTS, (lambda m: m, np.linalg.inv, np.transpose,
                                                   lambda m: np.linalg.inv(m).T), strict=True)},
    "relief_gl_NormalMatrix": _matrix(_normal_matrix),
    "relief_viewport": _fixed("vec2", lambda f: (f.camera.width, f.camera.height)),
}


def well_known_value(name: str, type_name: str, array: int | None, frame: Frame) -> np.ndarray | None:
    """The value of well-known uniform ``name`` declared as ``type_name`` (None: not well known);
    a ValueError naming the types it may have when it is declared otherwise."""
    if name.endswith("Resolution") and name[:-len("Resolution")] in frame.texture_sizes and array is None:
        size = frame.texture_sizes[name[:-len("Resolution")]]
        if type_name not in ("vec2", "vec3"):
            raise ValueError(f"{name} is the size of texture {name[:-10]!r}: declare it vec2 or vec3")
        return np.array((*size[:2], 1.0)[: int(type_name[-1])], float)
    if name == "iChannelResolution":
        if (type_name, array) != ("vec3", 4):
            raise ValueError("iChannelResolution is Shadertoy's vec3[4]")
        return np.array([[*frame.texture_sizes.get(f"iChannel{k}", (0, 0))[:2], 1.0] for k in range(4)], float)
    if name not in WELL_KNOWN:
        return None
    types, value = WELL_KNOWN[name]
    if type_name not in types or array is not None:
        raise ValueError(f"{name} is a well-known uniform of type {' or '.join(types)}; it is declared "
                         f"{type_name}{'[]' if array else ''}")
    return value(frame, type_name)

