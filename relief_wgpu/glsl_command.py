"""``relief-wgpu glsl``: run the user's own GLSL program, headless to a PNG or in a window."""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import ParameterError, ShaderError
from .well_known import COURSE_LIGHT


def add_parser(sub: argparse._SubParsersAction, vector: object, size: object) -> None:
    """Register ``glsl`` and its options."""
    from .camera import Camera

    cam = Camera()
    p = sub.add_parser("glsl", help="run your own GLSL program: PROGRAM.vert PROGRAM.frag, or PROGRAM.frag alone",
                       description="Render a course-style GLSL program (any version, 1.10 to 4.60) through the course "
                                   "dialect. With a fragment stage alone, it is drawn over the whole image.")
    p.add_argument("files", nargs="+", metavar="FILE", help="the .vert and .frag files (any order), or one .frag")
    p.add_argument("-o", "--output", help="PNG to write (headless)")
    p.add_argument("--view", action="store_true", help="open a window that reloads the program when a file is saved")
    p.add_argument("--mesh", default="plane", help="plane|grid|cube|sphere|torus|cylinder or FILE.obj")
    p.add_argument("--eye", type=vector, default=cam.eye, help="camera position x,y,z")
    p.add_argument("--target", type=vector, default=cam.target, help="point looked at x,y,z")
    p.add_argument("--fov", type=float, default=cam.fov, help="vertical field of view, degrees")
    p.add_argument("--size", type=size, default=(cam.width, cam.height), help="image size WxH or N")
    p.add_argument("--light", type=vector, default=COURSE_LIGHT, help="lightPosition / u_light x,y,z")
    add_program_options(p)
    p.add_argument("--compiler", default=None, choices=("naga", "glslang", "both"),
                   help="GLSL compiler; both renders with each and fails if the images differ")
    p.add_argument("--adapter", help="use the adapter whose name contains this")
    p.add_argument("--frames", type=int, help="with --view: draw this many frames, then exit")
    p.add_argument("--screenshot", help="with --view: write the last frame to this PNG")
    p.add_argument("--poll", type=float, default=0.25, help="with --view: seconds between checks for saved files")
    p.set_defaults(func=cmd_glsl)


def add_program_options(p: argparse.ArgumentParser) -> None:
    """What a program is drawn with besides the camera, mesh and light: ``glsl``'s options, and
    ``web --program``'s (program_args and program_options read them)."""
    from .program import CULL_MODES, WRAP_MODES

    p.add_argument("--cull", default="none", choices=CULL_MODES, help="face culling (default none, as in GL)")
    p.add_argument("--no-depth", action="store_true", help="no depth test")
    p.add_argument("--srgb", action="store_true",
                   help="decode colour textures from sRGB and encode the output (GL_FRAMEBUFFER_SRGB); default: "
                        "values pass as stored, as in GL")
    p.add_argument("--wrap", default="repeat", choices=WRAP_MODES, help="texture addressing (GL's default: repeat)")
    p.add_argument("--texture", action="append", default=[], metavar="NAME=FILE",
                   help="bind a sampler: FILE (sRGB colour), linear:FILE, height:FILE, "
                        "pattern:NAME[:albedo|height|depth|normal], VOLUME.npy (sampler3D)")
    p.add_argument("--cubemap", action="append", default=[], metavar="NAME=SPEC",
                   help="bind a samplerCube: sky, faces, a folder of six faces or an equirectangular image")
    p.add_argument("--uniform", action="append", default=[], metavar="NAME=VALUE",
                   help="a uniform's value: a number, x,y,z, true/false; matrices column-major (4/9/16 numbers)")
    p.add_argument("--uniforms", metavar="FILE.toml", help="uniform values, one `name = value` per line")
    p.add_argument("--subroutine", action="append", default=[], metavar="NAME=FUNCTION",
                   help="the function a subroutine uniform calls (default: the first declared)")
    p.add_argument("--time", type=float, default=0.0, help="seconds: u_time / iTime")


@dataclass
class ProgramArgs:
    """A ``glsl`` invocation, checked: the files, and what the program is drawn with."""

    vertex: Path | None
    fragment: Path
    uniforms: dict[str, object] = field(default_factory=dict)
    textures: dict[str, str] = field(default_factory=dict)
    subroutines: dict[str, str] = field(default_factory=dict)
    light: tuple[float, float, float] = COURSE_LIGHT   # lightPosition / u_light
    time: float = 0.0                                  # iTime / u_time (the viewer's start)


OTHER_STAGES = {".geom": "geometry shaders", ".gs": "geometry shaders", ".tesc": "tessellation shaders",
                ".tese": "tessellation shaders", ".comp": "compute shaders"}


def split_files(files: list[str]) -> tuple[Path | None, Path]:
    """(vertex, fragment) from one or two paths, told apart by suffix (.vert/.vs, .frag/.fs/.glsl)."""
    vertex_suffixes, fragment_suffixes = (".vert", ".vs"), (".frag", ".fs", ".glsl")
    other = next((f for f in files if Path(f).suffix.lower() in OTHER_STAGES), None)
    if other is not None:
        raise ParameterError(f"{other}: {OTHER_STAGES[Path(other).suffix.lower()]} are not supported (WebGPU has "
                             "vertex and fragment stages only): give the .vert and .frag")
    if len(files) > 2:
        raise ParameterError(f"give one fragment file or a vertex and a fragment file (got {len(files)} files)")
    paths = [Path(f) for f in files]
    for p in paths:
        if p.suffix.lower() not in vertex_suffixes + fragment_suffixes:
            raise ParameterError(f"{p}: name a vertex stage *.vert and a fragment stage *.frag (or *.glsl)")
    vertices = [p for p in paths if p.suffix.lower() in vertex_suffixes]
    fragments = [p for p in paths if p.suffix.lower() in fragment_suffixes]
    if len(fragments) != 1 or len(vertices) > 1:
        raise ParameterError(f"need exactly one fragment stage (*.frag) and at most one vertex stage (*.vert); got "
                             f"{', '.join(map(str, paths))}")
    for p in paths:
        if not p.is_file():
            raise ShaderError(f"{p}: no such shader file: check the path")
    return (vertices[0] if vertices else None), fragments[0]


def _pairs(items: list[str], option: str) -> dict[str, str]:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise ParameterError(f"{option} {item!r}: give NAME=VALUE")
        out[name.strip()] = value.strip()
    return out


def program_args(args: argparse.Namespace) -> ProgramArgs:
    """The files, uniforms, textures and subroutines of ``args``, checked."""
    from .uniform_values import load_uniform_file, parse_assignments

    vertex, fragment = split_files(args.files)
    uniforms = load_uniform_file(args.uniforms) if args.uniforms else {}
    uniforms.update(parse_assignments(args.uniform))
    textures = _pairs(args.texture, "--texture")
    textures.update(_pairs(args.cubemap, "--cubemap"))
    if not all(math.isfinite(v) for v in args.light) or not math.isfinite(args.time):
        raise ParameterError("--light and --time must be finite numbers")
    return ProgramArgs(vertex, fragment, uniforms, textures, _pairs(args.subroutine, "--subroutine"),
                       tuple(args.light), float(args.time))


def program_options(args: argparse.Namespace, compiler: str) -> object:
    """The ProgramOptions of ``args`` (add_program_options's) drawn with ``compiler``."""
    from .program import ProgramOptions

    return ProgramOptions(mesh=args.mesh, cull=args.cull, depth_test=not args.no_depth, wrap=args.wrap,
                          compiler=compiler, srgb=args.srgb)


def cmd_glsl(args: argparse.Namespace) -> int:
    """Render a user's program to a PNG (``-o``) or a window (``--view``)."""
    from . import images
    from .camera import Camera
    from .glsl_dialect import translate
    from .gpu import get_gpu
    from .program import default_notes, runner_for
    from .shaders import default_compiler

    if not args.output and not args.view:
        raise ParameterError("say where the image goes: -o FILE.png, or --view for a window")
    if args.output and args.view:
        raise ParameterError("-o renders headless and --view opens a window: give one (with --view, "
                             "--screenshot FILE saves the last frame)")
    given = program_args(args)
    ignored = [option for option, used in (("--mesh", args.mesh != "plane"), ("--cull", args.cull != "none")) if used]
    if given.vertex is None and ignored:
        raise ParameterError(f"{ignored[0]}: a fragment stage alone is drawn over the whole image, with no mesh to "
                             "draw or cull: give the program's .vert too, or leave it out")
    camera = Camera(eye=args.eye, target=args.target, fov=args.fov, width=args.size[0], height=args.size[1])
    compilers = ["naga", "glslang"] if args.compiler == "both" else [args.compiler or default_compiler()]
    if args.output:
        images.check_png_output(args.output)
    translation = translate(given.vertex, given.fragment, given.subroutines)
    for warning in translation.interface.warnings + default_notes(translation.interface, given.textures):
        print(warning, file=sys.stderr)
    if args.view:
        from .program_viewer import run_viewer

        return run_viewer(given, camera, program_options(args, compilers[0]), adapter=args.adapter,
                          frames=args.frames, screenshot=args.screenshot, poll=args.poll)
    runner = runner_for(get_gpu(args.adapter))
    results = {}
    for compiler in compilers:
        results[compiler] = runner.render(translation, camera, program_options(args, compiler), given.uniforms,
                                          given.textures, light=given.light, time=given.time).color
    if len(results) == 2:
        worst = int(np.abs(results["naga"].astype(int) - results["glslang"].astype(int)).max())
        if worst:
            raise ShaderError(f"naga and glslang render different images (largest difference {worst}/255): "
                              "one compiler mistranslates this program; report it with the program attached")
        print(f"naga and glslang agree: identical images ({camera.width}x{camera.height})")
    images.save_png(args.output, results[compilers[0]])
    print(args.output)
    return 0
