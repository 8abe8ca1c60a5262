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
  name (a declared location is rewritten, never trusted); varyings get locations in the vertex
  stage's order and are matched by name, with their types, in the fragment stage.
* ``gl_FragColor``, ``gl_FragData[0]`` and user outputs of any float type write location 0;
  ``gl_FragCoord`` keeps GL's lower-left origin; clip-space z is mapped from GL's [-1, 1] to
  WebGPU's [0, 1] after the user's ``main``; ``texture2D``-style calls become ``texture``.
* ``double``/``dvec``/``dmat`` are computed in float (with a warning); ``subroutine`` types become
  a switch on a selector uniform; Shadertoy's ``mainImage`` gets a ``main``.

The rewrite keeps one output line per original line (tokens carry their origin), so both
compilers' messages are mapped to the user's file:line:col by :mod:`relief_wgpu.shaders`.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

from . import mesh as meshes
from .errors import ShaderError
from .glsl_conditionals import resolve_conditionals
from .glsl_lexer import Token, layout_lines, matching, split_top_level, tokenize
from .shaders import Source
from .std140 import Field, basic

DIALECT = "<dialect>"
BLOCK, DISPATCH = "@@BLOCK@@", "@@DISPATCH@@"   # where the uniform block and subroutine dispatchers go
VERTEX_BINDING, FRAGMENT_BINDING = 0, 1

# The mesh attributes, and the names a vertex input may call them by (compared without case or '_',
# after one of the prefixes below). Their types in the vertex buffer are the meshes' own.
ATTRIBUTE_NAMES = {
    "vp": ("vp", "position", "pos", "vertex", "vertexposition", "positions"),
    "norm": ("norm", "normal", "nor", "normals", "vertexnormal"),
    "texCoord": ("texcoord", "texcoords", "texcoord0", "uv", "uvs", "uv0", "st", "texturecoord",
                 "texturecoords", "vertexuv", "vertextexcoord"),
    "tangent": ("tangent", "tangents", "tan", "vertextangent"),
}
_PREFIXES = ("", "a", "in", "v", "attr", "attrib", "i")
ATTRIBUTE_TYPES = {"vp": "vec3", "norm": "vec3", "texCoord": "vec2", "tangent": "vec4"}

SAMPLERS = {"sampler1D": "1d", "sampler2D": "2d", "sampler3D": "3d", "samplerCube": "cube", "sampler2DRect": "rect"}
TEXTURE_TYPE = {"1d": "texture1D", "2d": "texture2D", "3d": "texture3D", "cube": "textureCube", "rect": "texture2D"}
COMBINED = {"1d": "sampler1D", "2d": "sampler2D", "3d": "sampler3D", "cube": "samplerCube", "rect": "sampler2D"}
UNSUPPORTED_OPAQUE = re.compile(r"^(?:[iu]?(?:sampler|image)\w+|atomic_uint)$")

LEGACY_CALLS = {
    **{f"texture{d}": "texture" for d in ("1D", "2D", "3D", "Cube")},
    **{f"texture{d}Lod": "textureLod" for d in ("1D", "2D", "3D", "Cube")},
    **{f"texture{d}Proj": "textureProj" for d in ("1D", "2D", "3D")},
    **{f"texture{d}ProjLod": "textureProjLod" for d in ("1D", "2D", "3D")},
    **{f"texture{d}Grad": "textureGrad" for d in ("1D", "2D", "3D", "Cube")},
}
RECT_CALLS = {"texture", "texture2DRect", "textureProj", "texture2DRectProj", "textureSize", "texelFetch"}

QUALIFIERS = {"uniform", "in", "out", "inout", "attribute", "varying", "const", "buffer", "shared", "flat", "smooth",
              "noperspective", "centroid", "sample", "patch", "invariant", "precise", "highp", "mediump", "lowp"}
PRECISION = {"highp", "mediump", "lowp"}
INTERPOLATION = {"flat", "smooth", "noperspective"}
# Words that Vulkan GLSL 4.50 reserves but older programs may use as names.
RESERVED_NAMES = {"sample", "filter", "input", "output", "common", "partition", "active", "resource", "buffer",
                  "shared", "coherent", "volatile", "restrict", "readonly", "writeonly", "patch", "precise",
                  "noperspective", "superp", "sampler", "samplerShadow", "texture1D", "texture2D", "texture3D",
                  "textureCube", "texture", "subroutine", "layout", "smooth", "flat", "centroid"}
DOUBLE_TYPES = {"double": "float", **{f"dvec{n}": f"vec{n}" for n in (2, 3, 4)},
                **{f"dmat{c}": f"mat{c}" for c in (2, 3, 4)},
                **{f"dmat{c}x{r}": f"mat{c}x{r}" for c in (2, 3, 4) for r in (2, 3, 4)}}
# The fixed-function built-ins of GLSL 1.10-1.20 that map onto the project's well-known inputs.
COMPAT_UNIFORMS = {"gl_ModelViewMatrix": "mat4", "gl_ProjectionMatrix": "mat4", "gl_ModelViewProjectionMatrix": "mat4",
                   "gl_NormalMatrix": "mat3", "gl_ModelViewMatrixInverse": "mat4"}
COMPAT_ATTRIBUTES = {"gl_Vertex": ("vp", "vec4"), "gl_Normal": ("norm", "vec3"),
                     "gl_MultiTexCoord0": ("texCoord", "vec4")}
# A fragment-only program (Shadertoy, glslViewer style) may read these from the full-screen triangle.
FULLSCREEN_VARYINGS = {"v_texcoord": "vec2", "v_position": "vec4", "texCoord": "vec2", "uv": "vec2"}


def safe(name: str) -> str:
    """``name`` as the rewritten program calls it: renamed when Vulkan GLSL reserves it."""
    return f"relief_{name}" if name in RESERVED_NAMES else name


def texture_name(name: str) -> str:
    """The texture binding the dialect declares for sampler ``name``."""
    return f"relief_tex_{name}"


def sampler_name(name: str) -> str:
    """The sampler binding the dialect declares for sampler ``name``."""
    return f"relief_smp_{name}"


def attribute_for(name: str) -> str | None:
    """The mesh attribute a vertex input called ``name`` reads, or None."""
    key = name.lower().replace("_", "")
    for prefix in _PREFIXES:
        if key.startswith(prefix):
            rest = key[len(prefix):]
            for attribute, aliases in ATTRIBUTE_NAMES.items():
                if rest in aliases:
                    return attribute
    return None


# -- the interface the host needs ------------------------------------------------------------------


@dataclass
class Uniform:
    """A loose uniform of one stage: its field in the block, default value and where it was declared."""

    field: Field
    where: str
    default: object = None   # numbers (nested lists for arrays), from the declaration's initialiser
    implicit: bool = False   # added by the dialect (compatibility built-ins, selectors, viewport)


@dataclass
class Texture:
    """A sampler of the program: its name, kind ('1d', '2d', '3d', 'cube', 'rect') and declaration."""

    name: str
    kind: str
    where: str


@dataclass
class Subroutine:
    """A subroutine uniform: its selector member, the functions it may call (in order) and the choice."""

    name: str
    type: str
    functions: list[str]
    where: str


@dataclass
class Interface:
    """What the host binds: per-stage uniform blocks, textures (binding order), mesh attributes used."""

    uniforms: dict[str, list[Uniform]] = field(default_factory=lambda: {"vert": [], "frag": []})
    structs: dict[str, dict[str, list[Field]]] = field(default_factory=lambda: {"vert": {}, "frag": {}})
    textures: list[Texture] = field(default_factory=list)
    attributes: set[int] = field(default_factory=set)
    subroutines: list[Subroutine] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    fullscreen: bool = False

    def texture_binding(self, name: str) -> int:
        """Binding of texture ``name`` in set 1 (its sampler is the next binding)."""
        return 2 * [t.name for t in self.textures].index(name)


@dataclass
class Translation:
    """A translated program: the two stages as compiler-ready sources, and the interface."""

    vertex: Source
    fragment: Source
    interface: Interface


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
    try:
        path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ShaderError(f"{path}: not a GLSL program (not UTF-8 text)") from exc
    except OSError as exc:
        raise ShaderError(f"{path}: cannot read it ({exc.strerror or exc})") from exc
    lines, origins, _ = expand_includes(path, path.parent.resolve())

    def shown(name: str) -> str:  # as the user named it, so messages point at the file they gave
        return str(path.parent / name) if str(path.parent) not in ("", ".") else name

    return [(shown(file), number, line) for (file, number), line in zip(origins, lines, strict=True)], str(path)


# -- one stage ---------------------------------------------------------------------------------------


@dataclass
class _Item:
    """A top-level construct: a directive, a declaration, a struct, a function (or prototype)."""

    kind: str            # 'pp', 'decl', 'func', 'proto'
    tokens: list[Token]


def _items(tokens: list[Token]) -> list[_Item]:
    items: list[_Item] = []
    i = 0
    while i < len(tokens):
        if tokens[i].kind == "pp":
            items.append(_Item("pp", [tokens[i]]))
            i += 1
            continue
        j, kind = i, "decl"
        while j < len(tokens):
            t = tokens[j]
            if t.kind == "op" and t.text in "([":
                j = matching(tokens, j) + 1
                continue
            if t.kind == "op" and t.text == "{":
                previous = tokens[j - 1] if j > i else None
                close = matching(tokens, j)
                if previous is not None and previous.text == ")":  # a function body
                    kind = "func"
                    j = close
                    break
                j = close + 1
                continue
            if t.kind == "op" and t.text == ";":
                break
            if t.kind == "op" and t.text == "}":
                raise ShaderError(f"{t.where()}: unexpected '}}'")
            j += 1
        if j >= len(tokens):
            raise ShaderError(f"{tokens[i].where()}: this declaration never ends (a ';' is missing?)")
        body = tokens[i:j + 1]
        if kind == "decl" and any(t.text == "(" for t in body) and _is_prototype(body):
            kind = "proto"
        items.append(_Item(kind, body))
        i = j + 1
    return items


def _is_prototype(tokens: list[Token]) -> bool:
    """``vec4 f(sampler2D s, vec2 uv);``: a type, a name, a parenthesised list, nothing after."""
    words = [t for t in tokens if t.text not in PRECISION]
    for k in range(len(words) - 1):
        if words[k].text == "(":
            return (k >= 2 and words[k - 1].kind == "id" and words[k - 2].kind == "id"
                    and words[k - 2].text not in ("uniform", "=")
                    and matching(words, k) == len(words) - 2)
        if words[k].text in ("=", "{"):
            return False
    return False


@dataclass
class _Decl:
    qualifiers: list[Token]
    layout: list[Token]
    type: Token
    type_array: list[Token]
    declarators: list[list[Token]]
    body: list[Token] | None       # struct or interface block members
    first: Token


def _parse_decl(tokens: list[Token]) -> _Decl | None:
    if tokens and tokens[-1].text == ";":
        tokens = tokens[:-1]
    i, qualifiers, layout = 0, [], []
    while i < len(tokens) and tokens[i].kind == "id" and (tokens[i].text in QUALIFIERS or tokens[i].text == "layout"):
        if tokens[i].text == "layout":
            if i + 1 >= len(tokens) or tokens[i + 1].text != "(":
                raise ShaderError(f"{tokens[i].where()}: layout needs a '(' list")
            close = matching(tokens, i + 1)
            layout = tokens[i:close + 1]
            i = close + 1
            continue
        qualifiers.append(tokens[i])
        i += 1
    if i >= len(tokens):
        return None
    type_token = tokens[i]
    i += 1
    body = None
    if type_token.text == "struct":
        if i < len(tokens) and tokens[i].kind == "id":
            type_token = tokens[i].becomes(tokens[i].text)
            i += 1
        if i >= len(tokens) or tokens[i].text != "{":
            raise ShaderError(f"{type_token.where()}: a struct needs a {{ member list }}")
        close = matching(tokens, i)
        body = tokens[i + 1:close]
        i = close + 1
        type_token = type_token.becomes(type_token.text, "struct")
    elif i < len(tokens) and tokens[i].text == "{":
        close = matching(tokens, i)
        body = tokens[i + 1:close]
        i = close + 1
        type_token = type_token.becomes(type_token.text, "block")
    type_array: list[Token] = []
    if i < len(tokens) and tokens[i].text == "[":
        close = matching(tokens, i)
        type_array = tokens[i + 1:close]
        i = close + 1
    rest = tokens[i:]
    declarators = [part for part in split_top_level(rest) if part] if rest else []
    return _Decl(qualifiers, layout, type_token, type_array, declarators, body, tokens[0])


def _declarator(tokens: list[Token]) -> tuple[Token, list[Token] | None, list[Token]]:
    """(name, array size tokens or None, initialiser tokens) of one declarator."""
    name = tokens[0]
    if name.kind != "id":
        raise ShaderError(f"{name.where()}: expected a name, found {name.text!r}")
    array, i = None, 1
    if i < len(tokens) and tokens[i].text == "[":
        close = matching(tokens, i)
        array = tokens[i + 1:close]
        i = close + 1
    init: list[Token] = []
    if i < len(tokens):
        if tokens[i].text != "=":
            raise ShaderError(f"{tokens[i].where()}: unexpected {tokens[i].text!r} after {name.text!r}")
        init = tokens[i + 1:]
    return name, array, init


class _Stage:
    """One stage's parse and rewrite."""

    def __init__(self, lines: list[tuple[str, int, str]], stage: str, display: str, program: _Program) -> None:
        self.stage = stage
        self.display = display
        self.program = program
        self.tokens = resolve_conditionals(tokenize(lines))
        if stage == "frag":
            self.tokens = _shadertoy_inputs(self.tokens)
        files: dict[str, list[str]] = {}
        for file, number, text in lines:
            rows = files.setdefault(file, [])
            rows.extend([""] * (number - len(rows)))
            rows[number - 1] = text
        self.originals = tuple((file, tuple(rows)) for file, rows in files.items())
        if not self.tokens:
            raise ShaderError(f"{display}: the file is empty: is this a GLSL program?")
        self.items = _items(self.tokens)
        self.constants: dict[str, int] = {}
        self.samplers: dict[str, str] = {}        # global sampler name -> kind
        self.functions: set[str] = set()
        self.structs: dict[str, list[Field]] = {}
        self.uses_doubles = False
        self.outputs: list[tuple[str, str, Token]] = []    # fragment outputs: (type, name, token)
        self.inputs: list[tuple[str, str, str, int | None, Token]] = []  # (qualifier, type, name, array, token)
        self.varyings: list[tuple[str, str, str, int | None, Token]] = []  # outputs of the vertex stage
        self.compat_uniforms: dict[str, str] = {}
        self.compat_attributes: dict[str, tuple[str, str]] = {}
        self.subroutine_types: dict[str, tuple[list[Token], list[Token]]] = {}
        self.has_main = False
        self.has_main_image = False
        self.frag_coord_upper_left = False
        self.frag_coord_integer = False
        self.instances: dict[str, dict[str, str]] = {}   # interface block instance -> member -> varying
        self._scan()

    # -- first pass: what is declared ---------------------------------------------------------------

    def _scan(self) -> None:
        for item in self.items:
            first = item.tokens[0]
            if item.kind == "pp":
                define = re.match(r"#\s*define\s+(\w+)\s+(\d+)\s*$", first.text)
                if define:
                    self.constants[define.group(1)] = int(define.group(2))
                if re.match(r"#\s*include\b", first.text):
                    raise ShaderError(f"{first.where()}: #include needs the program given as a file path "
                                      "(includes are read relative to it)")
            elif item.kind in ("func", "proto"):
                name = self._function_name(item.tokens)
                self.functions.add(name.text)
                if name.text == "main" and item.kind == "func":
                    self.has_main = True
                if name.text == "mainImage" and item.kind == "func":
                    self.has_main_image = True
            elif item.kind == "decl":
                decl = _parse_decl(item.tokens)
                if decl is None:
                    continue
                words = {q.text for q in decl.qualifiers}
                if decl.type.kind == "struct":
                    self.structs[decl.type.text] = self._fields(decl.body or [])
                if "const" in words and decl.type.text in ("int", "uint"):
                    for part in decl.declarators:
                        name, _, init = _declarator(part)
                        if len(init) == 1 and init[0].kind == "num":
                            self.constants[name.text] = int(init[0].text.rstrip("uU"), 0)

    def _function_name(self, tokens: list[Token]) -> Token:
        for k, token in enumerate(tokens):
            if token.text == "(" and k > 0 and tokens[k - 1].kind == "id" and tokens[k - 1].text != "subroutine":
                return tokens[k - 1]
        raise ShaderError(f"{tokens[0].where()}: cannot find this function's name")

    def _fields(self, tokens: list[Token]) -> list[Field]:
        return [f for f, _ in self._fields_at(tokens)]

    def _fields_at(self, tokens: list[Token]) -> list[tuple[Field, Token]]:
        """The members of a struct or block body, each with the token of its name."""
        fields = []
        for statement in split_top_level(tokens, ";"):
            statement = [t for t in statement if t.text not in PRECISION]
            if not statement:
                continue
            decl = _parse_decl(statement)
            if decl is None:
                continue
            type_name = self._type_name(decl.type)
            for part in decl.declarators:
                name, array, _ = _declarator(part)
                length = self._array_length(array if array is not None else (decl.type_array or None), name)
                fields.append((Field(type_name, name.text, length), name))
        return fields

    def _type_name(self, token: Token) -> str:
        if token.text in DOUBLE_TYPES:
            self._double(token)
            return DOUBLE_TYPES[token.text]
        return token.text

    def _double(self, token: Token) -> None:
        if not self.uses_doubles:
            self.uses_doubles = True
            self.program.interface.warnings.append(
                f"{token.where()}: warning: double precision is computed in float (naga's GLSL front end and this "
                "device's wgpu have no f64)")

    def _array_length(self, tokens: list[Token] | None, name: Token) -> int | None:
        if tokens is None:
            return None
        if not tokens:
            raise ShaderError(f"{name.where()}: {name.text!r} needs an explicit array length here")
        text = " ".join(t.text for t in tokens)
        if len(tokens) == 1 and tokens[0].kind == "num":
            value = int(tokens[0].text.rstrip("uU"), 0)
        elif len(tokens) == 1 and tokens[0].text in self.constants:
            value = self.constants[tokens[0].text]
        else:
            raise ShaderError(f"{name.where()}: array length {text!r} of {name.text!r} must be a number or a "
                              "constant defined before it")
        if value < 1:
            raise ShaderError(f"{name.where()}: array length of {name.text!r} must be at least 1")
        return value

    # -- second pass: the rewrite ---------------------------------------------------------------------

    def rewrite(self) -> list[Token]:
        """The stage's tokens in Vulkan GLSL, in output order, with a BLOCK marker where the uniform
        block goes (at the first uniform; structs declared later are moved above it) and a DISPATCH
        marker after the last subroutine function or uniform."""
        out: list[Token] = []
        block_at: int | None = None
        pending_subroutines: list[tuple[Subroutine, Token]] = []
        for item in self.items:
            first = item.tokens[0]
            if item.kind == "pp":
                out.extend(self._directive(first))
            elif item.kind == "proto" and first.text == "subroutine" and item.tokens[1].text != "(":
                self._subroutine_decl(item.tokens, pending_subroutines)
            elif item.kind in ("func", "proto"):
                out.extend(self._function(item))
                if first.text == "subroutine":
                    out = [t for t in out if t.text != DISPATCH] + [first.becomes(DISPATCH, "pp")]
            else:
                decl = _parse_decl(item.tokens)
                if decl is None or first.text == "precision":
                    continue
                words = [q.text for q in decl.qualifiers]
                if first.text == "subroutine":
                    self._subroutine_decl(item.tokens, pending_subroutines)
                    out = [t for t in out if t.text != DISPATCH] + [first.becomes(DISPATCH, "pp")]
                elif "uniform" in words:
                    if block_at is None:
                        block_at = len(out)
                        out.append(first.becomes(BLOCK, "pp"))
                    out.extend(self._uniform(decl))
                    if decl.body is not None and decl.declarators:  # its struct goes above the block
                        code = self._block_struct(decl)
                        out[block_at:block_at] = code
                        block_at += len(code)
                elif self.stage == "vert" and ("in" in words or "attribute" in words):
                    self._vertex_input(decl)
                elif ("in" in words or "varying" in words) and self.stage == "frag":
                    out.extend(self._varying(decl, "in"))
                elif "out" in words or "varying" in words:
                    out.extend(self._varying(decl, "out") if self.stage == "vert" else self._fragment_output(decl))
                elif decl.type.kind == "struct" and block_at is not None:
                    code = self._code(item.tokens, self.samplers)  # above the block, whose members may use it
                    out[block_at:block_at] = code
                    block_at += len(code)
                else:
                    out.extend(self._code(item.tokens, self.samplers))
        if block_at is None:
            out.insert(0, Token("pp", BLOCK, DIALECT, 1, 1))
        self.pending_subroutines = pending_subroutines
        return out

    def _directive(self, token: Token) -> list[Token]:
        text = token.text
        word = re.match(r"#\s*(\w*)", text).group(1)
        if word in ("version", "extension", "line", "pragma", ""):
            return []
        if word == "define":
            match = re.match(r"(#\s*define\s+\w+(?:\([^)]*\))?)(.*)$", text)
            head, body = match.group(1), match.group(2)
            if body.strip():
                body_tokens = tokenize([(token.file, token.line, body)])
                rewritten = self._code(body_tokens, self.samplers)
                body = " ".join(t.text for t in rewritten)
            return [token.becomes(f"{head} {body}".rstrip())]
        return [token]

    # -- declarations --------------------------------------------------------------------------------

    def _uniform(self, decl: _Decl) -> list[Token]:
        out: list[Token] = []
        if decl.body is not None:  # a uniform block: its members join the stage's block
            if not decl.declarators:
                for member, token in self._fields_at(decl.body):
                    self._check_block_type(member.type, token)
                    self.program.add_uniform(self.stage, Uniform(member, token.where()), token)
                return out
            if len(decl.declarators) > 1 or _declarator(decl.declarators[0])[1] is not None:
                raise ShaderError(f"{decl.first.where()}: arrays of uniform blocks are not supported")
            instance = decl.declarators[0][0]
            struct = f"relief_block_{decl.type.text}"
            self.structs[struct] = self._fields(decl.body)
            self._check_block_type(struct, instance)
            self.program.add_uniform(self.stage, Uniform(Field(struct, instance.text), instance.where()), instance)
            return out
        if decl.type.text in SAMPLERS:
            kind = SAMPLERS[decl.type.text]
            for part in decl.declarators:
                name, array, init = _declarator(part)
                if array is not None or decl.type_array:
                    raise ShaderError(f"{name.where()}: arrays of samplers are not supported (WebGPU GLSL has no "
                                      "texture arrays here): declare one sampler per texture")
                self.samplers[name.text] = kind
                self.program.add_texture(name, kind)
                binding = self.program.interface.texture_binding(name.text)
                out.extend(name.becomes(text) for text in (
                    f"layout(set = 1, binding = {binding}) uniform {TEXTURE_TYPE[kind]} {texture_name(name.text)};",
                    f"layout(set = 1, binding = {binding + 1}) uniform sampler {sampler_name(name.text)};"))
            return out
        if UNSUPPORTED_OPAQUE.match(decl.type.text):
            raise ShaderError(f"{decl.type.where()}: uniform type {decl.type.text} is not supported: use a float "
                              "sampler (sampler1D/2D/3D/Cube/2DRect)")
        type_name = self._type_name(decl.type)
        for part in decl.declarators:
            name, array, init = _declarator(part)
            length = self._array_length(array if array is not None else (decl.type_array or None), name)
            self._check_block_type(type_name, name)
            default = _constant_value(init, name, set(self.structs)) if init else None
            uniform = Uniform(Field(type_name, name.text, length), name.where(), default)
            self.program.add_uniform(self.stage, uniform, name)
        return out

    def _block_struct(self, decl: _Decl) -> list[Token]:
        """``uniform Name { ... } instance;`` as the struct the stage's block holds ``instance`` as."""
        members = self._code([t for t in decl.body if t.text not in PRECISION], self.samplers)
        head = decl.type.becomes(f"struct relief_block_{decl.type.text} {{", "pp")
        return [head, *members, decl.body[-1].becomes("};", "pp") if decl.body else head.becomes("};")]

    def _check_block_type(self, type_name: str, name: Token) -> None:
        if basic(type_name) is None and type_name not in self.structs:
            raise ShaderError(f"{name.where()}: uniform {name.text!r} has type {type_name!r}, which is neither a "
                              "GLSL type nor a struct declared before it")
        for member in self.structs.get(type_name, []):
            info = basic(member.type)
            if info is not None and (info[0] == "b" or (info[1] > 1 and info[2] == 2)):
                raise ShaderError(f"{name.where()}: member {member.name!r} of struct {type_name} is a "
                                  f"{member.type}, which a uniform struct cannot hold on WebGPU: use int or vec4")
            self._check_block_type(member.type, name)

    def _vertex_input(self, decl: _Decl) -> None:
        for part in decl.declarators:
            name, array, _ = _declarator(part)
            attribute = attribute_for(name.text)
            if attribute is None:
                names = ", ".join(a for aliases in ATTRIBUTE_NAMES.values() for a in aliases[:3])
                raise ShaderError(f"{name.where()}: vertex input {name.text!r} is none of the mesh's attributes; "
                                  f"name it after one of them (e.g. {names}; 'a_', 'in' and 'v' prefixes are fine)")
            type_name = self._type_name(decl.type)
            source_type = ATTRIBUTE_TYPES[attribute]
            size = basic(type_name)
            if array is not None or size is None or size[0] != "f" or size[1] != 1:
                raise ShaderError(f"{name.where()}: vertex input {name.text!r} must be a float or vecN "
                                  f"(the mesh gives {source_type}), not {type_name}")
            self.inputs.append((attribute, type_name, name.text, None, name))
            self.program.interface.attributes.add(meshes.VERTEX_ATTRIBUTES[attribute][0])

    def _varying(self, decl: _Decl, direction: str) -> list[Token]:
        if decl.body is not None:
            return self._interface_block(decl, direction)
        interpolation = [q.text for q in decl.qualifiers if q.text in INTERPOLATION]
        qualifier = interpolation[0] if interpolation else ""
        aux = [q.text for q in decl.qualifiers if q.text in ("centroid", "sample")]
        type_name = self._type_name(decl.type)
        out = []
        for part in decl.declarators:
            name, array, _ = _declarator(part)
            if name.text == "gl_FragCoord":  # GLSL 1.50's way to choose the window origin and pixel centre
                words = {t.text for t in decl.layout}
                self.frag_coord_upper_left = "origin_upper_left" in words
                self.frag_coord_integer = "pixel_center_integer" in words
                continue
            if name.text.startswith("gl_"):
                continue  # another redeclared built-in (gl_Position, gl_PerVertex members ...)
            length = self._array_length(array if array is not None else (decl.type_array or None), name)
            entry = (qualifier, type_name, name.text, length, name)
            if direction == "out":
                self.varyings.append(entry)
            else:
                self.inputs.append(entry)
            suffix = f"[{length}]" if length is not None else ""
            location = f"@@LOCATION:{name.text}@@"
            out.append(name.becomes(
                f"layout(location = {location}) @@INTERP:{name.text}@@{' '.join(aux) + ' ' if aux else ''}"
                f"{direction} {type_name} {safe(name.text)}{suffix};"))
        return out

    def _interface_block(self, decl: _Decl, direction: str) -> list[Token]:
        """``out Name { ... } instance;`` becomes one varying per member, named after the block (so the
        stages match by block name, as in GL); ``instance.member`` in the code is that varying."""
        block = decl.type.text
        if len(decl.declarators) > 1 or (decl.declarators and _declarator(decl.declarators[0])[1] is not None):
            raise ShaderError(f"{decl.first.where()}: arrays of interface blocks are not supported")
        instance = decl.declarators[0][0].text if decl.declarators else None
        out: list[Token] = []
        renamed: dict[str, str] = {}
        for statement in split_top_level(decl.body, ";"):
            member_decl = _parse_decl([t for t in statement if t.text not in PRECISION]) if statement else None
            if member_decl is None:
                continue
            member_decl.qualifiers += [q for q in decl.qualifiers if q.text in INTERPOLATION]
            flattened = []
            for part in member_decl.declarators:
                name = part[0]
                varying = f"relief_{block}_{name.text}" if instance else name.text
                renamed[name.text] = varying
                self.program.varying_names[varying] = f"{block}.{name.text}"
                flattened.append([name.becomes(varying), *part[1:]])
            member_decl.declarators = flattened
            out += self._varying(member_decl, direction)
        if instance:
            self.instances[instance] = renamed
        return out

    def _fragment_output(self, decl: _Decl) -> list[Token]:
        type_name = self._type_name(decl.type)
        out = []
        for part in decl.declarators:
            name, array, _ = _declarator(part)
            if name.text.startswith("gl_"):
                continue
            info = basic(type_name)
            if array is not None or info is None or info[0] != "f" or info[1] != 1:
                raise ShaderError(f"{name.where()}: fragment output {name.text!r} must be a float or vecN "
                                  f"(the target is RGBA colour), not {type_name}{'[]' if array else ''}")
            self.outputs.append((type_name, name.text, name))
            if len(self.outputs) > 1:
                first = self.outputs[0][2]
                raise ShaderError(f"{name.where()}: a second fragment output {name.text!r} (the first is "
                                  f"{first.text!r} at {first.where()}): the program renders one colour target")
            out.append(name.becomes(f"{type_name} {safe(name.text)} = {type_name}(0.0);"))
        return out

    def _subroutine_decl(self, tokens: list[Token], pending: list) -> None:
        words = [t for t in tokens if t.text != ";"]
        if len(words) > 1 and words[1].text == "uniform":
            type_token = words[2]
            if type_token.text not in self.subroutine_types:
                raise ShaderError(f"{type_token.where()}: {type_token.text!r} is not a subroutine type declared "
                                  "before it (`subroutine vec4 name(...);`)")
            for part in split_top_level(words[3:]):
                name, array, _ = _declarator(part)
                if array is not None:
                    raise ShaderError(f"{name.where()}: arrays of subroutine uniforms are not supported")
                functions = self.program.subroutine_functions.get((self.stage, type_token.text), [])
                if not functions:
                    raise ShaderError(f"{name.where()}: no function is declared `subroutine({type_token.text})` "
                                      f"before the subroutine uniform {name.text!r}")
                sub = Subroutine(name.text, type_token.text, list(functions), name.where())
                self.program.interface.subroutines.append(sub)
                self.program.add_uniform(self.stage, Uniform(Field("int", f"relief_sub_{name.text}"), name.where(),
                                                             implicit=True), name)
                pending.append((sub, name))
            return
        # subroutine RET NAME(PARAMS);
        paren = next((k for k, t in enumerate(words) if t.text == "("), None)
        if paren is None or paren < 3:
            raise ShaderError(f"{tokens[0].where()}: expected `subroutine TYPE NAME(PARAMETERS);`")
        self.subroutine_types[words[paren - 1].text] = (words[1:paren - 1], words[paren + 1:matching(words, paren)])

    # -- functions and code ---------------------------------------------------------------------------

    def _function(self, item: _Item) -> list[Token]:
        tokens = list(item.tokens)
        if tokens[0].text == "subroutine":  # subroutine(type1, type2) RET NAME(...)
            if len(tokens) < 2 or tokens[1].text != "(":
                raise ShaderError(f"{tokens[0].where()}: expected `subroutine(TYPE) RET NAME(...)`")
            close = matching(tokens, 1)
            name = self._function_name(tokens[close + 1:])
            for part in split_top_level(tokens[2:close]):
                for type_token in part:
                    if type_token.text not in self.subroutine_types:
                        raise ShaderError(f"{type_token.where()}: {type_token.text!r} is not a subroutine type "
                                          "declared before this function")
                    self.program.subroutine_functions.setdefault((self.stage, type_token.text), []).append(name.text)
            tokens = tokens[close + 1:]
        name = self._function_name(tokens)
        open_paren = tokens.index(name) + 1
        close = matching(tokens, open_paren)
        local = dict(self.samplers)
        params: list[Token] = []
        parameter_parts = split_top_level(tokens[open_paren + 1:close])
        for n, part in enumerate(parameter_parts):
            part = [t for t in part if t.text not in PRECISION]
            sampler_type = next((t for t in part if t.text in SAMPLERS), None)
            if sampler_type is not None:
                kind = SAMPLERS[sampler_type.text]
                pname = part[-1].text if part[-1] is not sampler_type else f"relief_p{n}"
                local[pname] = kind
                params.append(sampler_type.becomes(f"{TEXTURE_TYPE[kind]} {texture_name(pname)}, "
                                                   f"sampler {sampler_name(pname)}"))
            else:
                params.extend(self._code(part, {}))
            if n < len(parameter_parts) - 1:
                params.append(tokens[close].becomes(",", "op"))
        head = self._code(tokens[:open_paren], {})
        if name.text == "main":
            head = [t.becomes("relief_main") if t.text == "main" else t for t in head]
        body = self._code(tokens[close + 1:], local)
        return [*head, tokens[open_paren], *params, tokens[close], *body]

    def _code(self, tokens: list[Token], samplers: dict[str, str]) -> list[Token]:
        out: list[Token] = []
        stack: list[tuple[str | None, list[Token]]] = []
        i = 0
        while i < len(tokens):
            t = tokens[i]
            after = tokens[i + 1] if i + 1 < len(tokens) else None
            if t.kind == "pp":
                out.extend(self._directive(t))
            elif t.kind == "num":
                if t.text.endswith(("lf", "LF")):
                    self._double(t)
                    out.append(t.becomes(t.text[:-2]))
                else:
                    out.append(t)
            elif t.kind == "op":
                if t.text == "(":
                    stack.append((tokens[i - 1].text if i > 0 and tokens[i - 1].kind == "id" else None, []))
                elif t.text == ")" and stack:
                    out.extend(stack.pop()[1])
                out.append(t)
            elif (after is not None and after.text == "(" and t.text in RECT_CALLS and i + 3 < len(tokens)
                  and samplers.get(tokens[i + 2].text) == "rect" and tokens[i + 3].text in (",", ")")):
                i = self._rect_call(tokens, i, out, stack)
                continue
            elif t.text in samplers:
                kind = samplers[t.text]
                callee = stack[-1][0] if stack else None
                whole = i > 0 and tokens[i - 1].text in ("(", ",") and after is not None and after.text in (",", ")")
                if whole and callee in self.functions:
                    out.extend([t.becomes(texture_name(t.text)), t.becomes(",", "op"), t.becomes(sampler_name(t.text))])
                elif kind == "rect":
                    raise ShaderError(f"{t.where()}: sampler2DRect {t.text!r} can be read here only through "
                                      "texture(), texelFetch(), textureSize(), textureProj() or passed to a function")
                else:
                    out.append(t.becomes(f"{COMBINED[kind]}({texture_name(t.text)}, {sampler_name(t.text)})"))
            elif after is not None and after.text == "(" and t.text in LEGACY_CALLS:
                out.append(t.becomes(LEGACY_CALLS[t.text]))
            elif after is not None and after.text == "(" and re.match(r"^shadow\d", t.text):
                raise ShaderError(f"{t.where()}: {t.text}() (depth-comparison lookups) is not supported")
            elif after is not None and after.text == "(" and t.text in ("texture2DRect", "texture2DRectProj"):
                raise ShaderError(f"{t.where()}: {t.text}() needs a sampler2DRect as its first argument")
            elif t.text in self.instances and after is not None and after.text == "." and i + 2 < len(tokens):
                member = tokens[i + 2].text
                if member not in self.instances[t.text]:
                    raise ShaderError(f"{tokens[i + 2].where()}: interface block {t.text!r} has no member {member!r}")
                out.append(t.becomes(self.instances[t.text][member]))
                i += 3
                continue
            elif t.text.startswith("gl_"):
                i = self._builtin(tokens, i, out)
                continue
            elif t.text in DOUBLE_TYPES:
                self._double(t)
                out.append(t.becomes(DOUBLE_TYPES[t.text]))
            elif t.text == "ftransform" and self.stage == "vert":
                self._compat("gl_ModelViewProjectionMatrix", t)
                self._compat("gl_Vertex", t)
                out.append(t.becomes("(relief_gl_ModelViewProjectionMatrix * relief_gl_Vertex)"))
                if after is not None and after.text == "(" and i + 2 < len(tokens) and tokens[i + 2].text == ")":
                    i += 3
                    continue
            elif t.text in RESERVED_NAMES and not (after is not None and after.text == "(" and t.text == "texture"):
                out.append(t.becomes(f"relief_{t.text}"))
            else:
                out.append(t)
            i += 1
        return out

    def _rect_call(self, tokens: list[Token], i: int, out: list[Token], stack: list) -> int:
        call, sampler = tokens[i], tokens[i + 2]
        tex, smp = texture_name(sampler.text), sampler_name(sampler.text)
        if call.text in ("texture", "texture2DRect"):
            out.append(call.becomes(f"relief_rect({tex}, {smp}"))
            stack.append((call.text, []))
        elif call.text in ("textureProj", "texture2DRectProj"):
            out.append(call.becomes(f"relief_rect_proj({tex}, {smp}"))
            stack.append((call.text, []))
        else:  # textureSize(r), texelFetch(r, p): the rectangle has one level, level 0
            out.append(call.becomes(f"{call.text}(sampler2D({tex}, {smp})"))
            stack.append((call.text, [call.becomes(", 0")]))
        self.program.uses_rect = True
        return i + 3

    def _builtin(self, tokens: list[Token], i: int, out: list[Token]) -> int:
        t = tokens[i]
        name = t.text
        if self.stage == "frag" and name == "gl_FragColor":
            out.append(t.becomes("relief_FragColor"))
        elif self.stage == "frag" and name == "gl_FragData":
            if i + 3 < len(tokens) and tokens[i + 1].text == "[" and tokens[i + 2].text in ("0", "0u") \
                    and tokens[i + 3].text == "]":
                out.append(t.becomes("relief_FragColor"))
                return i + 4
            raise ShaderError(f"{t.where()}: only gl_FragData[0] is supported (the program renders one colour "
                              "target)")
        elif self.stage == "frag" and name == "gl_FragCoord":
            out.append(t.becomes("relief_FragCoord"))
        elif name == "gl_VertexID":
            out.append(t.becomes("gl_VertexIndex"))
        elif name == "gl_InstanceID":
            out.append(t.becomes("gl_InstanceIndex"))
        elif name in COMPAT_UNIFORMS:
            self._compat(name, t)
            out.append(t.becomes(f"relief_{name}"))
        elif name in COMPAT_ATTRIBUTES and self.stage == "vert":
            self._compat(name, t)
            out.append(t.becomes(f"relief_{name}"))
        elif name in ("gl_TexCoord", "gl_Color", "gl_FrontColor", "gl_SecondaryColor", "gl_LightSource",
                      "gl_FrontMaterial", "gl_Fog", "gl_ClipVertex", "gl_FogCoord", "gl_MultiTexCoord1"):
            raise ShaderError(f"{t.where()}: {name} is a fixed-function built-in the dialect does not provide: "
                              "declare your own varying or uniform instead")
        else:
            out.append(t)
        return i + 1

    def _compat(self, name: str, token: Token) -> None:
        if name in COMPAT_UNIFORMS and name not in self.compat_uniforms:
            self.compat_uniforms[name] = COMPAT_UNIFORMS[name]
            self.program.add_uniform(self.stage, Uniform(Field(COMPAT_UNIFORMS[name], f"relief_{name}"),
                                                         token.where(), implicit=True), token)
        elif name in COMPAT_ATTRIBUTES and name not in self.compat_attributes:
            self.compat_attributes[name] = COMPAT_ATTRIBUTES[name]
            attribute, type_name = COMPAT_ATTRIBUTES[name]
            self.inputs.append((attribute, type_name, f"relief_{name}", None, token))
            self.program.interface.attributes.add(meshes.VERTEX_ATTRIBUTES[attribute][0])


SHADERTOY_INPUTS = {"iResolution": "vec3", "iTime": "float", "iTimeDelta": "float", "iFrame": "int",
                    "iFrameRate": "float", "iMouse": "vec4", "iDate": "vec4", "iChannelResolution": "vec3[4]",
                    **{f"iChannel{k}": "sampler2D" for k in range(4)}}


def _shadertoy_inputs(tokens: list[Token]) -> list[Token]:
    """A Shadertoy program (one defining mainImage) uses its inputs undeclared: declare those it
    uses and does not declare itself, as Shadertoy's own header does."""
    ids = [t.text for t in tokens if t.kind == "id"]
    if not any(t.text == "mainImage" and n.text == "(" for t, n in itertools.pairwise(tokens)):
        return tokens
    declared = {tokens[k + 2].text for k in range(len(tokens) - 2) if tokens[k].text == "uniform"}
    missing = [name for name in SHADERTOY_INPUTS if name in ids and name not in declared]
    if not missing:
        return tokens
    header: list[Token] = []
    for k, name in enumerate(missing):
        kind, _, array = SHADERTOY_INPUTS[name].partition("[")
        header.append(Token("pp", f"uniform {kind} {name}{'[' + array if array else ''};", "<shadertoy inputs>",
                            k + 1, 1))
    # after #version (and the other directives at the top), before the program's first declaration
    first = next((i for i, t in enumerate(tokens) if t.kind != "pp"), len(tokens))
    body = []
    for token in header:  # tokenised again so the dialect reads them as declarations
        body += tokenize([(token.file, token.line, token.text)])
    return tokens[:first] + body + tokens[first:]


def _constant_value(tokens: list[Token], name: Token, structs: set[str]) -> object:
    """The numbers of a uniform's initialiser: a number, true/false, or constructors of them."""
    text = " ".join(t.text for t in tokens)
    position = 0

    def fail() -> ShaderError:
        return ShaderError(f"{name.where()}: the initialiser of uniform {name.text!r} ({text}) must be numbers, "
                           "true/false or constructors of them (vec3(1.0, 0.5, 0.0))")

    def parse() -> object:
        nonlocal position
        if position >= len(tokens):
            raise fail()
        t = tokens[position]
        sign = 1.0
        while t.text in ("-", "+"):
            sign = -sign if t.text == "-" else sign
            position += 1
            if position >= len(tokens):
                raise fail()
            t = tokens[position]
        if t.kind == "num":
            position += 1
            number = t.text.rstrip("fFuUlL")
            value = float(int(number, 0)) if re.match(r"^0[xX]", number) else float(number)
            return sign * value
        if t.text in ("true", "false"):
            position += 1
            return 1.0 if t.text == "true" else 0.0
        if t.kind == "id" and position + 1 < len(tokens) and tokens[position + 1].text in ("(", "["):
            constructor = DOUBLE_TYPES.get(t.text, t.text)
            if basic(constructor) is None and constructor not in structs:
                raise fail()
            position += 1
            if tokens[position].text == "[":  # float[3](...)
                position = matching(tokens, position) + 1
                constructor += "[]"
            if position >= len(tokens) or tokens[position].text != "(":
                raise fail()
            close = matching(tokens, position)
            position += 1
            args = []
            while position < close:
                args.append(parse())
                if position < close and tokens[position].text == ",":
                    position += 1
                elif position != close:
                    raise fail()
            position = close + 1
            return {"constructor": constructor, "args": args, "sign": sign}
        raise fail()

    value = parse()
    if position != len(tokens):
        raise fail()
    return value


# -- the whole program -------------------------------------------------------------------------------


class _Program:
    def __init__(self) -> None:
        self.interface = Interface()
        self.subroutine_functions: dict[tuple[str, str], list[str]] = {}
        self.uses_rect = False
        self.varying_names: dict[str, str] = {}   # flattened interface block member -> Block.member
        self._texture_where: dict[str, tuple[str, str]] = {}

    def add_texture(self, name: Token, kind: str) -> None:
        if name.text in self._texture_where:
            where, other = self._texture_where[name.text]
            if other != kind:
                raise ShaderError(f"{name.where()}: sampler {name.text!r} is declared here as a {kind} sampler and "
                                  f"at {where} as a {other} sampler: make them agree")
            return
        self._texture_where[name.text] = (name.where(), kind)
        self.interface.textures.append(Texture(name.text, kind, name.where()))

    def add_uniform(self, stage: str, uniform: Uniform, token: Token) -> None:
        members = self.interface.uniforms[stage]
        for other in members:
            if other.field.name == uniform.field.name:
                raise ShaderError(f"{token.where()}: uniform {uniform.field.name!r} is declared twice (first at "
                                  f"{other.where})")
        other_stage = "frag" if stage == "vert" else "vert"
        for other in self.interface.uniforms[other_stage]:
            if other.field.name == uniform.field.name and (other.field.type, other.field.array) != (
                    uniform.field.type, uniform.field.array):
                raise ShaderError(f"{token.where()}: uniform {uniform.field.name!r} is a {uniform.field.type} here "
                                  f"and a {other.field.type} at {other.where}: make them agree")
        members.append(uniform)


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
    program = _Program()

    def lines_of(stage_source: str | Path, default_name: str) -> tuple[list[tuple[str, int, str]], str]:
        if isinstance(stage_source, Path):
            return read_program_file(stage_source)
        return source_lines(stage_source, default_name), default_name

    frag_lines, frag_name = lines_of(fragment, "<fragment>")
    frag = _Stage(frag_lines, "frag", frag_name, program)
    if vertex is None:
        program.interface.fullscreen = True
        vert = _Stage(source_lines(_fullscreen_vertex(frag), "<full-screen triangle>"), "vert",
                      "<full-screen triangle>", program)
    else:
        vert_lines, vert_name = lines_of(vertex, "<vertex>")
        vert = _Stage(vert_lines, "vert", vert_name, program)
    for stage in (vert, frag):
        if not stage.has_main and not (stage is frag and stage.has_main_image):
            also = " (nor mainImage)" if stage is frag else ""
            raise ShaderError(f"{stage.display}: no `void main()` found{also}: is this a GLSL program of that stage?")
    vert_tokens = vert.rewrite()
    frag_tokens = frag.rewrite()
    _choose_subroutines(program.interface, subroutines or {})
    locations = _match_varyings(vert, frag)
    vertex_source = _assemble(vert, vert_tokens, locations, program)
    fragment_source = _assemble(frag, frag_tokens, locations, program)
    return Translation(vertex_source, fragment_source, program.interface)


def _fullscreen_vertex(frag: _Stage) -> str:
    """The vertex stage of a fragment-only program: one triangle over the image, with the
    glslViewer-style varyings the fragment stage reads."""
    outs, sets = [], []
    for item in frag.items:
        if item.kind != "decl":
            continue
        decl = _parse_decl(item.tokens)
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


def _match_varyings(vert: _Stage, frag: _Stage) -> dict[str, tuple[int, str]]:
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


# A rectangle texture is read as GL reads one: in texels, clamped to its edge, one level.
RECT_HELPERS = """vec4 relief_rect(texture2D t, sampler s, vec2 p) {
    ivec2 last = textureSize(sampler2D(t, s), 0) - 1;
    return texelFetch(sampler2D(t, s), clamp(ivec2(floor(p)), ivec2(0), last), 0);
}
vec4 relief_rect(texture2D t, sampler s, vec2 p, float bias) { return relief_rect(t, s, p); }
vec4 relief_rect_proj(texture2D t, sampler s, vec3 p) { return relief_rect(t, s, p.xy / p.z); }
vec4 relief_rect_proj(texture2D t, sampler s, vec4 p) { return relief_rect(t, s, p.xy / p.w); }"""


def _assemble(stage: _Stage, body: list[Token], locations: dict[str, tuple[int, str]], program: _Program) -> Source:
    interface = program.interface
    anchor = Token("pp", "", DIALECT, 1, 1)

    def synthetic(text: str, line: int) -> list[Token]:
        return [Token("pp", row, DIALECT, line + k, 1) for k, row in enumerate(text.splitlines())]

    # varyings: locations and interpolation now that both stages are known
    def place(token: Token) -> Token:
        text = token.text
        for name in re.findall(r"@@LOCATION:(\w+)@@", text):
            location, qualifier = locations.get(name, (0, ""))
            text = text.replace(f"@@LOCATION:{name}@@", str(location))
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
    for attribute, type_name, name, _, token in stage.inputs if stage.stage == "vert" else []:
        location = meshes.VERTEX_ATTRIBUTES[attribute][0]
        header.append(token.becomes(f"layout(location = {location}) in {ATTRIBUTE_TYPES[attribute]} relief_in_{name};",
                                    "pp"))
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
    cases = " ".join(
        f"case {k}: {'return ' if ret_text != 'void' else ''}{fn}({args}); {'break; ' if ret_text == 'void' else ''}"
        for k, fn in enumerate(sub.functions))
    fallback = "" if ret_text == "void" else f" return {sub.functions[0]}({args});"
    return (f"{ret_text} {sub.name}({', '.join(declared)}) {{ switch (relief_sub_{sub.name}) {{ {cases}}}"
            f"{fallback} }}")


def _wrapper(stage: _Stage, copies: list[str]) -> str:
    """The stage's ``main``: uniform and attribute copies, the user's main (or mainImage), then what
    GL does after it (clip z remapped, the colour output widened to RGBA)."""
    lines = ["void main() {"]
    lines += [f"    {c}" for c in copies]
    if stage.stage == "vert":
        for attribute, type_name, name, _, _ in stage.inputs:
            lines.append(f"    {safe(name)} = {_widen(f'relief_in_{name}', ATTRIBUTE_TYPES[attribute], type_name)};")
        lines.append("    relief_main();")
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
