"""GLSL and WGSL sources: the ``#include`` preprocessor, two compilers, errors mapped to file:line.

GLSL goes to the device by one of two compilers, chosen per pipeline so that a
pipeline's stages always agree (a naga-GLSL stage cannot be linked with a SPIR-V
or WGSL stage):

* ``naga``: the expanded GLSL string is handed to ``create_shader_module``, which
  runs naga's GLSL front end in-process. naga knows no ``#include`` and reports
  errors as byte spans, so includes are expanded here and spans mapped back.
* ``glslang``: ``glslangValidator -V`` (target vulkan1.0: naga rejects the
  vulkan1.3 compute SPIR-V) turns the expanded source into SPIR-V, cached on
  disk by the hash of the source, the stage and glslang's version.

Every failure is a :class:`~relief_wgpu.errors.ShaderError` naming the
original file, line and column, with the source line, a caret, and the
compiler's own message.
"""

from __future__ import annotations

import hashlib
import os
import re
import subprocess
import tempfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

from .errors import ShaderError

COMPILERS = ("naga", "glslang")
STAGES = {".vert": "vert", ".frag": "frag", ".comp": "comp"}
_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*(//.*)?$')
_VERSION = re.compile(r"^\s*#\s*version\b")


def _source_dir(name: str) -> Path:
    """``glsl/`` or ``wgsl/``: inside the installed package, else at the top of a checkout."""
    here = Path(__file__).resolve().parent
    for candidate in (here / name, here.parent / name):
        if candidate.is_dir():
            return candidate
    raise ShaderError(f"shader folder '{name}/' not found beside {here}; reinstall relief-wgpu")


def glsl_root() -> Path:
    """The folder holding the GLSL sources (``#include`` paths are relative to it)."""
    return _source_dir("glsl")


def wgsl_root() -> Path:
    """The folder holding the WGSL compute kernels."""
    return _source_dir("wgsl")


def default_compiler() -> str:
    """The compiler named by ``RELIEF_WGPU_COMPILER``, else ``naga``."""
    return check_compiler(os.environ.get("RELIEF_WGPU_COMPILER") or "naga")


def check_compiler(name: str) -> str:
    """Return ``name`` if it is a known compiler, else raise a ShaderError listing them."""
    if name not in COMPILERS:
        raise ShaderError(f"unknown shader compiler {name!r}; choose one of: {', '.join(COMPILERS)}")
    return name


@dataclass(frozen=True)
class Source:
    """An expanded shader: its text and, per output line, the (file, line) it came from."""

    name: str
    stage: str
    text: str
    line_map: tuple[tuple[str, int], ...]

    def origin(self, line: int) -> tuple[str, int]:
        """The original (file, 1-based line) of 1-based line ``line`` of the expanded text."""
        if 1 <= line <= len(self.line_map):
            return self.line_map[line - 1]
        return (self.name, line)

    @property
    def key(self) -> str:
        """A hash of the expanded text and stage (pipeline and SPIR-V cache key)."""
        return hashlib.sha256(f"{self.stage}\0{self.text}".encode()).hexdigest()


def _format_define(value: object) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    return str(value)


def _expand_includes(path: Path, root: Path) -> tuple[list[str], list[tuple[str, int]], str]:
    """(lines, per-line (file, line) origins, display name) of ``path`` with its ``#include "x"``
    lines (relative to ``root``) expanded, each file once. Include cycles and unknown includes
    are ShaderErrors naming the including file and line."""
    lines: list[str] = []
    origins: list[tuple[str, int]] = []
    done: set[Path] = set()

    def display(p: Path) -> str:
        try:
            return str(p.relative_to(root))
        except ValueError:
            return str(p)

    def expand(file: Path, stack: tuple[Path, ...], where: str) -> None:
        if file in stack:
            chain = " -> ".join(display(p) for p in (*stack, file))
            raise ShaderError(f"{where}: include cycle: {chain}")
        if file in done:
            return
        try:
            text = file.read_text(encoding="utf-8")
        except OSError as exc:
            raise ShaderError(f"{where}: cannot read {display(file)!r}: {exc.strerror or exc}") from exc
        done.add(file)
        for number, line in enumerate(text.splitlines(), start=1):
            match = _INCLUDE.match(line)
            if match:
                target = (root / match.group(1)).resolve()
                if not target.is_file():
                    raise ShaderError(
                        f"{display(file)}:{number}: unknown include {match.group(1)!r} (looked in {root})"
                    )
                expand(target, (*stack, file), f"{display(file)}:{number}")
                continue
            lines.append(line)
            origins.append((display(file), number))

    expand(path.resolve(), (), display(path))
    return lines, origins, display(path)


def preprocess(path: str | Path, defines: Mapping[str, object] | None = None, root: Path | None = None) -> Source:
    """Expand ``#include "x"`` (relative to ``root``, default ``glsl/``) once per file, with defines.

    Defines, and ``RELIEF_STAGE_VERT`` / ``_FRAG`` / ``_COMP`` for the file's stage, are
    injected right after ``#version``, which must be the first line
    (wgpu takes a GLSL string for WGSL when anything precedes it).
    """
    root = root or glsl_root()
    path = Path(path)
    if not path.is_absolute():
        path = root / path
    stage = STAGES.get(path.suffix)
    if stage is None:
        raise ShaderError(f"{path.name}: unknown shader stage; name it *.vert, *.frag or *.comp")
    lines, origins, name = _expand_includes(path, root)
    if not lines or not _VERSION.match(lines[0]):
        raise ShaderError(f"{name}:1: the first line must be #version 450")
    injected = {f"RELIEF_STAGE_{stage.upper()}": 1, **(defines or {})}
    lines[1:1] = [f"#define {key} {_format_define(value)}" for key, value in injected.items()]
    origins[1:1] = [(f"<define {key}>", 1) for key in injected]
    text = "\n".join(lines) + "\n"
    for marker in ("@vertex", "@fragment", "@compute"):
        if marker in text:
            number = next(i for i, line in enumerate(lines, 1) if marker in line)
            file, line_no = origins[number - 1]
            raise ShaderError(f"{file}:{line_no}: {marker!r} makes wgpu read GLSL as WGSL; reword it")
    return Source(name, stage, text, tuple(origins))


def _caret(source: Source, line: int, column: int | None) -> str:
    text_lines = source.text.splitlines()
    if not 1 <= line <= len(text_lines):
        return ""
    code = text_lines[line - 1]
    caret = "" if column is None else "\n    " + " " * (column - 1) + "^"
    return f"\n    {code}{caret}"


def _error(source: Source, line: int | None, column: int | None, message: str, compiler: str) -> ShaderError:
    if line is None:
        return ShaderError(f"{source.name}: {compiler} gave no location:\n{message}")
    file, file_line = source.origin(line)
    where = f"{file}:{file_line}" + (f":{column}" if column else "")
    return ShaderError(f"{where}: {compiler}: {message}{_caret(source, line, column)}")


def naga_error(source: Source, message: str) -> ShaderError:
    """Map naga's byte spans (``Span { start: N, end: M }``) in ``message`` to file:line:col."""
    match = re.search(r"Span \{ start: (\d+), end: \d+ \}", message)
    if match and int(match.group(1)) > 0:
        offset = int(match.group(1))
        before = source.text[:offset]
        line = before.count("\n") + 1
        column = offset - (before.rfind("\n") + 1) + 1
        kind = re.search(r"kind: (.*?), meta: Span", message)
        return _error(source, line, column, kind.group(1) if kind else message, "naga")
    # Validator errors carry a codespan box that always points at line 1: useless, so drop it.
    return _error(source, None, None, message.strip(), "naga")


def glslang_error(source: Source, output: str) -> ShaderError:
    """Map the first ``ERROR: file:LINE: message`` of glslangValidator's output."""
    match = re.search(r"ERROR: [^:\n]*:(\d+): (.*)", output)
    if match:
        return _error(source, int(match.group(1)), None, match.group(2).strip(), "glslang")
    return _error(source, None, None, output.strip(), "glslang")


def cache_dir() -> Path:
    """The root of relief-wgpu's on-disk caches (``RELIEF_WGPU_CACHE`` or ~/.cache/relief-wgpu)."""
    base = os.environ.get("RELIEF_WGPU_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "relief-wgpu"
    )
    return Path(base)


def spirv(source: Source) -> bytes:
    """SPIR-V for ``source`` from glslangValidator, cached on disk."""
    from .gpu import glslang_version

    version = glslang_version()
    if version is None:
        raise ShaderError(
            "glslangValidator not found: install it (`sudo apt-get install glslang-tools`) or use --compiler naga"
        )
    key = hashlib.sha256(f"{version}\0{source.key}".encode()).hexdigest()
    cached = cache_dir() / "spirv" / f"{key}.spv"
    if cached.is_file():
        return cached.read_bytes()
    with tempfile.TemporaryDirectory(prefix="relief-glslang-") as tmp:
        src = Path(tmp) / f"shader.{source.stage}"
        out = Path(tmp) / "shader.spv"
        src.write_text(source.text, encoding="utf-8")
        proc = subprocess.run(
            ["glslangValidator", "-V", "--target-env", "vulkan1.0", "-S", source.stage, "-o", str(out), str(src)],
            capture_output=True,
            text=True,
        )
        if proc.returncode != 0 or not out.is_file():
            raise glslang_error(source, proc.stdout + proc.stderr)
        code = out.read_bytes()
    try:
        cached.parent.mkdir(parents=True, exist_ok=True)
        tmp_path = cached.with_suffix(f".{os.getpid()}.tmp")
        tmp_path.write_bytes(code)
        os.replace(tmp_path, cached)
    except OSError:
        pass  # a read-only cache only costs speed
    return code


def create_module(device: object, source: Source, compiler: str) -> object:
    """Compile ``source`` with ``compiler`` ('naga' or 'glslang') into a GPUShaderModule."""
    check_compiler(compiler)
    if compiler == "naga":
        try:
            # wgpu-py picks the GLSL stage from the label: it must contain only the stage word.
            return device.create_shader_module(label=source.stage, code=source.text)
        except Exception as exc:
            raise naga_error(source, str(exc)) from exc
    code = spirv(source)
    try:
        return device.create_shader_module(label=source.name, code=code)
    except Exception as exc:
        raise ShaderError(f"{source.name}: naga rejected glslang's SPIR-V:\n{exc}") from exc


def load_wgsl(name: str) -> Source:
    """``wgsl/<name>`` with its ``#include "common/x.wgsl"`` lines expanded (WGSL has no
    preprocessor of its own; this is the project's, as for GLSL)."""
    path = wgsl_root() / name
    if not path.is_file():
        raise ShaderError(f"WGSL kernel {path} not found; reinstall relief-wgpu")
    lines, origins, display = _expand_includes(path, wgsl_root())
    return Source(display, "comp", "\n".join(lines) + "\n", tuple(origins))


def _wgsl_error(source: Source, message: str) -> ShaderError:
    # naga's WGSL messages point at "wgsl:LINE:COL" of the expanded text: name the original file.
    def original(match: re.Match) -> str:
        file, line = source.origin(int(match.group(1)))
        return f"wgsl/{file}:{line}:{match.group(2)}"

    located = re.sub(r"wgsl:(\d+):(\d+)", original, message)
    return ShaderError(f"wgsl/{source.name}: {located}")


def create_wgsl_module(device: object, name: str) -> object:
    """Compile ``wgsl/<name>``; errors name the original file and line."""
    source = load_wgsl(name)
    try:
        return device.create_shader_module(label=name, code=source.text)
    except Exception as exc:
        raise _wgsl_error(source, str(exc)) from exc


def shader_files() -> Iterator[Path]:
    """Every compilable GLSL stage under ``glsl/`` (not the includes in ``common/``, nor the
    course's slide programs in ``course/``, which go through relief_wgpu.course's dialect pass)."""
    root = glsl_root()
    for path in sorted(root.rglob("*")):
        parts = path.relative_to(root).parts
        if path.suffix in STAGES and "common" not in parts and "course" not in parts:
            yield path
