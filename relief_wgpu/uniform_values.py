"""Uniform values for a translated program: parsed from the command line or TOML, checked against
the declared types, and packed into each stage's std140 block.

A value for a uniform comes from, in order: what the user gave (``--uniform``, ``--uniforms``,
``uniforms=``), the declaration's initialiser, the well-known names; a uniform with none of these
is an error naming it, where it is declared, and how to give it. Matrices are given column-major
(as ``glUniformMatrix*fv`` takes them): 4, 9 or 16 numbers, or a list of columns.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .errors import ParameterError, ShaderError
from .glsl_dialect import Interface, Uniform
from .std140 import Field, Leaf, basic, block_size, leaves
from .well_known import Frame, well_known_value

_PATH = re.compile(r"^[A-Za-z_]\w*(\[\d+\])?(\.[A-Za-z_]\w*(\[\d+\])?)*$")


def parse_value(text: str, what: str) -> object:
    """A ``--uniform`` value: true/false, a number, or comma-separated numbers."""
    words = [w.strip() for w in text.split(",")]
    values: list[float] = []
    for word in words:
        if word.lower() in ("true", "false"):
            values.append(1.0 if word.lower() == "true" else 0.0)
            continue
        try:
            values.append(float(word))
        except ValueError:
            raise ParameterError(f"{what}: {word!r} is not a number (give numbers separated by commas, or "
                                 "true/false)") from None
    return values[0] if len(values) == 1 else values


def parse_assignments(items: list[str], option: str = "--uniform") -> dict[str, object]:
    """``NAME=VALUE`` strings as a dict; NAME may be a path into arrays and structs (``lights[1].color``)."""
    out: dict[str, object] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not _PATH.match(name):
            raise ParameterError(f"{option} {item!r}: give NAME=VALUE (e.g. {option} lightPosition=1,2,3)")
        out[name] = parse_value(value, f"{option} {name}")
    return out


def load_uniform_file(path: str | Path) -> dict[str, object]:
    """The uniforms of a TOML file: ``name = value`` pairs, values numbers, booleans, lists or tables."""
    import tomllib

    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParameterError(f"--uniforms {p}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"--uniforms {p}: cannot read it ({exc})") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"--uniforms {p}: not valid TOML ({exc})") from exc
    return data


def _numbers(value: object, what: str) -> list[float]:
    """``value`` flattened to numbers (nested lists of columns allowed)."""
    if isinstance(value, bool):
        return [1.0 if value else 0.0]
    if isinstance(value, (int, float, np.integer, np.floating)):
        return [float(value)]
    if isinstance(value, np.ndarray):
        return [float(v) for v in value.reshape(-1)]
    if isinstance(value, (list, tuple)):
        out: list[float] = []
        for v in value:
            out.extend(_numbers(v, what))
        return out
    raise ParameterError(f"{what}: expected numbers, got {type(value).__name__} {value!r}")


def _evaluate(value: object, type_name: str, structs: Mapping[str, list[Field]], what: str) -> object:
    """An initialiser's constructor tree as plain values (numbers, lists, dicts for structs)."""
    if not isinstance(value, dict):
        return value
    sign = value["sign"]
    constructor, args = value["constructor"], value["args"]
    if constructor in structs:
        fields = structs[constructor]
        if len(args) != len(fields):
            raise ShaderError(f"{what}: {constructor}(...) needs {len(fields)} values, got {len(args)}")
        return {f.name: _evaluate(a, f.type, structs, what) for f, a in zip(fields, args, strict=True)}
    info = basic(constructor)
    if info is None:  # an array constructor float[3](...)
        element = re.sub(r"\[.*$", "", constructor)
        return [_evaluate(a, element, structs, what) for a in args]
    _, columns, rows = info
    flat: list[float] = []
    for a in args:
        flat.extend(_numbers(_evaluate(a, type_name, structs, what), what))
    count = columns * rows
    if len(flat) == 1 and count > 1:
        if columns > 1:  # matN(s): s on the diagonal
            flat = [flat[0] if c == r else 0.0 for c in range(columns) for r in range(rows)]
        else:
            flat = flat * count
    if len(flat) != count:
        raise ShaderError(f"{what}: {constructor}(...) has {len(flat)} components, needs {count}")
    return [sign * v for v in flat]


class _Packer:
    def __init__(self, interface: Interface, stage: str, given: Mapping[str, object], frame: Frame) -> None:
        self.structs = interface.structs[stage]
        self.given = given
        self.frame = frame

    def pack(self, members: list[Uniform]) -> np.ndarray:
        fields = [u.field for u in members]
        block = np.zeros(block_size(fields, self.structs), np.uint8)
        layout, _ = leaves(fields, self.structs)
        values: dict[str, list[float]] = {}
        for uniform in members:
            values.update(self._resolve(uniform))
        for leaf in layout:
            self._write(block, leaf, values[leaf.path])
        return block

    def _resolve(self, uniform: Uniform) -> dict[str, list[float]]:
        f = uniform.field
        prefix = f.name
        given = {k: v for k, v in self.given.items() if k == prefix or k.startswith((prefix + "[", prefix + "."))}
        out: dict[str, list[float]] = {}
        layout, _ = leaves([f], self.structs)
        what = f"uniform {f.name!r} ({uniform.where})"
        whole = given.pop(prefix, None)
        if whole is not None:
            out.update(self._split(f, whole, f"{what}, as given"))
        for path, value in given.items():
            matches = [leaf for leaf in layout if leaf.path == path or leaf.path.startswith((path + ".", path + "["))]
            if not matches:
                raise ParameterError(f"{path}: {what} has no member {path!r} (its parts: "
                                     f"{', '.join(leaf.path for leaf in layout)})")
            out.update(self._split_leaves(matches, value, f"{path} (of {what})", path))
        missing = [leaf for leaf in layout if leaf.path not in out]
        if missing and uniform.default is not None:
            default = _evaluate(uniform.default, f.type, self.structs, what)
            for path, numbers in self._split(f, default, f"{what}, its initialiser").items():
                out.setdefault(path, numbers)
            missing = [leaf for leaf in layout if leaf.path not in out]
        if missing and f.type.startswith("relief_block_"):  # a named uniform block: its members may be well known
            for member in self.structs[f.type]:
                inner = [leaf for leaf in layout if leaf.path.startswith(f"{prefix}.{member.name}")]
                known = self._well_known(member, uniform.where) if set(inner) & set(missing) else None
                if known is not None:
                    for path, numbers in self._split_leaves(inner, known, what, f"{prefix}.{member.name}").items():
                        out.setdefault(path, numbers)
            missing = [leaf for leaf in layout if leaf.path not in out]
        if missing:
            known = self._well_known(f, uniform.where)
            if known is not None:
                out.update(self._split(f, known, what))
                missing = []
        if missing:
            raise ShaderError(f"{uniform.where}: uniform {f.name!r} ({f.type}{f'[{f.array}]' if f.array else ''}) has "
                              f"no value: give one with --uniform {missing[0].path}=..., in a --uniforms TOML file, "
                              "or with an initialiser in the declaration")
        return out

    def _well_known(self, f: Field, where: str) -> np.ndarray | None:
        """The well-known value of ``f`` (matrices column-major), None if its name is not well known."""
        try:
            known = well_known_value(f.name, f.type, f.array, self.frame)
        except ValueError as exc:
            raise ShaderError(f"{where}: {exc}") from None
        info = basic(f.type)
        return known.T if known is not None and info and info[1] > 1 else known

    def _split(self, f: Field, value: object, what: str) -> dict[str, list[float]]:
        layout, _ = leaves([f], self.structs)
        return self._split_leaves(layout, value, what, f.name)

    def _split_leaves(self, layout: list[Leaf], value: object, what: str, base: str) -> dict[str, list[float]]:
        """The numbers of each of ``layout``'s leaves, all under the path ``base``, from ``value``: a
        table by member name (a struct), a list per element (an array), or the numbers in order."""
        if isinstance(value, dict):
            out: dict[str, list[float]] = {}
            for key, inner in value.items():
                matches = [leaf for leaf in layout if leaf.path == f"{base}.{key}"
                           or leaf.path.startswith((f"{base}.{key}[", f"{base}.{key}."))]
                if not matches:
                    raise ParameterError(f"{what}: no member {key!r}")
                out.update(self._split_leaves(matches, inner, f"{what}.{key}", f"{base}.{key}"))
            return out
        nested = isinstance(value, (list, tuple)) and any(isinstance(v, (list, tuple, dict)) for v in value)
        if len(layout) > 1 and nested:  # one entry per array element
            if len(layout) % len(value):
                raise ParameterError(f"{what}: {len(value)} elements given for {len(layout)} parts")
            group = len(layout) // len(value)
            out = {}
            for k, inner in enumerate(value):
                out.update(self._split_leaves(layout[k * group:(k + 1) * group], inner, f"{what}[{k}]", f"{base}[{k}]"))
            return out
        numbers = _numbers(value, what)
        need = sum(leaf.count for leaf in layout)
        if len(numbers) != need:
            shape = " + ".join(f"{leaf.path} {leaf.count}" for leaf in layout[:4])
            shape += " + ..." if len(layout) > 4 else ""
            raise ParameterError(f"{what}: needs {need} number{'s' if need != 1 else ''} ({shape}), got "
                                 f"{len(numbers)}")
        out, k = {}, 0
        for leaf in layout:
            out[leaf.path] = numbers[k:k + leaf.count]
            k += leaf.count
        return out

    def _write(self, block: np.ndarray, leaf: Leaf, numbers: list[float]) -> None:
        for v in numbers:
            if not math.isfinite(v):
                raise ParameterError(f"uniform {leaf.path}: {v} is not a finite number")
        dtype = {"f": np.float32, "i": np.int32, "u": np.uint32, "b": np.uint32}[leaf.scalar]
        if leaf.scalar in "iub":
            if any(v != int(v) for v in numbers):
                raise ParameterError(f"uniform {leaf.path}: is an integer type; got {numbers}")
            if leaf.scalar in "ub" and any(v < 0 for v in numbers):
                raise ParameterError(f"uniform {leaf.path}: cannot be negative; got {numbers}")
            if leaf.scalar == "b":
                numbers = [1.0 if v else 0.0 for v in numbers]
        # Stored in 32 bits: a value beyond them would wrap, become inf, or stop numpy with a traceback.
        info = np.finfo(dtype) if leaf.scalar == "f" else np.iinfo(dtype)
        low, high = float(info.min), float(info.max)   # Python floats: no float32 cast to overflow
        beyond = [v for v in numbers if not low <= v <= high]
        if beyond:
            kind = {"f": "float", "i": "int", "u": "uint", "b": "bool"}[leaf.scalar]
            shown = (lambda v: f"{v:g}") if leaf.scalar == "f" else (lambda v: str(int(v)))
            raise ParameterError(f"uniform {leaf.path}: {shown(beyond[0])} does not fit a 32-bit {kind} "
                                 f"({shown(low)} to {shown(high)})")
        for column in range(leaf.columns):
            part = np.array(numbers[column * leaf.rows:(column + 1) * leaf.rows], dtype)
            start = leaf.offset + 16 * column
            block[start:start + part.nbytes] = np.frombuffer(part.tobytes(), np.uint8)


def pack_blocks(interface: Interface, given: Mapping[str, object], frame: Frame) -> dict[str, np.ndarray]:
    """Each stage's uniform block (stage -> bytes); ParameterError for a value that is given but
    declared nowhere, or of the wrong shape."""
    declared = {u.field.name for stage in ("vert", "frag") for u in interface.uniforms[stage]}
    for name in given:
        top = re.split(r"[.\[]", name, maxsplit=1)[0]
        if top not in declared:
            names = sorted(n for n in declared if not n.startswith("relief_"))
            raise ParameterError(f"uniform {name!r} is given but the program declares no uniform {top!r} "
                                 f"(it declares: {', '.join(names) or 'none'})")
    return {stage: _Packer(interface, stage, given, frame).pack(interface.uniforms[stage])
            for stage in ("vert", "frag") if interface.uniforms[stage]}
