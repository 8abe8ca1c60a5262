"""The course's programs, runnable: a "course dialect" pass and a small runner.

The slides write desktop GLSL 3.3 (loose uniforms, combined samplers, ``sampler2DRect``, varyings
without locations). WebGPU takes none of these, so :func:`course_dialect` rewrites a program's
two stages into Vulkan GLSL 4.50 that both compilers accept, changing no line of the slides' code:

* ``#version 330 core`` becomes ``#version 450``;
* loose uniforms (``uniform mat4 projectionMatrix;``) are gathered, in order, into one std140
  block at set 0, binding 0, whose members keep their names;
* ``uniform sampler2D x;`` / ``samplerCube x;`` become a texture and a sampler in set 1 plus
  ``#define x sampler2D(x_texture, x_sampler)``, so ``texture(x, uv)`` reads as written;
* ``uniform sampler2DRect x;`` becomes a 2-D texture addressed in texels: ``texture(x, p)``
  is rewritten to ``x_rect(p)``, a ``texelFetch`` at ``ivec2(p)``;
* ``in``/``out`` without a location get one: vertex inputs by attribute name (vp, norm,
  texCoord, tangent), varyings in the vertex shader's order, matched by name in the fragment
  shader; the fragment output gets location 0;
* ``gl_VertexID`` is renamed ``gl_VertexIndex``.

``relief-wgpu course -o DIR`` renders each program to ``DIR/<slide>.png``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np

from . import mesh as meshes
from . import patterns, shaders
from .camera import Camera, gpu_matrix
from .environment import procedural_cube, rotation, upload_cube
from .errors import ShaderError
from .gpu import COLOR_FORMAT, DEPTH_FORMAT, Gpu, read_texture
from .textures import upload_albedo, upload_height

ATTRIBUTES = {name: location for name, (location, _, _) in meshes.VERTEX_ATTRIBUTES.items()}
OPAQUE = {"sampler2D": ("texture2D", "sampler2D", "2d"), "samplerCube": ("textureCube", "samplerCube", "cube"),
          "sampler2DRect": ("texture2D", "sampler2D", "rect")}
# std140 (size, alignment) in bytes of the uniform types the slides use.
STD140 = {"float": (4, 4), "int": (4, 4), "vec2": (8, 8), "vec3": (12, 16), "vec4": (16, 16), "mat4": (64, 16)}

_UNIFORM = re.compile(r"^\s*uniform\s+(\w+)\s+(\w+)\s*;\s*(//.*)?$")
_INOUT = re.compile(r"^(\s*)(in|out)\s+(\w+)\s+(\w+)\s*;\s*(//.*)?$")
_VERSION = re.compile(r"^\s*#\s*version\b.*$")


@dataclass
class Interface:
    """What the dialect pass found: the uniform block's members and the textures, in binding order."""

    uniforms: list[tuple[str, str]] = field(default_factory=list)   # (type, name)
    textures: list[tuple[str, str]] = field(default_factory=list)   # (name, "2d" | "cube" | "rect")
    attributes: list[int] = field(default_factory=list)              # vertex input locations used

    def offsets(self) -> tuple[dict[str, int], int]:
        """std140 byte offset of each uniform, and the block's size."""
        offset, result = 0, {}
        for kind, name in self.uniforms:
            if kind not in STD140:
                raise ShaderError(f"course dialect: uniform type {kind} of {name!r} is not supported in a block")
            size, align = STD140[kind]
            offset = -(-offset // align) * align
            result[name] = offset
            offset += size
        return result, max(-(-offset // 16) * 16, 16)


def course_dialect(vertex: str, fragment: str) -> tuple[str, str, Interface]:
    """Rewrite a slide program (vertex, fragment) into Vulkan GLSL 4.50; see the module docstring."""
    interface = Interface()
    varyings: dict[str, int] = {}

    def rewrite(text: str, stage: str) -> str:
        out: list[str] = []
        rect_names: list[str] = []
        for line in text.replace("gl_VertexID", "gl_VertexIndex").splitlines():
            if _VERSION.match(line):
                out.append("#version 450")
                out.append("@@UNIFORMS@@")
                continue
            uniform = _UNIFORM.match(line)
            if uniform:
                kind, name = uniform.group(1), uniform.group(2)
                if kind in OPAQUE:
                    texture_type, combined, dim = OPAQUE[kind]
                    if (name, dim) not in interface.textures:
                        interface.textures.append((name, dim))
                    binding = 2 * interface.textures.index((name, dim))
                    out.append(f"layout(set = 1, binding = {binding}) uniform {texture_type} {name}_texture;")
                    out.append(f"layout(set = 1, binding = {binding + 1}) uniform sampler {name}_sampler;")
                    if dim == "rect":
                        rect_names.append(name)
                        out.append(f"vec4 {name}_rect(vec2 p) {{ return texelFetch(sampler2D({name}_texture, "
                                   f"{name}_sampler), ivec2(p), 0); }}")
                    else:
                        out.append(f"#define {name} {combined}({name}_texture, {name}_sampler)")
                elif (kind, name) not in interface.uniforms:
                    interface.uniforms.append((kind, name))
                continue
            inout = _INOUT.match(line)
            if inout:
                indent, direction, kind, name = inout.group(1), inout.group(2), inout.group(3), inout.group(4)
                if stage == "vert" and direction == "in":
                    if name not in ATTRIBUTES:
                        raise ShaderError(f"course dialect: unknown vertex attribute {name!r}; "
                                          f"the meshes provide {', '.join(ATTRIBUTES)}")
                    location = ATTRIBUTES[name]
                    interface.attributes.append(location)
                elif stage == "frag" and direction == "out":
                    location = 0
                else:
                    if stage == "vert":
                        varyings.setdefault(name, len(varyings))
                    if name not in varyings:
                        raise ShaderError(f"course dialect: fragment input {name!r} is not a vertex output")
                    location = varyings[name]
                line = f"{indent}layout(location = {location}) {direction} {kind} {name};"
            elif stage == "vert" and re.match(r"^\s*layout\s*\(\s*location\s*=\s*(\d+)\s*\)\s*in\s+\w+\s+(\w+)", line):
                interface.attributes.append(int(re.findall(r"location\s*=\s*(\d+)", line)[0]))
            out.append(line)
        result = "\n".join(out) + "\n"
        for name in rect_names:
            result = re.sub(rf"\btexture\s*\(\s*{name}\s*,", f"{name}_rect(", result)
        return result

    vert = rewrite(vertex, "vert")
    frag = rewrite(fragment, "frag")
    members = "".join(f"    {kind} {name};\n" for kind, name in interface.uniforms)
    block = f"layout(std140, set = 0, binding = 0) uniform CourseUniforms {{\n{members}}};" if members else ""
    return vert.replace("@@UNIFORMS@@", block), frag.replace("@@UNIFORMS@@", block), interface


@dataclass(frozen=True)
class CourseProgram:
    """One program of the slides: its files in glsl/course/, the slide, and what it draws."""

    name: str
    slide: str
    mesh: str
    depth_test: bool = True


PROGRAMS = (
    CourseProgram("basic", "glsl-tutorial-variables", "cube"),
    CourseProgram("bump", "bump-normal-mapping-shader-implementation", "plane"),
    CourseProgram("skybox", "cube-map-rendering", "cube", depth_test=False),
    CourseProgram("reflect", "environment-map-based-reflection", "sphere"),
)


def program_sources(program: CourseProgram) -> tuple[str, str, Interface]:
    """The dialect-rewritten stages of ``program``."""
    root = shaders.glsl_root() / "course"
    try:
        vertex = (root / f"{program.name}.vert").read_text(encoding="utf-8")
        fragment = (root / f"{program.name}.frag").read_text(encoding="utf-8")
    except OSError as exc:
        raise ShaderError(f"course program {program.name!r}: {exc}") from exc
    return course_dialect(vertex, fragment)


def compile_program(gpu: Gpu, program: CourseProgram, compiler: str) -> tuple[object, object, Interface]:
    """(vertex module, fragment module, interface) of ``program``."""
    vert, frag, interface = program_sources(program)
    modules = [
        shaders.create_module(gpu.device, shaders.Source(f"course/{program.name}.{stage}", stage, text,
                                                         tuple((f"course/{program.name}.{stage}", i + 1)
                                                               for i in range(text.count("\n")))), compiler)
        for stage, text in (("vert", vert), ("frag", frag))
    ]
    return modules[0], modules[1], interface


def _uniform_values(camera: Camera, size: int) -> dict[str, np.ndarray]:
    depth_scale = 0.08
    return {
        "projectionMatrix": gpu_matrix(camera.projection),
        "viewMatrix": gpu_matrix(camera.view),
        "modelMatrix": gpu_matrix(np.eye(4)),
        "modelCubeMapMatrix": gpu_matrix(rotation((0.0, 30.0, 0.0))),
        "lightPosition": np.array([0.6, 1.2, 0.9], np.float32),
        "eye": np.array(camera.eye, np.float32),
        "alpha": np.array(depth_scale * size, np.float32),   # the slide's α: depth scale in texel units
        "texel": np.array([1.0 / size, 1.0 / size], np.float32),
    }


CAMERAS = {
    "basic": Camera(eye=(1.4, 1.1, 1.8), width=256, height=256),
    "bump": Camera(eye=(0.0, 0.9, 1.1), width=256, height=256),
    "skybox": Camera(eye=(0.0, 0.0, 0.0001), target=(0.3, 0.25, -1.0), fov=70, width=256, height=256),
    "reflect": Camera(eye=(0.0, 0.3, 1.5), width=256, height=256),
}


COURSE_TEXELS = 256  # the bricks pattern the programs sample


@cache
def _course_inputs(gpu: Gpu) -> tuple[dict[str, object], object]:
    """The textures the programs sample, by slide name (uploaded once per device), and a sampler.

    A 2-D sampler the slides name otherwise (displacementMap) reads the albedo."""
    pattern = patterns.make_pattern("bricks", COURSE_TEXELS)
    textures = {"heightMap": upload_height(gpu, pattern.height), "planeSurface": upload_albedo(gpu, pattern.albedo),
                "cube": upload_cube(gpu, procedural_cube("sky"))}
    sampler = gpu.device.create_sampler(mag_filter="linear", min_filter="linear", mipmap_filter="linear")
    return textures, sampler


def render_program(gpu: Gpu, program: CourseProgram, compiler: str = "naga") -> np.ndarray:
    """Render ``program`` at 256² and return the sRGB image (H, W, 4)."""
    import wgpu

    device = gpu.device
    vertex, fragment, interface = compile_program(gpu, program, compiler)
    camera = CAMERAS[program.name]
    offsets, block_size = interface.offsets()
    values = _uniform_values(camera, COURSE_TEXELS)
    block = np.zeros(block_size, np.uint8)
    for name, offset in offsets.items():
        if name not in values:
            raise ShaderError(f"course program {program.name!r}: no value for uniform {name!r}")
        raw = values[name].tobytes()
        block[offset : offset + len(raw)] = np.frombuffer(raw, np.uint8)
    ubo = device.create_buffer_with_data(data=block, usage=wgpu.BufferUsage.UNIFORM)
    stages = wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT
    layout0 = device.create_bind_group_layout(entries=[{"binding": 0, "visibility": stages, "buffer": {}}])
    textures, sampler = _course_inputs(gpu)
    entries1, resources1 = [], []
    for k, (name, dim) in enumerate(interface.textures):
        view_dim = "cube" if dim == "cube" else "2d"
        entries1.append({"binding": 2 * k, "visibility": stages,
                         "texture": {"sample_type": "float", "view_dimension": view_dim}})
        entries1.append({"binding": 2 * k + 1, "visibility": stages, "sampler": {"type": "filtering"}})
        texture = textures["cube"] if dim == "cube" else textures.get(name, textures["planeSurface"])
        resources1.append({"binding": 2 * k, "resource": texture.create_view(dimension=view_dim)})
        resources1.append({"binding": 2 * k + 1, "resource": sampler})
    layout1 = device.create_bind_group_layout(entries=entries1)
    group0 = device.create_bind_group(layout=layout0, entries=[
        {"binding": 0, "resource": {"buffer": ubo, "offset": 0, "size": block_size}}])
    group1 = device.create_bind_group(layout=layout1, entries=resources1)
    mesh = meshes.make_mesh(program.mesh)
    pipeline = device.create_render_pipeline(
        layout=device.create_pipeline_layout(bind_group_layouts=[layout0, layout1]),
        vertex={"module": vertex, "entry_point": "main",
                "buffers": [meshes.vertex_buffer_layout(set(interface.attributes))]},
        # The skybox is seen from inside the cube, so no face is culled for any program.
        primitive={"topology": "triangle-list", "cull_mode": "none"},
        depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": program.depth_test,
                       "depth_compare": "less" if program.depth_test else "always"},
        fragment={"module": fragment, "entry_point": "main", "targets": [{"format": COLOR_FORMAT}]},
    )
    usage = wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC
    size = (camera.width, camera.height, 1)
    color = device.create_texture(size=size, format=COLOR_FORMAT, usage=usage)
    depth = device.create_texture(size=size, format=DEPTH_FORMAT, usage=usage)
    vertices = device.create_buffer_with_data(data=np.ascontiguousarray(mesh.interleaved),
                                              usage=wgpu.BufferUsage.VERTEX)
    indices = device.create_buffer_with_data(data=np.ascontiguousarray(mesh.indices.reshape(-1)),
                                             usage=wgpu.BufferUsage.INDEX)
    encoder = device.create_command_encoder()
    rpass = encoder.begin_render_pass(
        color_attachments=[{"view": color.create_view(), "clear_value": (0.02, 0.025, 0.035, 1.0),
                            "load_op": "clear", "store_op": "store"}],
        depth_stencil_attachment={"view": depth.create_view(), "depth_clear_value": 1.0, "depth_load_op": "clear",
                                  "depth_store_op": "store"},
    )
    rpass.set_pipeline(pipeline)
    rpass.set_bind_group(0, group0)
    rpass.set_bind_group(1, group1)
    rpass.set_vertex_buffer(0, vertices)
    rpass.set_index_buffer(indices, "uint32")
    rpass.draw_indexed(mesh.indices.size)
    rpass.end()
    device.queue.submit([encoder.finish()])
    return read_texture(device, color, 4, np.uint8)


def render_all(gpu: Gpu, folder: Path, compiler: str = "naga") -> list[Path]:
    """Render every program to ``folder/<slide>.png``; returns the paths."""
    from . import images

    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for program in PROGRAMS:
        path = folder / f"{program.slide}.png"
        images.save_png(path, render_program(gpu, program, compiler))
        paths.append(path)
    return paths
