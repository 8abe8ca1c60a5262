"""relief-wgpu: the GPU relief-mapping techniques of Szirmay-Kalos & Umenhoffer's survey, on wgpu.

Typical use::

    from relief_wgpu import Renderer, Scene
    renderer = Renderer()                     # keeps the device and pipelines
    result = renderer.render(Scene(technique="texture"), aux=("uv", "depth"))
    result.color                              # (H, W, 4) uint8, sRGB
"""

from .camera import Camera
from .errors import ReliefError
from .material import Light
from .renderer import Renderer, RenderResult, Scene, render
from .techniques import REGISTRY, get_technique

__all__ = [
    "REGISTRY",
    "Camera",
    "Light",
    "ReliefError",
    "RenderResult",
    "Renderer",
    "Scene",
    "get_technique",
    "render",
    "run_program",
]
__version__ = "0.1.0"


def __getattr__(name: str) -> object:
    # run_program is imported on first use: the GLSL dialect is not needed to render
    if name == "run_program":
        from .program import run_program

        return run_program
    raise AttributeError(f"module 'relief_wgpu' has no attribute {name!r}")
