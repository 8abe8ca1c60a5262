"""A faster cffi parse, for the cold start of every process.

wgpu-py allocates every descriptor with ``ffi.new("WGPUXxx *")``; cffi parses each such type
string once per process, and each parse hands pycparser a ``typedef int NAME;`` line for every
typedef in wgpu.h (about 600), about 15 ms a type. A first frame needs about 80 types: 1.2 of
the 1.7 s of a cold ``relief-wgpu render`` on lavapipe went there (measured). pycparser needs the
typedef lines only for the names the string uses, so here a short type string is parsed with
just those: the same AST, a fraction of the text.

The header itself (``ffi.cdef`` of wgpu.h, 108 kB) is parsed once per process too, 0.3 s of
pycparser. Its AST does not change while the header, the typedefs already declared and the
cffi and pycparser versions do not, so it is kept in relief-wgpu's cache folder
(``cffi/<key>.pickle``, written atomically) and read back in a fifth of that time. Only an
entry this user owns and no one else can write is read (a pickle runs code as it loads); one
that cannot be read is parsed again and replaced.

Applied only to the cffi versions whose parser has the internals this relies on (``Parser._parse``
reading ``Parser._declarations``); anything else leaves cffi as it is.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import pickle
import re
import sys
import tempfile
from pathlib import Path

_WORD = re.compile(r"[A-Za-z_]\w*")
SHORT = 512   # type strings are short; whole cdef sources are left alone
CACHED = 16_384   # sources this long are headers worth keeping parsed on disk


def install() -> bool:
    """Wrap cffi's parser (once); returns whether it is in place."""
    try:
        import cffi
        from cffi import cparser
    except ImportError:  # pragma: no cover - wgpu depends on cffi
        return False
    parser = cparser.Parser
    if getattr(parser._parse, "_relief_fast", False):
        return True
    if cffi.__version__.split(".")[0] not in ("1", "2") or not hasattr(parser, "_parse"):
        return False
    original = parser._parse

    def parse(self, csource):
        declarations = getattr(self, "_declarations", None)
        if not isinstance(declarations, dict):
            return original(self, csource)
        if len(csource) >= CACHED:
            return _parse_through_cache(self, csource, original)
        if len(csource) > SHORT:
            return original(self, csource)
        # _parse reads only the typedef names among the declarations' keys
        keys = (f"typedef {word}" for word in set(_WORD.findall(csource)))
        self._declarations = {k: declarations[k] for k in keys if k in declarations}
        try:
            return original(self, csource)
        finally:
            self._declarations = declarations

    parse._relief_fast = True
    parse.original = original
    parser._parse = parse
    return True


def parsed_path(csource: str, typedefs: list[str]) -> Path:
    """Where the parse of ``csource`` is kept, given the typedef names declared before it (they
    change how pycparser reads it) and the versions of everything that shapes the AST."""
    import cffi
    import pycparser

    from .shaders import cache_dir

    digest = hashlib.sha256()
    for part in (cffi.__version__, pycparser.__version__, sys.version, *sorted(typedefs), csource):
        digest.update(part.encode() + b"\0")
    return cache_dir() / "cffi" / f"{digest.hexdigest()}.pickle"


def _parse_through_cache(parser, csource: str, original):
    typedefs = [name for name in parser._declarations if name.startswith("typedef ")]
    path = parsed_path(csource, typedefs)
    try:
        with open(path, "rb") as f:
            # A pickle runs code as it loads: only one this user wrote (the cache may be a
            # shared folder's, RELIEF_WGPU_CACHE), which no one else may have changed.
            status = os.fstat(f.fileno())
            if status.st_uid == _uid() and not status.st_mode & 0o022:
                result = pickle.load(f)
                if isinstance(result, tuple) and len(result) == 3 and isinstance(result[2], str):
                    return result
    except Exception:  # missing, or damaged (cut short by a killed process): parsed and replaced below
        pass
    result = original(parser, csource)
    _keep(path, result)
    return result


def _uid() -> int:
    getuid = getattr(os, "getuid", None)   # not on Windows, whose files report st_uid 0
    return getuid() if getuid else 0


def _keep(path: Path, result: object) -> None:
    """Write ``result`` at ``path`` atomically; a cache that cannot be written is no error."""
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as f:
            pickle.dump(result, f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
        tmp = None
    except Exception:  # unpicklable nodes or a read-only cache: parsed each time
        pass
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.remove(tmp)
