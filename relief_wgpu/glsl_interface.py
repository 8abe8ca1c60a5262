"""What a translated program needs from the host: its uniforms (per stage), textures, mesh
attributes and subroutines, and the state the translation keeps while it reads both stages."""

from __future__ import annotations

from dataclasses import dataclass, field

from .errors import ShaderError
from .glsl_lexer import Token
from .shaders import Source
from .std140 import Field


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
    flip_images: bool = False   # mainImage or full screen: 2-D images flipped, as Shadertoy and glslViewer load them

    def texture_binding(self, name: str) -> int:
        """Binding of texture ``name`` in set 1 (its sampler is the next binding)."""
        return 2 * [t.name for t in self.textures].index(name)


@dataclass
class Translation:
    """A translated program: the two stages as compiler-ready sources, and the interface."""

    vertex: Source
    fragment: Source
    interface: Interface


class ProgramState:
    """What the translation of one program collects while it reads both stages."""

    def __init__(self) -> None:
        self.interface = Interface()
        self.subroutine_functions: dict[tuple[str, str], list[str]] = {}
        self.uses_rect = False
        self.y_derivatives: set[str] = set()   # dFdy and its kin the fragment stage calls
        self.varying_names: dict[str, str] = {}   # flattened interface block member -> Block.member
        self._texture_where: dict[str, tuple[str, str]] = {}

    def add_texture(self, name: Token, kind: str) -> None:
        """Sampler ``name`` of ``kind``, once for both stages (ShaderError if they disagree)."""
        if name.text in self._texture_where:
            where, other = self._texture_where[name.text]
            if other != kind:
                raise ShaderError(f"{name.where()}: sampler {name.text!r} is declared here as a {kind} sampler and "
                                  f"at {where} as a {other} sampler: make them agree")
            return
        self._texture_where[name.text] = (name.where(), kind)
        self.interface.textures.append(Texture(name.text, kind, name.where()))

    def add_uniform(self, stage: str, uniform: Uniform, token: Token) -> None:
        """A uniform of ``stage``'s block (ShaderError if declared twice, or otherwise in the other stage)."""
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
