"""``relief-wgpu web -o DIR``: a self-contained folder that renders the same scene in a browser's
WebGPU, with nothing installed.

What goes in the folder, all of it made by the renderer's own code paths:

* the WGSL of each technique's stages (two; four for one shaded deferred, Technique.deferred)
  and of a ``--program``'s: the GLSL expanded by the renderer's
  preprocessor with the defines its pipelines get, translated by naga's GLSL front end and WGSL
  back end (the naga the renderer's default compiler is, as WebAssembly: ``naga-wasm``, run by
  Node.js at export time only);
* every map the techniques read, as the renderer built it (albedo and height with their GPU mips,
  normal, offset, max-mip, cone, distance and relaxed cone maps, the GGX-prefiltered cube), read
  back from the device into raw little-endian files;
* the meshes, and ``manifest.json``: the bind-group layouts (``material.BIND_GROUPS``), the three
  uniform blocks' layouts (``material.block_layout``) with the values Python packs, the registry's
  techniques and parameters, the camera, the pipeline state;
* ``index.html`` and one JavaScript module (``relief_wgpu/web/relief.js``) that read the manifest.

The page needs no bundler and no package: a plain static server (``python -m http.server``) is
enough. Only the parameters the Material block holds as they are change live in the page (steps,
refinement, iterations); depth scale, tiling, grid and slices shape the precomputed maps, so
they are fixed at export (export again to change them).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from . import images, shaders
from . import mesh as meshes
from .camera import Camera
from .errors import ImageError, ParameterError, ShaderError
from .glsl_command import ProgramArgs
from .gpu import COLOR_FORMAT, DEPTH_FORMAT, Gpu, read_texture
from .mapcache import read_volume
from .material import (
    BIND_GROUPS,
    DEPTH_GROUP_ENTRIES,
    FRAME_DTYPE,
    MATERIAL_DTYPE,
    MATERIAL_FIELDS,
    OBJECT_DTYPE,
    block_layout,
    layout_entries,
    material_textures,
    pack_frame,
    pack_object,
    placeholder_format,
)
from .program import ProgramOptions
from .renderer import BACKGROUND, MESH_PRIMITIVE, Renderer, Scene, aux_defines, shades_deferred
from .techniques import PARAMETERS, REGISTRY, get_technique

NAGA_WASM = "naga-wasm@30.1.0"   # naga 30, the GLSL front end wgpu-native 29's is one release behind
PAGE_FILES = ("index.html", "relief.js")
# Texel layouts of the formats the renderer's maps use: (channels, numpy type).
TEXEL = {
    "rgba8unorm-srgb": (4, np.uint8), "rgba8unorm": (4, np.uint8), "r32float": (1, np.float32),
    "r16float": (1, np.float16), "rgba16float": (4, np.float16), "rgba32float": (4, np.float32),
    "rg32float": (2, np.float32), "rg16float": (2, np.float16),
}
LIVE_PARAMETERS = ("steps", "min_steps", "refine", "iters")   # held by the Material block as they are


def web_tools_dir() -> Path:
    """Where the export's Node.js tools live: ``$RELIEF_WGPU_WEB_TOOLS``, else ``web/`` in the venv."""
    return Path(os.environ.get("RELIEF_WGPU_WEB_TOOLS") or Path(sys.prefix) / "web")


def naga_entry() -> Path:
    """naga-wasm's Node entry point; ParameterError saying how to install it when it is missing."""
    entry = web_tools_dir() / "node_modules" / "naga-wasm" / "dist" / "node.js"
    if shutil.which("node") is None or not entry.is_file():
        raise ParameterError(f"relief-wgpu web translates the shaders with Node.js and {NAGA_WASM}: install Node.js "
                             f"(apt-get install nodejs npm), then `npm install --prefix {web_tools_dir()} {NAGA_WASM}` "
                             "(make setup does both)")
    return entry


def translate(sources: list[shaders.Source]) -> dict[str, str]:
    """WGSL of each expanded GLSL source, by name (ShaderError naming the file on failure)."""
    request = [{"name": s.name, "stage": {"vert": "vertex", "frag": "fragment"}[s.stage], "source": s.text}
               for s in sources]
    script = Path(__file__).parent / "web" / "translate.mjs"
    proc = subprocess.run(["node", str(script), str(naga_entry())], input=json.dumps(request), capture_output=True,
                          text=True, timeout=300)
    if proc.returncode != 0:
        raise ShaderError(f"the shader translator failed: {proc.stderr.strip()[-2000:]}")
    out = {}
    for result in json.loads(proc.stdout):
        if "error" in result:
            raise ShaderError(f"{result['name']}: naga could not translate it to WGSL: {result['error']}")
        out[result["name"]] = result["wgsl"]
    return out


def _texture_levels(gpu: Gpu, texture: object) -> tuple[list[np.ndarray], int]:
    """Every level (and layer) of a texture as arrays, and its layer count."""
    fmt = texture.format
    if fmt not in TEXEL:
        raise ParameterError(f"relief-wgpu web cannot export a {fmt} texture ({texture.label or 'unnamed'})")
    channels, dtype = TEXEL[fmt]
    if texture.dimension == "3d":   # one level: the distance map, a program's sampler3D volume
        return [read_volume(gpu, texture, channels, dtype)], 1
    layers = texture.size[2]
    levels = []
    for level in range(texture.mip_level_count):
        levels += [read_texture(gpu.device, texture, channels, dtype, mip_level=level, layer=layer)
                   for layer in range(layers)]
    return levels, layers


def _write_texture(out: Path, name: str, gpu: Gpu, texture: object, dimension: str) -> dict:
    levels, layers = _texture_levels(gpu, texture)
    data = b"".join(np.ascontiguousarray(level).tobytes() for level in levels)
    (out / "maps" / f"{name}.bin").write_bytes(data)
    w, h, d = texture.size
    return {"file": f"maps/{name}.bin", "format": texture.format, "dimension": dimension, "size": [w, h, d],
            "mipLevelCount": texture.mip_level_count, "layers": layers, "bytesPerTexel":
            TEXEL[texture.format][0] * np.dtype(TEXEL[texture.format][1]).itemsize}


def _program(out: Path, gpu: Gpu, program: ProgramArgs, camera: Camera,
             options: ProgramOptions) -> tuple[dict, list[shaders.Source]]:
    """The manifest entry of a GLSL program run through the course dialect as ``relief-wgpu glsl``
    runs it (its uniforms, textures, subroutines and light), and its two translated
    sources to turn into WGSL."""
    from .glsl_dialect import translate as dialect
    from .program import NagaLacksError, runner_for

    translation = dialect(program.vertex, program.fragment, program.subroutines)
    try:
        draw = runner_for(gpu).prepare(translation, camera, options, program.uniforms, program.textures,
                                       light=program.light, time=program.time)
    except NagaLacksError as exc:   # --compiler glslang would not help: the browser translates with naga
        raise ShaderError(f"{exc.naga_message}\n    (glslang compiles this stage, but the page translates it "
                          "with naga, in the browser: reword it for naga's GLSL front end)") from None
    blocks = {}
    for stage, binding in (("vert", 0), ("frag", 1)):
        if stage in draw.blocks:
            (out / "maps" / f"program-block-{binding}.bin").write_bytes(draw.blocks[stage].tobytes())
            blocks[binding] = f"maps/program-block-{binding}.bin"
    entry = {
        "name": f"program: {program.fragment.stem}",
        "vertex": "shaders/program.vertex.wgsl", "fragment": "shaders/program.fragment.wgsl",
        "fullscreen": translation.interface.fullscreen,
        "mesh": None if translation.interface.fullscreen else _mesh_files(
            out, f"program-{Path(options.mesh).stem}-{meshes.GRID_SUBDIV}", meshes.program_mesh(options.mesh)),
        "vertexLayout": meshes.vertex_buffer_layout(translation.interface.attributes),
        "bindGroups": [[{k: (int(v) if k == "visibility" else v) for k, v in e.items()} for e in entries]
                       for entries in draw.entries],
        "blocks": blocks,
        "textures": [{"binding": binding, **_write_texture(out, f"program-{binding}", gpu, texture, dimension)}
                     for binding, texture, dimension in draw.textures],
        "wrap": "repeat" if options.wrap == "repeat" else "clamp-to-edge",
        "cullMode": options.cull, "depthTest": options.depth_test, "colorFormat": options.target_format,
    }
    return entry, [replace(translation.vertex, name="program.vertex"),
                   replace(translation.fragment, name="program.fragment")]


FLOAT32_FORMATS = {"r32float", "rg32float", "rgba32float"}


def _features(textures: dict[str, dict], program_entry: dict | None) -> list[str]:
    """The WebGPU features the page's device needs: float32-filterable where a 32-bit float map
    is bound for filtering (this device filters them, so the maps were made in those formats)."""
    formats = {textures[name]["format"] for name, kind, sample, _ in BIND_GROUPS[1][1]
               if kind == "texture" and sample == "float"}
    if program_entry:
        layout = {e["binding"]: e for e in program_entry["bindGroups"][1]}
        formats |= {t["format"] for t in program_entry["textures"]
                    if layout[t["binding"]]["texture"]["sample_type"] == "float"}
    return ["float32-filterable"] if formats & FLOAT32_FORMATS else []


def _mesh_files(out: Path, key: str, mesh: meshes.Mesh) -> dict:
    vertices = np.ascontiguousarray(mesh.interleaved, np.float32)
    indices = np.ascontiguousarray(mesh.indices, np.uint32).reshape(-1)
    # The page fetches them by URL: an OBJ's name with "#", "?" or "%" would end or escape it.
    name = re.sub(r"[^A-Za-z0-9._-]", "_", key)
    if name != key:
        name += "-" + hashlib.sha256(key.encode()).hexdigest()[:8]   # "a#1" and "a_1" stay apart
    (out / "maps" / f"mesh-{name}.vertices.bin").write_bytes(vertices.tobytes())
    (out / "maps" / f"mesh-{name}.indices.bin").write_bytes(indices.tobytes())
    return {"key": key, "vertices": f"maps/mesh-{name}.vertices.bin", "indices": f"maps/mesh-{name}.indices.bin",
            "indexCount": int(indices.size)}


def _values(dtype: np.dtype, packed: bytes) -> dict[str, list[float]]:
    block = np.frombuffer(packed, dtype)[0]
    return {name: np.atleast_1d(block[name]).tolist() for name in dtype.names}


def export_web(out: str | Path, scene: Scene, techniques: list[str] | None = None,
               renderer: Renderer | None = None, program: ProgramArgs | None = None,
               program_options: ProgramOptions | None = None) -> Path:
    """Write the page of ``scene`` for ``techniques`` (default: the whole registry) into ``out``;
    with ``program`` (its files, uniforms, textures: glsl_command.program_args), also that GLSL
    program, run through the course dialect as ``relief-wgpu glsl`` runs it. The folder is
    built beside ``out`` and moved into place whole (replacing an earlier export), so a failure
    leaves no half-written page."""
    out = Path(out)
    if out.is_symlink() and out.is_dir():   # the page goes into the folder it names; the link stays
        out = out.resolve()
    if out.exists() and not out.is_dir():
        raise ParameterError(f"-o {out}: is a file; give a folder for the page")
    _check_replaceable(out)
    made = [folder for folder in out.absolute().parents if not folder.exists()]   # removed again on failure
    blocking = next((folder for folder in out.absolute().parents if folder.exists()), None)
    if blocking is not None and not blocking.is_dir():
        raise ParameterError(f"-o {out}: '{blocking}' is a file, not a folder: give a path below a folder")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        images.remove_stale_temporaries(out.parent)   # the build folders of exports killed here
        building = Path(tempfile.mkdtemp(prefix=_temporary_prefix(out), suffix=".tmp.d", dir=out.parent))
        building.chmod(images.new_mode(folder=True))   # a page to serve: readable as any folder
    except OSError as exc:
        raise ParameterError(f"-o {out}: cannot create a folder there ({exc.strerror or exc})") from None
    try:
        try:
            _export(building, scene, techniques, renderer, program, program_options)
        except OSError as exc:   # a full disk, say: one message, as render gives
            raise ImageError(f"-o {out}: cannot write the page ({exc.strerror or exc}): check the disk has "
                             "space and the folder is writable") from None
        _move_into_place(building, out)
    except BaseException:
        shutil.rmtree(building, ignore_errors=True)
        for folder in made:   # deepest first: the folders this export made for itself
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise
    return out


def _temporary_prefix(out: Path) -> str:
    """The start of this process's temporary folders beside ``out``: hidden, and named as
    images.atomic_write names its files, so a killed export's are swept by the next one."""
    host, pid = images.temp_owner()
    return f".{out.name}.{host}-{pid}."


def _move_into_place(building: Path, out: Path) -> None:
    """Rename the built page onto ``out``, an earlier page first renamed aside and then removed: a
    kill leaves either page whole (and temporaries the next export sweeps), never half of one.
    Another export finishing meanwhile (the same -o) is moved aside in turn."""
    for _ in range(8):
        aside = Path(tempfile.mkdtemp(prefix=_temporary_prefix(out), suffix=".tmp.d", dir=out.parent))
        with contextlib.suppress(FileNotFoundError):   # another export moved it first
            os.replace(out, aside)
        try:
            building.rename(out)
            return
        except OSError:   # another export's page landed between the two renames
            continue
        finally:
            shutil.rmtree(aside, ignore_errors=True)
    raise ImageError(f"-o {out}: other exports kept replacing the page: run one export at a time")


PAGE_ENTRIES = frozenset({"index.html", "relief.js", "manifest.json", "maps", "shaders"})   # what an export writes


def _check_replaceable(out: Path) -> None:
    """ParameterError unless ``out`` may be replaced by a page: missing, empty, or an earlier page
    (its manifest says so), and neither the working directory nor one above it."""
    if not out.is_dir():
        return
    if Path.cwd().resolve().is_relative_to(out.resolve()):
        raise ParameterError(f"-o {out}: is the working directory or holds it; give a folder for the page")
    try:
        earlier = json.loads((out / "manifest.json").read_text())
        earlier = earlier if isinstance(earlier, dict) and earlier.get("generator") == "relief-wgpu web" else None
    except (OSError, ValueError):
        earlier = None
    if earlier is None and any(out.iterdir()):
        raise ParameterError(f"-o {out}: holds other files, which the page would replace; give a new or empty "
                             "folder (or one an earlier `relief-wgpu web` wrote)")
    # An earlier page is replaced whole: so nothing else may have been put in its folder since.
    written = set(earlier.get("files", [])) if earlier is not None else set()
    added = sorted(p.name + ("/" if p.is_dir() else "") for p in out.iterdir() if p.name not in PAGE_ENTRIES)
    added += sorted(f"{folder}/{p.name}" for folder in ("maps", "shaders") if (out / folder).is_dir()
                    for p in (out / folder).iterdir()
                    if not p.is_file() or (written and f"{folder}/{p.name}" not in written))
    if added:
        raise ParameterError(f"-o {out}: an earlier page, but it holds {', '.join(added[:3])}"
                             f"{', ...' if len(added) > 3 else ''} too, which replacing the page would delete: "
                             "move them out, or give a new folder")


def _export(out: Path, scene: Scene, techniques: list[str] | None, renderer: Renderer | None,
            program: ProgramArgs | None, program_options: ProgramOptions | None) -> None:
    names = techniques or [t.name for t in REGISTRY]
    for name in names:
        get_technique(name)
    renderer = renderer or Renderer()
    scenes = {name: replace(scene, technique=name).validated() for name in names}
    draws = {name: renderer.draw_inputs(s) for name, s in scenes.items()}   # builds every map
    (out / "maps").mkdir(parents=True, exist_ok=True)
    (out / "shaders").mkdir(exist_ok=True)

    # Shaders: the renderer's sources with its pipelines' defines (colour only: no aux targets);
    # a vertex shader, which takes none, once for all the techniques that share it.
    sources, files = [], {}
    for name, draw in draws.items():
        technique = draw.technique
        defines = {**aux_defines(False), **draw.constants}
        stages = [("vertex", technique.vertex), ("fragment", technique.fragment)]
        if shades_deferred(draw):   # as Renderer.encode draws it: depth, then a pass shading each pixel once
            stages += [("deferred vertex", "grid_screen.vert"), ("deferred fragment", technique.deferred)]
        for stage, path in stages:
            kind = stage.split()[-1]
            shader = f"{Path(path).stem if kind == 'vertex' else name}.{stage.replace(' ', '-')}"
            if f"shaders/{shader}.wgsl" not in files.values():
                sources.append(replace(shaders.preprocess(path, defines if kind == "fragment" else None), name=shader))
            files[(name, stage)] = f"shaders/{shader}.wgsl"
    skybox = scene.shows_skybox
    if skybox:
        for stage, path in (("vertex", "skybox.vert"), ("fragment", "skybox.frag")):
            sources.append(replace(shaders.preprocess(path, aux_defines(False)), name=f"skybox.{stage}"))
            files[("skybox", stage)] = f"shaders/skybox.{stage}.wgsl"
    program_entry = None
    if program:
        program_entry, program_sources = _program(out, renderer.gpu, program, scene.camera,
                                                  program_options or ProgramOptions())
        sources += program_sources
        for stage in ("vertex", "fragment"):
            files[("program", stage)] = program_entry[stage]
    wgsl = translate(sources)
    if program:
        # GLSL lets a program sample with implicit derivatives anywhere (a parallax loop that stops
        # on what it reads); WGSL refuses that in non-uniform control flow unless told not to, as
        # naga and Vulkan in `relief-wgpu glsl` do not check it.
        wgsl["program.fragment"] = "diagnostic(off, derivative_uniformity);\n" + wgsl["program.fragment"]
    for file in set(files.values()):
        (out / file).write_text(wgsl[Path(file).name.removesuffix(".wgsl")])

    # Maps: the one material every technique of the scene shares, all its maps built by now.
    material = draws[names[-1]].material
    if any(draw.material is not material for draw in draws.values()):
        raise ParameterError("the maps of these techniques do not fit the renderer's material cache together: "
                             "export fewer techniques (-t) at a time")
    textures = {}
    for _, binding, field, dimension in material_textures():
        texture = getattr(material.maps, field)
        if texture is None:
            textures[binding] = {"placeholder": True, "format": placeholder_format(binding),
                                 "dimension": dimension}
        else:
            textures[binding] = _write_texture(out, binding, renderer.gpu, texture, dimension)

    # Meshes, one per (mesh, grid) the techniques draw.
    mesh_files = {}
    for draw in draws.values():
        key = f"{Path(draw.mesh).stem}-{draw.subdiv}"
        if key not in mesh_files:
            mesh_files[key] = _mesh_files(out, key, meshes.make_mesh(draw.mesh, draw.subdiv))

    camera = scene.camera
    manifest = {
        "generator": "relief-wgpu web",
        "features": _features(textures, program_entry),
        "camera": {"eye": list(camera.eye), "target": list(camera.target), "up": list(camera.up), "fov": camera.fov,
                   "near": camera.near, "far": camera.far, "width": camera.width, "height": camera.height},
        "background": list(BACKGROUND),
        "colorFormat": COLOR_FORMAT,
        "depthFormat": DEPTH_FORMAT,
        "primitive": MESH_PRIMITIVE,
        "vertexLayout": meshes.vertex_buffer_layout(),
        "bindGroups": [{"name": group, "entries": layout_entries(k), "names": [entry[0] for entry in bindings]}
                       for k, (group, bindings) in enumerate(BIND_GROUPS)],
        "depthGroup": DEPTH_GROUP_ENTRIES,
        "blocks": {"Frame": block_layout(FRAME_DTYPE), "Material": block_layout(MATERIAL_DTYPE),
                   "Object": block_layout(OBJECT_DTYPE)},
        "frame": _values(FRAME_DTYPE, pack_frame(camera, scene.light, scene.env, has_env=scene.envmap is not None)),
        "object": _values(OBJECT_DTYPE, pack_object(scene.model)),
        "sampler": {"repeat": scene.repeats},
        "textures": textures,
        "meshes": mesh_files,
        "skybox": ({"vertex": files[("skybox", "vertex")], "fragment": files[("skybox", "fragment")]}
                   if skybox else None),
        "materialFields": MATERIAL_FIELDS,
        "program": program_entry,
        "techniques": [
            {"name": name, "description": draw.technique.description, "paper": draw.technique.paper,
             "vertex": files[(name, "vertex")], "fragment": files[(name, "fragment")],
             "deferred": ({"vertex": files[(name, "deferred vertex")], "fragment": files[(name, "deferred fragment")]}
                          if shades_deferred(draw) else None),
             "mesh": f"{Path(draw.mesh).stem}-{draw.subdiv}",
             "material": _values(MATERIAL_DTYPE, draw.params.pack()),
             # subdiv as drawn: the footprint's grid where none was given, and none on another mesh
             "parameters": [{"name": p, "value": draw.subdiv if p == "subdiv" else scenes[name].value(p),
                             "low": PARAMETERS[p].low, "high": PARAMETERS[p].high,
                             "integer": PARAMETERS[p].integer, "help": PARAMETERS[p].help,
                             "live": p in LIVE_PARAMETERS}
                            for p in draw.technique.parameters if p != "subdiv" or draw.mesh == "grid"]}
            for name, draw in draws.items()
        ],
    }
    # what replacing this page may delete (_check_replaceable): the maps and shaders written here
    manifest["files"] = sorted(p.relative_to(out).as_posix() for folder in ("maps", "shaders")
                               for p in (out / folder).iterdir())
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1))
    for page_file in PAGE_FILES:
        shutil.copy(Path(__file__).parent / "web" / page_file, out / page_file)
