"""A faster cffi type parse, for the cold start of every process.

wgpu-py allocates every descriptor with ``ffi.new("WGPUXxx *")``; cffi parses each such type
string once per process, and each parse hands pycparser a ``typedef int NAME;`` line for every
typedef in wgpu.h (about 600), about 15 ms a type. A first frame needs about 80 types: 1.2 of
the 1.7 s of a cold ``relief-wgpu render`` on lavapipe went there (measured). pycparser needs the
typedef lines only for the names the string uses, so here a short type string is parsed with
just those: the same AST, a fraction of the text.

Applied only to the cffi versions whose parser has the internals this relies on (``Parser._parse``
reading ``Parser._declarations``); anything else leaves cffi as it is.
"""

from __future__ import annotations

import re

_WORD = re.compile(r"[A-Za-z_]\w*")
SHORT = 512   # type strings are short; whole cdef sources are left alone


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
        if len(csource) > SHORT or not isinstance(declarations, dict):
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
