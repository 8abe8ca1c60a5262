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

import contextlib
import hashlib
import logging
import os
import re
import shutil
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
    # Per output line, (output column, original column) of each token, where a rewrite moved them.
    columns: tuple[tuple[tuple[int, int], ...], ...] = ()
    # The original files' lines, by name, for sources that did not come from files.
    originals: tuple[tuple[str, tuple[str, ...]], ...] = ()

    def origin(self, line: int) -> tuple[str, int]:
        """The original (file, 1-based line) of 1-based line ``line`` of the expanded text."""
        if 1 <= line <= len(self.line_map):
            return self.line_map[line - 1]
        return (self.name, line)

    def origin_column(self, line: int, column: int) -> int:
        """The original column of ``column`` on output line ``line``."""
        if not 1 <= line <= len(self.columns) or not self.columns[line - 1]:
            return column
        best = self.columns[line - 1][0]
        for anchor in self.columns[line - 1]:
            if anchor[0] <= column:
                best = anchor
        return best[1] + max(column - best[0], 0)

    @property
    def key(self) -> str:
        """A hash of the expanded text and stage (pipeline and SPIR-V cache key)."""
        return hashlib.sha256(f"{self.stage}\0{self.text}".encode()).hexdigest()


def _format_define(value: object) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    return str(value)


def expand_includes(path: Path, root: Path) -> tuple[list[str], list[tuple[str, int]], str]:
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
        except UnicodeDecodeError as exc:
            named = "" if where == display(file) else f" {display(file)!r}"
            raise ShaderError(f"{where}:{named} not a GLSL program (not UTF-8 text)") from exc
        except OSError as exc:
            raise ShaderError(f"{where}: cannot read {display(file)!r}: {exc.strerror or exc}") from exc
        done.add(file)
        shown = display(file)
        for number, line in enumerate(text.splitlines(), start=1):
            match = _INCLUDE.match(line)
            if match:
                target = (root / match.group(1)).resolve()
                if not target.is_file():
                    raise ShaderError(f"{shown}:{number}: unknown include {match.group(1)!r} (looked in {root})")
                expand(target, (*stack, file), f"{shown}:{number}")
                continue
            lines.append(line)
            origins.append((shown, number))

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
    lines, origins, name = expand_includes(path, root)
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


def _original_line(file: str, line: int, source: Source) -> str | None:
    """Line ``line`` of the original ``file`` (a path as shown in messages), if it can be read."""
    for name, lines in source.originals:
        if name == file:
            return lines[line - 1] if 1 <= line <= len(lines) else None
    for candidate in (Path(file), glsl_root() / file):
        try:
            lines = candidate.read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError, ShaderError):
            continue
        return lines[line - 1] if 1 <= line <= len(lines) else None
    return None


def _error(source: Source, line: int | None, column: int | None, message: str, compiler: str,
           token: str | None = None) -> ShaderError:
    if line is None:
        return ShaderError(f"{source.name}: {compiler} gave no location: {message}")
    file, file_line = source.origin(line)
    if column is not None:
        column = source.origin_column(line, column)
    code = _original_line(file, file_line, source)
    if code is None:  # a generated line: show it as the compiler saw it
        text_lines = source.text.splitlines()
        code = text_lines[line - 1] if 1 <= line <= len(text_lines) else None
        column = None if code is None else column
    if column is None and token and code:
        word = token[0].isalnum() or token[0] == "_"
        found = re.search(rf"\b{re.escape(token)}\b" if word else re.escape(token), code)
        column = found.start() + 1 if found else None
    message = _user_names(message)
    where = f"{file}:{file_line}" + (f":{column}" if column else "")
    shown = "" if code is None else f"\n    {code}" + ("" if column is None else "\n    " + " " * (column - 1) + "^")
    return ShaderError(f"{where}: {compiler}: {message}{shown}")


def _user_names(message: str) -> str:
    """A compiler's message with the course dialect's generated names put back as the user wrote them."""
    message = re.sub(r"\brelief_(?:tex|smp)_(\w+)", r"\1", message)
    for generated, original in (("relief_main", "main"), ("relief_FragColor", "gl_FragColor"),
                                ("relief_FragCoord", "gl_FragCoord"), ("relief_(dFdy\\w*)", r"\1")):
        message = re.sub(rf"\b{generated}\b", original, message)
    return message


def _byte_to_char(text: str, offset: int) -> int:
    """The character index of UTF-8 byte ``offset`` of ``text`` (naga's spans count bytes)."""
    return len(text.encode("utf-8")[:offset].decode("utf-8", errors="ignore"))


def naga_error(source: Source, message: str) -> ShaderError:
    """Map naga's byte spans (``Span { start: N, end: M }``) in ``message`` to file:line:col;
    a validation error (no span) is cut to its reasons and placed at the variable it names."""
    match = re.search(r"Span \{ start: (\d+), end: \d+ \}", message)
    if match and int(match.group(1)) > 0:
        offset = _byte_to_char(source.text, int(match.group(1)))
        before = source.text[:offset]
        line = before.count("\n") + 1
        column = offset - (before.rfind("\n") + 1) + 1
        kind = re.search(r"kind: (.*?), meta: Span", message)
        return _error(source, line, column, kind.group(1) if kind else message, "naga")
    # Validator errors carry a codespan box that always points at line 1: keep only their reasons.
    reasons = [r.strip().lstrip("= ").strip() for r in message.splitlines() if r.strip().startswith("=")]
    headline = next((r.strip() for r in message.splitlines() if "error" in r.lower() and "Caused" not in r
                     and "In wgpu" not in r and r.strip() not in ("Validation Error",)), "")
    summary = "; ".join(dict.fromkeys([headline.rstrip(":"), *reasons])).strip("; ") or message.strip()
    variable = next((m for kind in ("Local variable", "Global variable")
                     if (m := re.search(rf"{kind} \[\d+\] '(\w+)'", message))), None)
    if variable and (line := _declaration_line(source, variable.group(1))) is not None:
        return _error(source, line, None, summary, "naga", token=variable.group(1))
    if variable is None and shutil.which("glslangValidator"):
        # Naming no variable, naga leaves the line to guess (a function's first): glslang places such
        # errors (a type mismatch in an assignment), so its error comes first and naga's after it.
        code, output = _glslang(source)
        if code is None and re.search(r"ERROR: [^:\n]*:\d+:", output):
            return ShaderError(f"{glslang_error(source, output)}\n    (naga: {_user_names(summary)})")
    function = re.search(r"Function \[\d+\] '(\w+)'", message)
    if function and (line := _declaration_line(source, function.group(1))) is not None:
        return _error(source, line, None, summary, "naga", token=function.group(1))
    return _error(source, None, None, summary, "naga")


def _declaration_line(source: Source, name: str) -> int | None:
    """The output line declaring ``name`` (a type, then the name), else its first use."""
    lines = source.text.splitlines()
    for pattern in (rf"\b\w+\s+{re.escape(name)}\s*(=|;|\[|,|\()", rf"\b{re.escape(name)}\b"):
        for number, text in enumerate(lines, 1):
            if re.search(pattern, text) and source.origin(number)[0] != "<dialect>":
                return number
    return None


def glslang_error(source: Source, output: str) -> ShaderError:
    """Map the first ``ERROR: file:LINE: message`` of glslangValidator's output; the column is that
    of the token the message quotes."""
    match = re.search(r"ERROR: [^:\n]*:(\d+): (.*)", output)
    if match:
        message = match.group(2).strip()
        quoted = re.match(r"'([^']+)'", message)
        return _error(source, int(match.group(1)), None, message, "glslang", token=quoted.group(1) if quoted else None)
    return _error(source, None, None, output.strip(), "glslang")


def cache_dir() -> Path:
    """The root of relief-wgpu's on-disk caches (``RELIEF_WGPU_CACHE`` or ~/.cache/relief-wgpu)."""
    base = os.environ.get("RELIEF_WGPU_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "relief-wgpu"
    )
    return Path(base)


SPIRV_MAGIC = (0x07230203).to_bytes(4, "little")


def _spirv_path(source: Source) -> Path | None:
    """Where ``source``'s SPIR-V is cached (keyed by the source and glslang's version); None
    without glslangValidator."""
    from .gpu import glslang_version

    version = glslang_version()
    if version is None:
        return None
    return cache_dir() / "spirv" / f"{hashlib.sha256(f'{version}{chr(0)}{source.key}'.encode()).hexdigest()}.spv"


def discard_spirv(source: Source, why: str) -> None:
    """Delete ``source``'s cached SPIR-V (damaged: ``why``), with a one-line warning."""
    import sys

    path = _spirv_path(source)
    if path is not None and path.is_file():
        print(f"relief-wgpu: warning: damaged SPIR-V cache entry for {source.name} ({why}); rebuilding it",
              file=sys.stderr)
        with contextlib.suppress(OSError):   # a read-only cache: rebuilt in memory, every time
            path.unlink(missing_ok=True)


def _seal(path: Path, code: bytes) -> bytes:
    """A cache entry: the SPIR-V, then the SHA-256 of the entry's name and the code. A valid-looking
    file altered, or another entry's copied over it, fails the check; the magic number alone passed."""
    return code + hashlib.sha256(path.name.encode() + code).digest()


def _unsealed(path: Path, entry: bytes) -> bytes | None:
    """The SPIR-V of a cache entry written by _seal, or None if it is not one."""
    code, digest = entry[:-32], entry[-32:]
    valid = len(code) >= 20 and len(code) % 4 == 0 and code[:4] in (SPIRV_MAGIC, SPIRV_MAGIC[::-1])
    return code if valid and hashlib.sha256(path.name.encode() + code).digest() == digest else None


def _glslang(source: Source) -> tuple[bytes | None, str]:
    """(SPIR-V, or None where glslangValidator refused ``source``; its output)."""
    with tempfile.TemporaryDirectory(prefix="relief-glslang-") as tmp:
        src = Path(tmp) / f"shader.{source.stage}"
        out = Path(tmp) / "shader.spv"
        src.write_text(source.text, encoding="utf-8")
        proc = subprocess.run(
            ["glslangValidator", "-V", "--target-env", "vulkan1.0", "-S", source.stage, "-o", str(out), str(src)],
            capture_output=True,
            text=True,
        )
        ok = proc.returncode == 0 and out.is_file()
        return (out.read_bytes() if ok else None), proc.stdout + proc.stderr


def spirv(source: Source) -> bytes:
    """SPIR-V for ``source`` from glslangValidator, cached on disk."""
    cached = _spirv_path(source)
    if cached is None:
        raise ShaderError(
            "glslangValidator not found: install it (`sudo apt-get install glslang-tools`) or use --compiler naga"
        )
    if cached.is_file():
        entry = cached.read_bytes()
        code = _unsealed(cached, entry)
        if code is not None:
            return code
        if _unsealed(cached, _seal(cached, entry)) is None:   # not even SPIR-V: say so
            discard_spirv(source, "not SPIR-V")
        # else SPIR-V without this entry's checksum: an older version's entry (or one altered or
        # copied here), rebuilt without a warning each upgrade would print for every shader
    code, output = _glslang(source)
    if code is None:
        raise glslang_error(source, output)
    tmp_path = cached.with_suffix(f".{os.getpid()}.tmp")
    try:
        cached.parent.mkdir(parents=True, exist_ok=True)
        tmp_path.write_bytes(_seal(cached, code))
        os.replace(tmp_path, cached)
    except BaseException as exc:   # Ctrl-C and SIGTERM too: no temporary file stays in the cache
        with contextlib.suppress(OSError):
            tmp_path.unlink(missing_ok=True)
        if not isinstance(exc, OSError):   # a read-only cache only costs speed
            raise
    return code


@contextlib.contextmanager
def _held_log_records() -> Iterator[list[logging.LogRecord]]:
    """wgpu's log records while inside, passed on at the end unless the list was cleared (naga
    logs "Returning None where Some([3]) is expected" before the error that says it better)."""
    logger = logging.getLogger("wgpu")
    held: list[logging.LogRecord] = []

    def hold(record: logging.LogRecord) -> bool:
        held.append(record)
        return False

    logger.addFilter(hold)
    try:
        yield held
    finally:
        logger.removeFilter(hold)
        for record in held:
            logger.handle(record)


def create_module(device: object, source: Source, compiler: str) -> object:
    """Compile ``source`` with ``compiler`` ('naga' or 'glslang') into a GPUShaderModule."""
    check_compiler(compiler)
    if compiler == "naga":
        with _held_log_records() as held:
            try:
                # wgpu-py picks the GLSL stage from the label: it must contain only the stage word.
                module = device.create_shader_module(label=source.stage, code=source.text)
            except Exception as exc:
                held.clear()   # what naga logged on the way is in its error, which says it with a line
                raise naga_error(source, str(exc)) from exc
        return module
    cached = _spirv_path(source)
    from_cache = cached is not None and cached.is_file()
    code = spirv(source)   # glslang's own errors are raised here, as they are
    try:
        return device.create_shader_module(label=source.name, code=code)
    except Exception as exc:
        refusal = exc
    if from_cache:   # a cached file may be damaged: built afresh once, and called damaged only if that helps
        with contextlib.suppress(OSError):
            cached.unlink(missing_ok=True)
        code = spirv(source)
        try:
            module = device.create_shader_module(label=source.name, code=code)
        except Exception as exc:
            refusal = exc
        else:
            import sys

            print(f"relief-wgpu: warning: damaged SPIR-V cache entry for {source.name} (refused by naga); "
                  "rebuilt it", file=sys.stderr)
            return module
    raise ShaderError(f"naga rejected glslang's SPIR-V: {naga_error(source, str(refusal))}") from refusal


def load_wgsl(name: str) -> Source:
    """``wgsl/<name>`` with its ``#include "common/x.wgsl"`` lines expanded (WGSL has no
    preprocessor of its own; this is the project's, as for GLSL)."""
    path = wgsl_root() / name
    if not path.is_file():
        raise ShaderError(f"WGSL kernel {path} not found; reinstall relief-wgpu")
    lines, origins, display = expand_includes(path, wgsl_root())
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
