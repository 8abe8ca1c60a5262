"""The course dialect: GLSL of any vintage (1.10 to 4.60) rewritten into the Vulkan GLSL 4.50 that
both of the project's compilers (naga, glslang) accept, with every line mapped back.

What a desktop GL program has and WebGPU lacks, and what becomes of it:

* ``#version N`` (none = 110) becomes ``#version 450``; ``#extension``, ``#line``, ``#pragma``,
  ``precision`` statements and precision qualifiers go.
* Loose uniforms (several declarators, initialisers, arrays, structs, every std140 type) are
  gathered per stage into one std140 block (set 0, binding 0 for the vertex stage, 1 for the
  fragment stage) whose members keep their names. Types WebGPU cannot hold in a uniform buffer
  (``bool``/``bvec``, ``mat2``/``matCx2``) are stored as ``uint``/``vec4`` columns and copied into
  a global of the declared type before ``main`` runs.
* Samplers (``sampler1D/2D/3D/Cube/2DRect``) become a texture and a sampler in set 1 (bindings
  2k and 2k+1, numbered over both stages); each use becomes ``sampler2D(t, s)``, a sampler passed
  to a function becomes two arguments, and a rectangle sampler's lookups are addressed in texels.
* ``attribute``/``varying``/``in``/``out``: vertex inputs are bound to the mesh attributes by
  name (a declared location is rewritten, never trusted; a bitangent is rebuilt from the normal
  and the tangent's handedness); varyings get locations in the vertex
  stage's order and are matched by name, with their types, in the fragment stage; a matrix or
  array varying travels a column or element per location.
* ``gl_FragColor``, ``gl_FragData[0]`` and user outputs of any float type write location 0;
  ``gl_FragCoord`` keeps GL's lower-left origin, and ``dFdy`` GL's upward y; clip-space z is
  mapped from GL's [-1, 1] to WebGPU's [0, 1] after the user's ``main``; ``texture2D``-style
  calls become ``texture``.
* ``double``/``dvec``/``dmat`` are computed in float (with a warning); ``subroutine`` types become
  a dispatcher on a selector uniform; Shadertoy's ``mainImage`` gets a ``main``.

The rewrite keeps one output line per original line (tokens carry their origin), so both
compilers' messages are mapped to the user's file:line:col by :mod:`relief_wgpu.shaders`.
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

from . import mesh as meshes
from .errors import ShaderError
from .glsl_conditionals import program_version
from .glsl_declarations import parse_decl
from .glsl_interface import Interface, ProgramState, Subroutine, Texture, Translation, Uniform
from .glsl_lexer import Token, layout_lines, split_top_level
from .glsl_names import (
    ATTRIBUTE_TYPES,
    BLOCK,
    DIALECT,
    DISPATCH,
    FRAGMENT_BINDING,
    FULLSCREEN_VARYINGS,
    QUALIFIERS,
    VERTEX_BINDING,
    attribute_sources,
    attribute_value,
    safe,
)
from .glsl_stage import Stage, split_slots
from .shaders import Source
from .std140 import Field, basic

__all__ = ["Interface", "Subroutine", "Texture", "Translation", "Uniform", "read_program_file", "source_lines",
           "translate"]

# -- reading ---------------------------------------------------------------------------------------


def source_lines(text: str, name: str) -> list[tuple[str, int, str]]:
    """(file, line, text) of each line of ``text``."""
    return [(name, number, line) for number, line in enumerate(text.splitlines(), start=1)]


def read_program_file(path: Path) -> tuple[list[tuple[str, int, str]], str]:
    """The lines of a user's program file with its ``#include "x"`` lines (relative to the file)
    expanded, and the name it is shown by. ShaderError for a missing, unreadable or binary file."""
    from .shaders import expand_includes

    if not path.is_file():
        raise ShaderError(f"{path}: no such shader file: check the path")
    lines, origins, _ = expand_includes(path, path.parent.resolve())

    def shown(name: str) -> str:  # as the user named it, so messages point at the file they gave
        return str(path.parent / name) if str(path.parent) not in ("", ".") else name

    return [(shown(file), number, line) for (file, number), line in zip(origins, lines, strict=True)], str(path)


def _slots(type_name: str, array: int | None) -> int:
    """Locations a varying takes: a column per matrix, an element per array entry."""
    info = basic(type_name)
    columns = info[1] if info else 1
    return columns * (array or 1)


def translate(vertex: str | Path | None, fragment: str | Path,
              subroutines: dict[str, str] | None = None) -> Translation:
    """Translate a program: each stage a path or GLSL source text; ``vertex=None`` draws the fragment
    stage over the whole image (a full-screen triangle, Shadertoy style). ``subroutines`` maps a
    subroutine uniform to the function it calls (default: the first declared for its type)."""
    program = ProgramState()

    def lines_of(stage_source: str | Path, default_name: str) -> tuple[list[tuple[str, int, str]], str]:
        if isinstance(stage_source, Path):
            return read_program_file(stage_source)
        return source_lines(stage_source, default_name), default_name

    frag_lines, frag_name = lines_of(fragment, "<fragment>")
    frag = Stage(frag_lines, "frag", frag_name, program)
    if vertex is None:
        program.interface.fullscreen = True
        vert = Stage(source_lines(_fullscreen_vertex(frag), "<full-screen triangle>"), "vert",
                      "<full-screen triangle>", program)
    else:
        vert_lines, vert_name = lines_of(vertex, "<vertex>")
        vert = Stage(vert_lines, "vert", vert_name, program)
    for stage in (vert, frag):
        if not stage.has_main and not (stage is frag and stage.has_main_image):
            also = " (nor mainImage)" if stage is frag else ""
            raise ShaderError(f"{stage.display}: no `void main()` found{also}: is this a GLSL program of that stage?")
    # Shadertoy and glslViewer load images flipped (vflip): row 0 at the top of the uv square
    program.interface.flip_images = not frag.has_main or vertex is None
    vert_tokens = vert.rewrite()
    frag_tokens = frag.rewrite()
    _check_colour_output(frag)
    _choose_subroutines(program.interface, subroutines or {})
    locations = _match_varyings(vert, frag)
    vertex_source = _assemble(vert, vert_tokens, locations, program)
    fragment_source = _assemble(frag, frag_tokens, locations, program)
    return Translation(vertex_source, fragment_source, program.interface)


def _check_colour_output(frag: Stage) -> None:
    """Refuse what GL refuses of a fragment stage's colour: gl_FragColor with gl_FragData, either
    with an ``out`` of the program's own, either in GLSL ES 3.00 (which has neither), and a
    Shadertoy program declaring an output of its own beside mainImage's."""
    used = frag.colour_builtins

    def named(builtin: str) -> str:   # as the code names it: itself, or a macro that writes it
        token = used[builtin]
        return builtin if token.text == builtin else f"{builtin} (through the macro {token.text})"

    if len(used) == 2:
        raise ShaderError(f"{used['gl_FragData'].where()}: {named('gl_FragData')} and {named('gl_FragColor')} "
                          f"({used['gl_FragColor'].where()}) in one program: GL refuses the mix: write one of them")
    builtin = next(iter(used), None)
    if builtin is not None and frag.outputs:
        _, name, token = frag.outputs[0]
        raise ShaderError(f"{used[builtin].where()}: {named(builtin)} in a program that declares its own output "
                          f"{name!r} ({token.where()}): GL refuses the mix: write {name} instead")
    version, profile = program_version(frag.tokens)
    if builtin is not None and profile == "es" and version >= 300:
        raise ShaderError(f"{used[builtin].where()}: {named(builtin)} is not in GLSL ES {version / 100:.2f}: declare "
                          "`out vec4 fragColor;` and write that")
    if not frag.has_main and frag.outputs:
        _, name, token = frag.outputs[0]
        raise ShaderError(f"{token.where()}: output {name!r} beside mainImage: Shadertoy declares the image's "
                          "output itself and mainImage writes its first argument: remove this declaration, or "
                          "give the program a main() that calls mainImage")


def _fullscreen_vertex(frag: Stage) -> str:
    """The vertex stage of a fragment-only program: one triangle over the image, with the
    glslViewer-style varyings the fragment stage reads."""
    outs, sets = [], []
    for item in frag.items:
        if item.kind != "decl":
            continue
        decl = parse_decl(item.tokens)
        words = {q.text for q in decl.qualifiers} if decl else set()
        if decl is None or not ({"in", "varying"} & words):
            continue
        for part in decl.declarators:
            name = part[0]
            if name.text.startswith("gl_"):
                continue
            if name.text not in FULLSCREEN_VARYINGS or decl.type.text != FULLSCREEN_VARYINGS[name.text]:
                known = ", ".join(f"{t} {n}" for n, t in FULLSCREEN_VARYINGS.items())
                raise ShaderError(f"{name.where()}: a fragment-only program can read {known}; give a vertex "
                                  f"stage for {decl.type.text} {name.text}")
            outs.append(f"out {FULLSCREEN_VARYINGS[name.text]} {name.text};")
            sets.append(f"{name.text} = " + ("corner;" if FULLSCREEN_VARYINGS[name.text] == "vec2"
                                               else "vec4(corner * 2.0 - 1.0, 0.0, 1.0);"))
    return "\n".join(["#version 450", *outs, "void main() {",
                      "    vec2 corner = vec2(float((gl_VertexIndex << 1) & 2), float(gl_VertexIndex & 2));",
                      *sets, "    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);", "}"])


def _choose_subroutines(interface: Interface, chosen: dict[str, str]) -> None:
    names = {s.name for s in interface.subroutines}
    for name in chosen:
        if name not in names:
            raise ShaderError(f"--subroutine {name}: the program has no subroutine uniform {name!r}"
                              + (f" (it has: {', '.join(sorted(names))})" if names else ""))
    for sub in interface.subroutines:
        choice = chosen.get(sub.name, sub.functions[0])
        if choice not in sub.functions:
            raise ShaderError(f"--subroutine {sub.name}={choice}: {choice!r} is not a subroutine({sub.type}); "
                              f"choose one of {', '.join(sub.functions)}")
        for uniform in interface.uniforms["vert"] + interface.uniforms["frag"]:
            if uniform.field.name == f"relief_sub_{sub.name}":
                uniform.default = float(sub.functions.index(choice))


def _match_varyings(vert: Stage, frag: Stage) -> dict[str, tuple[int, str]]:
    """Location and interpolation qualifier of every varying, matched by name."""
    locations: dict[str, tuple[int, str]] = {}
    written: dict[str, tuple[str, str, int | None, Token]] = {}
    slot = 0
    for qualifier, type_name, name, array, token in vert.varyings:
        written[name] = (qualifier, type_name, array, token)
        locations[name] = (slot, qualifier)
        slot += _slots(type_name, array)
    for qualifier, type_name, name, array, token in frag.inputs:
        shown = vert.program.varying_names.get(name, name)
        if name not in written:
            outputs = ", ".join(vert.program.varying_names.get(n, n) for n in written) or "none"
            raise ShaderError(f"{token.where()}: varying {shown!r} is read by the fragment stage but the vertex "
                              f"stage ({vert.display}) does not write it (its outputs: {outputs})")
        v_qualifier, v_type, v_array, v_token = written[name]
        if (v_type, v_array) != (type_name, array):
            raise ShaderError(f"{token.where()}: varying {shown!r} is {_describe(type_name, array)} here but "
                              f"{_describe(v_type, v_array)} at {v_token.where()}: make them agree")
        if qualifier and v_qualifier and qualifier != v_qualifier and "smooth" not in (qualifier, v_qualifier):
            raise ShaderError(f"{token.where()}: varying {shown!r} is {qualifier} here but {v_qualifier} at "
                              f"{v_token.where()}: make the interpolation qualifiers agree")
        chosen = qualifier or v_qualifier
        if (basic(type_name) or ("f",))[0] in "iub":
            chosen = "flat"  # integers cannot be interpolated
        locations[name] = (locations[name][0], "" if chosen == "smooth" else chosen)
    return locations


def _describe(type_name: str, array: int | None) -> str:
    return f"{type_name}[{array}]" if array else type_name


def _member(uniform: Uniform) -> tuple[str, str | None]:
    """The block member's declaration and, for a type kept in a global, the copy statement."""
    f = replace(uniform.field, name=safe(uniform.field.name))
    info = basic(f.type)
    suffix = f"[{f.array}]" if f.array else ""
    if info is not None and info[0] == "b":
        storage = "uint" if info[2] == 1 else f"uvec{info[2]}"
        convert = "{0} != 0u" if info[2] == 1 else f"notEqual({{0}}, uvec{info[2]}(0u))"
        return f"{storage} relief_u_{f.name}{suffix};", _copy(f.name, f"relief_u_{f.name}", convert, f.array)
    if info is not None and info[1] > 1 and info[2] == 2:
        columns = info[1]
        length = columns * (f.array or 1)
        if f.array:
            parts = ", ".join(f"relief_u_{f.name}[i * {columns} + {c}].xy" for c in range(columns))
            copy = f"for (int i = 0; i < {f.array}; ++i) {f.name}[i] = {f.type}({parts});"
        else:
            parts = ", ".join(f"relief_u_{f.name}[{c}].xy" for c in range(columns))
            copy = f"{f.name} = {f.type}({parts});"
        return f"vec4 relief_u_{f.name}[{length}];", copy
    return f"{f.type} {f.name}{suffix};", None


def _copy(name: str, stored: str, convert: str, array: int | None) -> str:
    if array:
        return f"for (int i = 0; i < {array}; ++i) {name}[i] = {convert.format(stored + '[i]')};"
    return f"{name} = {convert.format(stored)};"


# A rectangle texture as GL samples it by default: LINEAR at texel coordinates, CLAMP_TO_EDGE,
# one level. Filtered here from four texel fetches, as the program's sampler may repeat.
RECT_HELPERS = """vec4 relief_rect(texture2D t, sampler s, vec2 p) {
    ivec2 last = textureSize(sampler2D(t, s), 0) - 1;
    vec2 q = p - 0.5;
    ivec2 c = ivec2(floor(q));
    vec2 f = q - vec2(c);
    vec4 a = texelFetch(sampler2D(t, s), clamp(c, ivec2(0), last), 0);
    vec4 b = texelFetch(sampler2D(t, s), clamp(c + ivec2(1, 0), ivec2(0), last), 0);
    vec4 d = texelFetch(sampler2D(t, s), clamp(c + ivec2(0, 1), ivec2(0), last), 0);
    vec4 e = texelFetch(sampler2D(t, s), clamp(c + ivec2(1, 1), ivec2(0), last), 0);
    return mix(mix(a, b, f.x), mix(d, e, f.x), f.y);
}
vec4 relief_rect(texture2D t, sampler s, vec2 p, float bias) { return relief_rect(t, s, p); }
vec4 relief_rect_proj(texture2D t, sampler s, vec3 p) { return relief_rect(t, s, p.xy / p.z); }
vec4 relief_rect_proj(texture2D t, sampler s, vec4 p) { return relief_rect(t, s, p.xy / p.w); }"""


def _y_derivative_helpers(names: set[str]) -> str:
    """GL's ``dFdy`` (and kin) in a framebuffer whose y runs down: the same derivative, negated."""
    return "\n".join(f"{t} relief_{name}({t} v) {{ return -{name}(v); }}"
                     for name in sorted(names) for t in ("float", "vec2", "vec3", "vec4"))


def _assemble(stage: Stage, body: list[Token], locations: dict[str, tuple[int, str]], program: ProgramState) -> Source:
    interface = program.interface
    anchor = Token("pp", "", DIALECT, 1, 1)

    def synthetic(text: str, line: int) -> list[Token]:
        return [Token("pp", row, DIALECT, line + k, 1) for k, row in enumerate(text.splitlines())]

    # varyings: locations and interpolation now that both stages are known
    def place(token: Token) -> Token:
        text = token.text
        for name, slot in re.findall(r"@@LOCATION:(\w+?)(?::(\d+))?@@", text):
            location, qualifier = locations.get(name, (0, ""))
            text = text.replace(f"@@LOCATION:{name}{':' + slot if slot else ''}@@", str(location + int(slot or 0)))
            text = text.replace(f"@@INTERP:{name}@@", f"{qualifier} " if qualifier else "")
        return token.becomes(text) if text != token.text else token

    body = [place(t) if "@@" in t.text else t for t in body]
    header = [Token("pp", "#version 450", DIALECT, 1, 1)]
    if stage.stage == "frag":
        header += synthetic("layout(location = 0) out vec4 relief_out;\nvec4 relief_FragCoord;\n"
                            "vec4 relief_FragColor = vec4(0.0);", 2)
        if not any(u.field.name == "relief_viewport" for u in interface.uniforms["frag"]):
            interface.uniforms["frag"].append(Uniform(Field("vec2", "relief_viewport"), DIALECT, implicit=True))
    if program.uses_rect:
        header += synthetic(RECT_HELPERS, 10)
    if stage.stage == "frag" and program.y_derivatives:
        header += synthetic(_y_derivative_helpers(program.y_derivatives), 20)
    declared: set[str] = set()   # each mesh attribute once, however many inputs read it
    for attribute, type_name, name, _, token in stage.inputs if stage.stage == "vert" else []:
        for source in attribute_sources(attribute):
            if source not in declared:
                declared.add(source)
                location = meshes.VERTEX_ATTRIBUTES[source][0]
                header.append(token.becomes(
                    f"layout(location = {location}) in {ATTRIBUTE_TYPES[source]} relief_in_{source};", "pp"))
        header.append(token.becomes(f"{type_name} {safe(name)};", "pp"))
    # the uniform block, after the structs its members use
    members = interface.uniforms[stage.stage]
    block: list[Token] = []
    copies: list[str] = []
    if members:
        binding = VERTEX_BINDING if stage.stage == "vert" else FRAGMENT_BINDING
        name = "relief_VertexUniforms" if stage.stage == "vert" else "relief_FragmentUniforms"
        block.append(anchor.becomes(f"layout(std140, set = 0, binding = {binding}) uniform {name} {{"))
        globals_: list[str] = []
        for uniform in members:
            declaration, copy = _member(uniform)
            file, line, col = _split_where(uniform.where)
            block.append(Token("pp", "    " + declaration, file, line, col))
            if copy:
                suffix = f"[{uniform.field.array}]" if uniform.field.array else ""
                globals_.append(f"{uniform.field.type} {safe(uniform.field.name)}{suffix};")
                copies.append(copy)
        block.append(anchor.becomes("};"))
        block += [anchor.becomes(g) for g in globals_]
    interface.structs[stage.stage] = dict(stage.structs)
    dispatch = [token.becomes(_dispatcher(sub, *stage.subroutine_types[sub.type]), "pp")
                for sub, token in stage.pending_subroutines]
    expanded: list[Token] = []
    for token in body:
        if token.text == BLOCK:
            expanded += block
        elif token.text == DISPATCH:
            expanded += dispatch
        else:
            expanded.append(token)
    body = expanded
    main = _wrapper(stage, copies)
    tokens = header + body + synthetic(main, 1000)
    text, origins, anchors = layout_lines(tokens)
    if "@vertex" in text or "@fragment" in text or "@compute" in text:
        raise ShaderError(f"{stage.display}: '@vertex'/'@fragment'/'@compute' make wgpu read GLSL as WGSL; reword it")
    return Source(stage.display, stage.stage, text, tuple(origins), tuple(anchors), stage.originals)


def _split_where(where: str) -> tuple[str, int, int]:
    parts = where.rsplit(":", 2)
    if len(parts) != 3:
        return DIALECT, 1, 1
    return parts[0], int(parts[1]), int(parts[2])


def _dispatcher(sub: Subroutine, ret: list[Token], params: list[Token]) -> str:
    names = []
    parts = split_top_level(params)
    declared = []
    for n, part in enumerate(parts):
        words = [t.text for t in part]
        if not words or words == ["void"]:
            continue
        if len(words) >= 2 and part[-1].kind == "id" and words[-1] not in QUALIFIERS:
            names.append(words[-1])
            declared.append(" ".join(words))
        else:
            names.append(f"relief_a{n}")
            declared.append(" ".join(words) + f" relief_a{n}")
    ret_text = " ".join(t.text for t in ret)
    args = ", ".join(names)
    # an if chain, not a switch: naga's WGSL back end (the web page's) takes a case that returns
    # for one that falls through, and refuses it
    give = "return " if ret_text != "void" else ""
    chain = " else ".join(f"if (relief_sub_{sub.name} == {k}) {{ {give}{fn}({args}); }}"
                          for k, fn in enumerate(sub.functions))
    fallback = "" if ret_text == "void" else f" return {sub.functions[0]}({args});"
    return f"{ret_text} {sub.name}({', '.join(declared)}) {{ {chain}{fallback} }}"


def _wrapper(stage: Stage, copies: list[str]) -> str:
    """The stage's ``main``: uniform and attribute copies, the user's main (or mainImage), then what
    GL does after it (clip z remapped, the colour output widened to RGBA)."""
    lines = ["void main() {"]
    lines += [f"    {c}" for c in copies]
    split = [slot for varying in stage.split_varyings for slot in split_slots(*varying)]
    if stage.stage == "frag":
        lines += [f"    {part} = {slot_name};" for _, slot_name, part in split]
    if stage.stage == "vert":
        for attribute, type_name, name, _, _ in stage.inputs:
            value = _widen(attribute_value(attribute), ATTRIBUTE_TYPES[attribute], type_name)
            lines.append(f"    {safe(name)} = {value};")
        lines.append("    relief_main();")
        lines += [f"    {slot_name} = {part};" for _, slot_name, part in split]
        lines.append("    gl_Position.z = (gl_Position.z + gl_Position.w) * 0.5;  // GL's clip z [-1, 1] -> [0, 1]")
    else:
        y = "gl_FragCoord.y" if stage.frag_coord_upper_left else "relief_viewport.y - gl_FragCoord.y"
        shift = " - vec2(0.5)" if stage.frag_coord_integer else ""
        lines.append(f"    relief_FragCoord = vec4(vec2(gl_FragCoord.x, {y}){shift}, gl_FragCoord.zw);")
        if stage.has_main:
            lines.append("    relief_main();")
        else:
            lines.append("    mainImage(relief_FragColor, relief_FragCoord.xy);")
        if stage.outputs:
            type_name, name, _ = stage.outputs[0]
            lines.append(f"    relief_out = {_widen(safe(name), type_name, 'vec4')};")
        elif not stage.has_main:   # Shadertoy's canvas has no alpha: its image is opaque, whatever mainImage wrote
            lines.append("    relief_out = vec4(relief_FragColor.rgb, 1.0);")
        else:
            lines.append("    relief_out = relief_FragColor;")
    lines.append("}")
    return "\n".join(lines)


def _widen(value: str, have: str, want: str) -> str:
    """``value`` of type ``have`` as ``want``: cut, or filled from (0, 0, 0, 1) as GL fills a
    vertex attribute or a colour with fewer components."""
    n_have = (basic(have) or ("f", 1, 1))[2]
    n_want = (basic(want) or ("f", 1, 1))[2]
    if n_have == n_want:
        return value
    if n_want < n_have:
        return f"{value}.{'xyzw'[:n_want]}" if n_want > 1 else f"{value}.x"
    return f"{want}({value}, {', '.join(['0.0', '0.0', '0.0', '1.0'][n_have:n_want])})"
