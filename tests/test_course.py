"""The slides' programs: through the GLSL runner, on both compilers, their images unchanged (goldens)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import compare_golden, image_difference

from relief_wgpu import shaders
from relief_wgpu.course import PROGRAMS, compile_program, program_translation, render_program


def test_course_programs_go_through_the_glsl_runner():
    """The slides' programs are plain user programs: translated by the dialect like any other."""
    translation = program_translation(next(p for p in PROGRAMS if p.name == "bump"))
    assert [t.name for t in translation.interface.textures] == ["heightMap", "displacementMap"]
    assert [u.field.name for u in translation.interface.uniforms["vert"]] == [
        "projectionMatrix", "viewMatrix", "modelMatrix", "lightPosition"]
    assert translation.interface.attributes == {0, 1, 2, 3}


@pytest.mark.parametrize("compiler", shaders.COMPILERS)
@pytest.mark.parametrize("program", PROGRAMS, ids=lambda p: p.name)
def test_every_slide_program_compiles(gpu, program, compiler):
    compile_program(gpu, program, compiler)


@pytest.mark.parametrize("program", PROGRAMS, ids=lambda p: p.name)
def test_slide_programs_render_the_same_on_both_compilers(gpu, program):
    naga = render_program(gpu, program, "naga")
    glslang = render_program(gpu, program, "glslang")
    worst, mean = image_difference(naga, glslang)
    assert worst <= 2 and mean < 0.05
    background = np.array([13, 15, 20])  # BACKGROUND in sRGB, roughly
    covered = np.abs(naga[..., :3].astype(int) - background).max(axis=-1) > 8
    assert covered.mean() > 0.2, "the program drew (almost) nothing"
    compare_golden(f"course-{program.name}", naga)


def test_one_pattern_spec_gives_each_sampler_its_own_channel(gpu):
    """`pattern:bricks` is heights for heightMap and colours elsewhere, whichever asks first: the
    texture cache keeps them apart (it once handed heightMap the albedo cached for another sampler)."""
    from relief_wgpu.program import ProgramRunner

    runner = ProgramRunner(gpu)
    colour = runner.texture("planeSurface", "2d", "pattern:bricks", srgb=True)
    height = runner.texture("heightMap", "2d", "pattern:bricks", srgb=True)
    assert colour.texture.format.startswith("rgba8") and height.texture.format in ("r32float", "r16float")
    assert runner.texture("heightMap", "2d", "pattern:bricks:height", srgb=True) is height


def test_an_array_texture_is_uploaded_once_for_its_content(gpu):
    """A loop that draws frames with the same numpy texture uploads it once (it was uploaded and
    its mips rebuilt every frame); a changed array is a new texture; flipping is a new content."""
    from relief_wgpu.program import ProgramRunner

    runner = ProgramRunner(gpu)
    image = np.zeros((8, 16, 4), np.uint8)
    image[:4] = 255
    first = runner.texture("tex", "2d", image, srgb=False)
    assert runner.texture("other", "2d", image.copy(), srgb=False) is first
    assert runner.texture("tex", "2d", image, srgb=True) is not first
    assert runner.texture("tex", "2d", image, srgb=False, flip=True) is not first
    image[0, 0] = 7
    assert runner.texture("tex", "2d", image, srgb=False) is not first
