"""A faster cffi parse, for the cold start of every process.

wgpu-py declares wgpu.h with ``ffi.cdef`` (108 kB) and allocates every descriptor with
``ffi.new("WGPUXxx *")``; cffi parses the header, then each such type string, once per process.
Three things here cut that, measured on a cold ``relief-wgpu render``:

- A short type string is parsed with only the typedef lines it uses. cffi hands pycparser a
  ``typedef int NAME;`` line for every typedef of the header (about 600) with each string,
  about 15 ms a type; a first frame needs about 80.
- The header's parse is kept on disk (``cffi/<key>.pickle`` in relief-wgpu's cache folder): not
  pycparser's syntax tree but what cffi makes of it, the parser's declarations, read back in 4 ms
  where the parse and its processing took 100. The state does not change while the header, the
  parse's options and the cffi, pycparser and Python versions do not, which the key holds.
- The type strings parsed against that header are kept in the same file, as cffi's models of
  them, so that a later process parses none (50 ms of about 80 strings). A type has to be kept in
  one pickle with the declarations it refers to (cffi tells structs apart by identity), and as
  parsed, before the backend marked its structs complete; so the file is rewritten at exit from
  the parse-time copy, with the strings this process was the first to parse added.

Only an entry this user owns and no one else can write is read (a pickle runs code as it loads);
one that cannot be read is parsed again and replaced. Applied only to the cffi versions whose
parser has the internals this relies on; anything else leaves cffi as it is.
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import os
import pickle
import re
import sys
import tempfile
import time
import warnings
import weakref
from pathlib import Path

_WORD = re.compile(r"[A-Za-z_]\w*")
SHORT = 512   # type strings are short; whole cdef sources are left alone
CACHED = 16_384   # sources this long are headers worth keeping parsed on disk
_STATE_FORMAT = "parser state and types 2"   # in the key: a change of what the file holds is a new file
_NOT_KEPT = "_structnode2type"   # a weak map from pycparser's nodes, empty once the parse is done
_WARNINGS = "_relief_warnings"   # in the kept state: what the parse warned of (a global variable in cdef)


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
    needed = ("_parse", "parse", "parse_type_and_quals")
    if cffi.__version__.split(".")[0] not in ("1", "2") or not all(hasattr(parser, n) for n in needed):
        return False
    original = parser._parse
    original_source = parser.parse
    original_type = parser.parse_type_and_quals

    def parse(self, csource):
        declarations = getattr(self, "_declarations", None)
        if len(csource) > SHORT or not isinstance(declarations, dict):
            return original(self, csource)
        # _parse reads only the typedef names among the declarations' keys
        keys = (f"typedef {word}" for word in set(_WORD.findall(csource)))
        self._declarations = {k: declarations[k] for k in keys if k in declarations}
        try:
            return original(self, csource)
        finally:
            self._declarations = declarations

    def parse_source(self, csource, override=False, packed=False, pack=None, dllexport=False):
        options = (override, packed, pack, dllexport)
        fresh = not getattr(self, "_declarations", True) and not getattr(self, "_int_constants", True)
        self._relief_types = None   # a second cdef: the state is no longer one cached parse
        if not fresh or len(csource) < CACHED:
            return original_source(self, csource, *options)
        self._relief_types = _KeptTypes.load_or_parse(self, csource, options, original_source, original_type)
        return None

    def parse_type(self, cdecl):
        kept = getattr(self, "_relief_types", None)
        if kept is None:
            return original_type(self, cdecl)
        if cdecl not in kept.types:
            kept.add(cdecl, original_type(self, cdecl))
        return kept.types[cdecl]

    parse._relief_fast = True
    parse.original = original
    parser._parse = parse
    parser.parse = parse_source
    parser.parse_type_and_quals = parse_type
    return True


class _KeptTypes:
    """One header's parse on disk: the parser's state and the type strings parsed against it."""

    def __init__(self, path: Path, kept: bytes, types: dict, parse_type) -> None:
        self.path = path
        self.kept = kept   # the pickle of (state, types) as parsed: what the file is rewritten from
        self.types = types   # cdecl -> (type, quals), sharing the live parser's objects
        self.new: list[str] = []
        self._parse_type = parse_type

    @classmethod
    def load_or_parse(cls, parser, csource: str, options: tuple, parse_source, parse_type) -> _KeptTypes | None:
        """Put the kept parse of ``csource`` into ``parser``, or parse it and keep it."""
        path = parsed_path(csource, options)
        kept = _read(path)
        if kept is not None:
            try:
                state, types = pickle.loads(kept)
                if isinstance(state, dict) and isinstance(types, dict):
                    _restore(parser, state)
                    for message, category in state.get(_WARNINGS, ()):   # what the parse said, said again
                        warnings.warn(message, category, stacklevel=4)
                    return cls(path, kept, types, parse_type)
            except Exception:  # damaged (cut short by a killed process): parsed and replaced below
                pass
        with warnings.catch_warnings(record=True) as said:
            warnings.simplefilter("always")
            parse_source(parser, csource, *options)
        for warning in said:   # as the parse would have said them, kept to say again on every load
            warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)
        try:
            state = {**_state(parser), _WARNINGS: [(str(w.message), w.category) for w in said]}
            kept = pickle.dumps((state, {}), protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:  # a cffi whose models do not pickle: parsed each time
            return None
        _write(path, kept)
        return cls(path, kept, {}, parse_type)

    def add(self, cdecl: str, result: tuple) -> None:
        """A type this process parsed first: kept for the next, from the file's rewrite at exit."""
        if not self.new:
            atexit.register(self.save)
        self.types[cdecl] = result
        self.new.append(cdecl)

    def save(self) -> None:
        """Rewrite the file with this process's new types, each parsed again against a fresh copy
        of the kept state (the live one's structs are marked complete by the backend by now). A
        string that declares something as it is parsed (``struct Undeclared *``) is left out: it
        would change the header's state; so is one with an anonymous struct, which takes the next
        of the parser's numbers (``struct $214``) each time it is parsed."""
        from cffi import cparser

        try:
            scratch = cparser.Parser()
            state, _ = pickle.loads(self.kept)
            _restore(scratch, state)
            keep = []
            for cdecl in self.new:   # a first pass on a scratch copy: which strings change nothing
                before = len(state["_declarations"]), scratch._anonymous_counter
                self._parse_type(scratch, cdecl)
                if (len(state["_declarations"]), scratch._anonymous_counter) == before:
                    keep.append(cdecl)
            state, types = pickle.loads(self.kept)   # then those alone, on a fresh one
            _restore(scratch, state)
            declared = len(state["_declarations"]), scratch._anonymous_counter
            types.update({cdecl: self._parse_type(scratch, cdecl) for cdecl in keep})
            if (len(state["_declarations"]), scratch._anonymous_counter) == declared:   # else one leant on another
                _write(self.path, pickle.dumps((state, types), protocol=pickle.HIGHEST_PROTOCOL))
        except Exception:  # a type that no longer parses, a read-only cache: nothing kept
            pass


def _state(parser) -> dict:
    return {k: v for k, v in vars(parser).items() if k != _NOT_KEPT and not k.startswith("_relief")}


def _restore(parser, state: dict) -> None:
    vars(parser).update({k: v for k, v in state.items() if k != _WARNINGS})
    setattr(parser, _NOT_KEPT, weakref.WeakKeyDictionary())


def parsed_path(csource: str, options: tuple = (False, False, None, False)) -> Path:
    """Where the parse of ``csource`` (by a fresh parser, with cdef's ``options``: override,
    packed, pack, dllexport) is kept, by the versions of everything that shapes it."""
    import cffi
    import pycparser

    from .shaders import cache_dir

    digest = hashlib.sha256()
    for part in (_STATE_FORMAT, cffi.__version__, pycparser.__version__, sys.version, repr(options), csource):
        digest.update(part.encode() + b"\0")
    return cache_dir() / "cffi" / f"{digest.hexdigest()}.pickle"


def _read(path: Path) -> bytes | None:
    """The file's bytes when this user wrote it and no one else may have changed it."""
    try:
        with open(path, "rb") as f:
            status = os.fstat(f.fileno())
            if status.st_uid == _uid() and not status.st_mode & 0o022:
                return f.read()
    except OSError:
        pass
    return None


def _uid() -> int:
    getuid = getattr(os, "getuid", None)   # not on Windows, whose files report st_uid 0
    return getuid() if getuid else 0


def _write(path: Path, data: bytes) -> None:
    """Write ``data`` at ``path`` atomically; a cache that cannot be written is no error."""
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        for left in path.parent.glob(f".{path.name}.*.tmp"):   # a killed process's: a write takes milliseconds
            with contextlib.suppress(OSError):
                if time.time() - left.stat().st_mtime > 3600:
                    left.unlink()
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
        tmp = None
    except OSError:
        pass
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.remove(tmp)
