"""relief-wgpu: the GPU relief-mapping techniques of Szirmay-Kalos & Umenhoffer's survey, on wgpu.

Typical use::

    from relief_wgpu import Renderer, Scene
    renderer = Renderer()                     # keeps the device and pipelines
    result = renderer.render(Scene(technique="texture"), aux=("uv", "depth"))
    result.color                              # (H, W, 4) uint8, sRGB
"""

import contextlib
import sys

# The public names are imported on first use (PEP 562), so that the command line's entry point
# can catch a Ctrl-C that lands while any of its modules load (numpy and wgpu take most);
# `from relief_wgpu import Renderer` reads the same as before.
_LAZY = {
    "Camera": "camera",
    "Light": "material",
    "ReliefError": "errors",
    "Renderer": "renderer",
    "RenderResult": "renderer",
    "Scene": "renderer",
    "render": "renderer",
    "REGISTRY": "techniques",
    "get_technique": "techniques",
    "run_program": "program",
}

__all__ = [
    "REGISTRY",
    "Camera",
    "Light",
    "ReliefError",
    "RenderResult",
    "Renderer",
    "Scene",
    "get_technique",
    "render",
    "run_program",
]
__version__ = "0.1.0"


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'relief_wgpu' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


def run_cli() -> int:
    """The ``relief-wgpu`` command (cli.main), with a Ctrl-C while its modules load reported as
    one during the command is: a line and status 130, not a traceback. Once the command is done
    the process exits at once (:func:`exit_now`)."""
    try:
        from .cli import main
    except KeyboardInterrupt:
        print("relief-wgpu: interrupted", file=sys.stderr)
        return 130
    return exit_now(main())


def exit_now(status: int) -> int:
    """End the process with ``status`` the way the interpreter does, less its finalisation.

    After the atexit handlers (Ray's shutdown, logging's flush, weakref finalisers) the interpreter
    tears down every module and object; for a command that used the GPU that is wgpu releasing
    each object and lavapipe its device, JIT and threads: 0.11-0.13 s of a 1 s cold render,
    measured. Every output file is written and closed by then, so nothing of it is needed.
    Returns ``status`` (without exiting) where the interpreter has more to do after the command:
    wait for a thread that is not a daemon, or report to a profiler, tracer or debugger that runs
    the command (``python -m cProfile -m relief_wgpu``), or prompt (``python -i``).
    """
    import atexit
    import os
    import threading

    if any(t.is_alive() and not t.daemon for t in threading.enumerate() if t is not threading.main_thread()) or (
            sys.getprofile() is not None or sys.gettrace() is not None or sys.flags.interactive):
        return status
    atexit._run_exitfuncs()   # the interpreter's own step before the finalisation skipped here
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:   # None: the descriptor was closed (`>&-`)
                stream.flush()
        except BrokenPipeError:   # the reader went away: as main() answers it mid-command
            status = 141
        except OSError as exc:   # a full disk: the interpreter's own exit status for a failed flush
            with contextlib.suppress(OSError, AttributeError):
                print(f"relief-wgpu: error: could not write the output ({exc.strerror})", file=sys.stderr)
            status = 120
    os._exit(status)
