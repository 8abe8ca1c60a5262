"""One progress line for every long command (batch, accuracy, bench, compare): on a terminal only.

On a terminal the line is rewritten in place (count, rate, time left, what is being done); into
a file or a pipe nothing is written, so logs hold no carriage-return noise.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """A one-line progress bar on stderr: count, rate, ETA. ``enabled=None``: when stderr is a terminal."""

    def __init__(self, total: int, unit: str = "items", enabled: bool | None = None,
                 stream: TextIO | None = None) -> None:
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.total, self.unit, self.done, self.start = total, unit, 0, time.perf_counter()

    def step(self, label: str = "") -> None:
        """Count one item (``label``: what it was)."""
        self.done += 1
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else 0.0
        width = 24
        filled = int(width * self.done / max(self.total, 1))
        self.stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
                          f"{rate:5.1f} {self.unit}/s ETA {eta:5.1f} s  {label[:40]:<40}")
        if self.done >= self.total:
            self.stream.write("\r" + " " * (width + 80) + "\r")   # clear the line for what follows
        self.stream.flush()


class Building:
    """A context for one long preparation step (maps of a large material): when it is still running
    after ``after`` seconds, one line on stderr says what is being built, and on a terminal the
    line is finished with the time it took. Short builds print nothing."""

    def __init__(self, what: str, after: float = 1.0, stream: TextIO | None = None) -> None:
        self.what, self.after = what, after
        self.stream = stream or sys.stderr
        self.shown = False

    def __enter__(self) -> Building:
        import threading

        self.start = time.perf_counter()
        self.timer = threading.Timer(self.after, self._show)
        self.timer.daemon = True
        self.timer.start()
        return self

    def _show(self) -> None:
        self.shown = True
        self.stream.write(f"building {self.what} ...")
        self.stream.write("" if self.stream.isatty() else "\n")
        self.stream.flush()

    def __exit__(self, *exc: object) -> None:
        self.timer.cancel()
        if self.shown and self.stream.isatty():
            self.stream.write(f" {time.perf_counter() - self.start:.1f} s\n")
            self.stream.flush()
