"""The course's slide programs, run by the same runner as ``relief-wgpu glsl``.

Each program is a .vert/.frag pair in ``glsl/course/`` written as on the slides (desktop GLSL
3.30); :mod:`relief_wgpu.glsl_dialect` makes it WebGPU GLSL and :mod:`relief_wgpu.program`
binds the well-known uniforms and the course's textures. ``relief-wgpu course -o DIR`` renders
each to ``DIR/<slide>.png``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import shaders
from .camera import Camera
from .glsl_dialect import Translation, translate
from .gpu import Gpu
from .program import ProgramOptions, runner_for


@dataclass(frozen=True)
class CourseProgram:
    """One program of the slides: its files in glsl/course/, the slide, and what it draws."""

    name: str
    slide: str
    mesh: str
    camera: Camera
    depth_test: bool = True

    def files(self) -> tuple[Path, Path]:
        """The program's vertex and fragment files."""
        root = shaders.glsl_root() / "course"
        return root / f"{self.name}.vert", root / f"{self.name}.frag"


PROGRAMS = (
    CourseProgram("basic", "glsl-tutorial-variables", "cube", Camera(eye=(1.4, 1.1, 1.8), width=256, height=256)),
    CourseProgram("bump", "bump-normal-mapping-shader-implementation", "plane",
                  Camera(eye=(0.0, 0.9, 1.1), width=256, height=256)),
    # The skybox is seen from inside the cube: no depth test, and (as for every program) no culling.
    CourseProgram("skybox", "cube-map-rendering", "cube",
                  Camera(eye=(0.0, 0.0, 0.0001), target=(0.3, 0.25, -1.0), fov=70, width=256, height=256),
                  depth_test=False),
    CourseProgram("reflect", "environment-map-based-reflection", "sphere",
                  Camera(eye=(0.0, 0.3, 1.5), width=256, height=256)),
)


def program_translation(program: CourseProgram) -> Translation:
    """The dialect's translation of ``program``."""
    return translate(*program.files())


def compile_program(gpu: Gpu, program: CourseProgram, compiler: str) -> tuple[object, object]:
    """(vertex module, fragment module) of ``program``."""
    return runner_for(gpu).modules(program_translation(program), compiler)


def render_program(gpu: Gpu, program: CourseProgram, compiler: str = "naga") -> np.ndarray:
    """Render ``program`` and return the sRGB image (H, W, 4): lit in linear light with sRGB textures
    and framebuffer, as the renderer's images are; textures clamp at the edges."""
    options = ProgramOptions(mesh=program.mesh, depth_test=program.depth_test, wrap="clamp", compiler=compiler,
                             srgb=True)
    return runner_for(gpu).render(program_translation(program), program.camera, options).color


def render_all(gpu: Gpu, folder: Path, compiler: str = "naga") -> list[Path]:
    """Render every program to ``folder/<slide>.png``; returns the paths."""
    from . import images

    images.make_folder(folder, "course -o", "give a folder for the PNGs")
    paths = []
    for program in PROGRAMS:
        path = folder / f"{program.slide}.png"
        images.save_png(path, render_program(gpu, program, compiler))
        paths.append(path)
    return paths
