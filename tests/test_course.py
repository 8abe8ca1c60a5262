"""The course dialect pass, and every slide program on both compilers."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import compare_golden, image_difference

from relief_wgpu import shaders
from relief_wgpu.course import PROGRAMS, compile_program, course_dialect, render_program
from relief_wgpu.errors import ShaderError

SLIDE_VERT = """#version 330 core
layout(location = 0) in vec3 vp;
in vec3 norm;
uniform mat4 projectionMatrix;
uniform float alpha;
out vec3 normalOut;
out vec2 uvOut;
void main() { normalOut = norm * alpha; uvOut = vp.xy; gl_Position = projectionMatrix * vec4(vp, 1.0); }
"""
SLIDE_FRAG = """#version 330 core
in vec2 uvOut;
in vec3 normalOut;
uniform sampler2D heightMap;
uniform sampler2DRect planeSurface;
uniform samplerCube cubeMap;
uniform vec3 eye;
out vec4 frag_colour;
void main() {
    frag_colour = texture(heightMap, uvOut) + texture( planeSurface , gl_FragCoord.xy)
                + texture(cubeMap, normalOut) + vec4(eye, 0.0);
}
"""


def test_dialect_rewrites_what_webgpu_lacks():
    vert, frag, interface = course_dialect(SLIDE_VERT, SLIDE_FRAG)
    assert vert.startswith("#version 450\n") and frag.startswith("#version 450\n")
    # Loose uniforms of both stages, in order, in one std140 block that both stages declare.
    assert interface.uniforms == [("mat4", "projectionMatrix"), ("float", "alpha"), ("vec3", "eye")]
    assert "uniform CourseUniforms" in vert and vert.count("vec3 eye;") == 1 and frag.count("float alpha;") == 1
    assert interface.offsets() == ({"projectionMatrix": 0, "alpha": 64, "eye": 80}, 96)
    # Combined samplers become texture + sampler; the rectangle texture is read in texels.
    assert interface.textures == [("heightMap", "2d"), ("planeSurface", "rect"), ("cubeMap", "cube")]
    assert "#define heightMap sampler2D(heightMap_texture, heightMap_sampler)" in frag
    assert "#define cubeMap samplerCube(cubeMap_texture, cubeMap_sampler)" in frag
    assert "planeSurface_rect( gl_FragCoord.xy)" in frag and "texelFetch" in frag
    # Varyings are matched by name, whatever order the fragment shader declares them in.
    assert "layout(location = 0) out vec3 normalOut;" in vert and "layout(location = 0) in vec3 normalOut;" in frag
    assert "layout(location = 1) out vec2 uvOut;" in vert and "layout(location = 1) in vec2 uvOut;" in frag
    assert "layout(location = 1) in vec3 norm;" in vert and interface.attributes == [0, 1]
    assert "layout(location = 0) out vec4 frag_colour;" in frag


def test_dialect_names_what_it_cannot_map():
    with pytest.raises(ShaderError, match="unknown vertex attribute 'colour'"):
        course_dialect("#version 330\nin vec3 colour;\nvoid main() {}\n", "#version 330\nvoid main() {}\n")
    with pytest.raises(ShaderError, match="fragment input 'lost' is not a vertex output"):
        course_dialect("#version 330\nvoid main() {}\n", "#version 330\nin vec3 lost;\nvoid main() {}\n")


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
