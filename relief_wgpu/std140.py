"""std140 layout of GLSL uniform types, for packing a program's uniform block on the host.

A type is a name (``float``, ``bvec3``, ``mat3x4``, a struct's name) with an optional array
length. :func:`leaves` lists every scalar, vector or matrix a block holds, with its byte offset,
so a value given by name (``lights[1].position``) lands where the shader reads it.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

from .errors import ShaderError

_SCALARS = {"float": "f", "int": "i", "uint": "u", "bool": "b"}
_VECTOR = re.compile(r"^([biu]?)vec([234])$")
_MATRIX = re.compile(r"^mat([234])(?:x([234]))?$")


@dataclass(frozen=True)
class Field:
    """A struct member or a block member: type name, member name, array length (None: not an array)."""

    type: str
    name: str
    array: int | None = None


@dataclass(frozen=True)
class Leaf:
    """One scalar, vector or matrix of a block: where it is and what it holds."""

    path: str          # "light.position", "weights[2]"
    scalar: str        # 'f', 'i', 'u' or 'b'
    columns: int       # 1 for scalars and vectors
    rows: int          # components per column
    offset: int        # bytes from the start of the block

    @property
    def count(self) -> int:
        """How many numbers the leaf takes."""
        return self.columns * self.rows


def basic(type_name: str) -> tuple[str, int, int] | None:
    """(scalar, columns, rows) of a non-struct type, None for any other name."""
    if type_name in _SCALARS:
        return _SCALARS[type_name], 1, 1
    vector = _VECTOR.match(type_name)
    if vector:
        return {"": "f", "b": "b", "i": "i", "u": "u"}[vector.group(1)], 1, int(vector.group(2))
    matrix = _MATRIX.match(type_name)
    if matrix:
        columns = int(matrix.group(1))
        return "f", columns, int(matrix.group(2) or columns)
    return None


def _round(value: int, alignment: int) -> int:
    return -(-value // alignment) * alignment


def size_align(type_name: str, structs: Mapping[str, list[Field]]) -> tuple[int, int]:
    """(size, alignment) in bytes of one element of ``type_name`` (rules 1-9 of std140)."""
    info = basic(type_name)
    if info is not None:
        _, columns, rows = info
        if columns > 1:  # a matrix: an array of column vectors, each padded to a vec4
            return 16 * columns, 16
        return (4 * rows, 4 if rows == 1 else (8 if rows == 2 else 16))
    if type_name not in structs:
        raise ShaderError(f"uniform type {type_name!r} is not a GLSL type the block can hold")
    offset, alignment = 0, 16
    for member in structs[type_name]:
        size, align = field_size_align(member, structs)
        offset = _round(offset, align) + size
        alignment = max(alignment, align)
    return _round(offset, 16), _round(alignment, 16)


def field_size_align(member: Field, structs: Mapping[str, list[Field]]) -> tuple[int, int]:
    """(size, alignment) of a member, arrays included (each element padded to 16 bytes)."""
    size, align = size_align(member.type, structs)
    if member.array is None:
        return size, align
    stride = _round(size, 16)
    return stride * member.array, max(_round(align, 16), 16)


def leaves(members: list[Field], structs: Mapping[str, list[Field]], base: int = 0,
           prefix: str = "") -> tuple[list[Leaf], int]:
    """Every leaf of ``members`` laid out from ``base``, and the end offset."""
    out: list[Leaf] = []
    offset = base
    for member in members:
        size, align = field_size_align(member, structs)
        offset = _round(offset, align)
        element_size, _ = size_align(member.type, structs)
        stride = _round(element_size, 16) if member.array is not None else element_size
        for index in range(member.array if member.array is not None else 1):
            path = f"{prefix}{member.name}" + (f"[{index}]" if member.array is not None else "")
            start = offset + index * stride
            info = basic(member.type)
            if info is None:
                inner, _ = leaves(structs[member.type], structs, start, path + ".")
                out.extend(inner)
            else:
                scalar, columns, rows = info
                out.append(Leaf(path, scalar, columns, rows, start))
        offset += size
    return out, offset


def block_size(members: list[Field], structs: Mapping[str, list[Field]]) -> int:
    """The block's size in bytes, rounded to 16 (and at least 16, as WebGPU wants)."""
    _, end = leaves(members, structs)
    return max(_round(end, 16), 16)
