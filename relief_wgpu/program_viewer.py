"""``relief-wgpu glsl --view``: the user's program in a window, reloaded when a file is saved.

The program's files (and the files they ``#include``) are polled by modification time; a
change is translated and compiled at once. On an error the window keeps drawing the last good
program under a banner with the message (file:line: ...), which also goes to stderr; the next
good save clears it. Drags orbit the camera as in ``relief-wgpu view``.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from . import images
from .camera import Camera
from .errors import ReliefError
from .font import draw_text
from .glsl_command import ProgramArgs
from .glsl_dialect import Translation, translate
from .gpu import get_gpu, read_texture
from .program import ProgramOptions, runner_for
from .viewer import Blitter, ImageUpload, Orbit, Signals, open_window

BANNER = (150, 20, 30, 235)


def program_files(translation: Translation) -> set[Path]:
    """Every file the program was read from (its stages and their includes)."""
    files = set()
    for source in (translation.vertex, translation.fragment):
        files.update(Path(file) for file, _ in source.line_map if not file.startswith("<"))
    return files


def mtimes(files: set[Path]) -> dict[Path, float]:
    """Modification time of each file (0 for one that is gone, e.g. while an editor saves)."""
    out = {}
    for path in files:
        try:
            out[path] = path.stat().st_mtime_ns
        except OSError:
            out[path] = 0
    return out


def banner(image: np.ndarray, message: str) -> np.ndarray:
    """``image`` with ``message`` in a red band at the top (at most a third of it), wrapped to its width."""
    out = image.copy()
    columns = max((image.shape[1] - 8) // 6, 8)
    rows = []
    for line in message.splitlines()[:6]:
        rows += [line[k:k + columns] for k in range(0, max(len(line), 1), columns)]
    rows = rows[:max(image.shape[0] // 30, 1)]
    height = min(8 + 10 * len(rows), image.shape[0])
    alpha = BANNER[3] / 255.0
    out[:height, :, :3] = (out[:height, :, :3] * (1 - alpha) + np.array(BANNER[:3]) * alpha).astype(np.uint8)
    for k, row in enumerate(rows):
        if 4 + 10 * k + 7 <= height:
            draw_text(out, row, 4, 4 + 10 * k, (255, 255, 255, 255))
    return out


class ProgramViewer:
    """The window's state: the last good program, the error of the last try, the camera."""

    def __init__(self, given: ProgramArgs, camera: Camera, options: ProgramOptions, adapter: str | None,
                 canvas: object, poll: float) -> None:
        self.given = given
        self.camera = camera
        self.options = options
        self.gpu = get_gpu(adapter)
        self.runner = runner_for(self.gpu)
        self.canvas = canvas
        self.poll = poll
        self.orbit = Orbit.from_camera(camera)
        self.drag: tuple[float, float] | None = None
        self.started = time.perf_counter()
        self.frames = 0
        self.error: str | None = None
        self.translation = self._load()
        # One frame now: what only a draw checks (uniform types, texture files) fails the command
        # at once, as with -o, not each frame under the window's draw loop.
        self._render(self.translation)
        self.watched = mtimes(program_files(self.translation))
        self.last_poll = time.perf_counter()
        device = self.gpu.device
        self.context = canvas.get_wgpu_context()
        self.format = self.context.get_preferred_format(self.gpu.adapter)
        self.context.configure(device=device, format=self.format)
        self.blitter = Blitter(device, self.format)
        self.upload = ImageUpload(device)
        self.last_frame: object | None = None

    def _load(self) -> Translation:
        translation = translate(self.given.vertex, self.given.fragment, self.given.subroutines)
        self.runner.modules(translation, self.options.compiler)  # compile now, so errors show at once
        return translation

    def check_files(self) -> None:
        """Reload the program if one of its files changed since the last look."""
        now = mtimes(set(self.watched))
        if now == self.watched:
            return
        self.watched = now
        try:
            translation = self._load()
            # one frame with the new program, so an error in its inputs shows now, not later
            self._render(translation)
        except ReliefError as exc:
            self.error = str(exc)
            print(f"relief-wgpu glsl: {exc}", file=sys.stderr, flush=True)
            # Its folders too, until it loads: an include it misses may be created there.
            self.watched = mtimes(set(self.watched) | {path.parent for path in self.watched})
            return
        self.translation = translation
        self.watched = mtimes(program_files(translation))
        self.error = None
        print(f"reloaded {', '.join(sorted(str(p) for p in self.watched))}", flush=True)

    def frame_camera(self, width: int, height: int) -> Camera:
        """The orbit camera at the window's size."""
        return replace(self.camera, eye=self.orbit.eye(), target=tuple(self.orbit.target), width=width, height=height)

    def _render(self, translation: Translation) -> object:
        width, height = self.canvas.get_physical_size()
        camera = self.frame_camera(max(width, 1), max(height, 1))
        return self.runner.draw(translation, camera, self.options, self.given.uniforms, self.given.textures,
                                light=self.given.light, time=self.given.time + time.perf_counter() - self.started,
                                frame=self.frames)

    def draw(self) -> None:
        """Poll the files when due, render the program, show it (with the error banner, if any).
        The frame goes from the program's target to the window on the GPU; only a frame with the
        error banner comes through the CPU, where the banner is drawn."""
        if time.perf_counter() - self.last_poll >= self.poll:
            self.last_poll = time.perf_counter()
            self.check_files()
        self.last_frame = self._render(self.translation)
        view = self.upload(self.image()) if self.error else self.upload.copy(self.last_frame)
        self.gpu.device.queue.submit([self.blitter.encode(view, self.context.get_current_texture().create_view(),
                                                          self.options.compiler)])
        self.frames += 1

    def image(self) -> np.ndarray:
        """The last frame as the window shows it, (H, W, 4) uint8, read back: with the error banner
        when there is an error (what --screenshot saves)."""
        image = read_texture(self.gpu.device, self.last_frame, 4, np.uint8)
        return banner(image, self.error) if self.error else image

    def on_event(self, event: dict) -> None:
        """Drags orbit, the wheel zooms, Escape and q close the window."""
        kind = event["event_type"]
        if kind == "key_down" and event.get("key") in ("Escape", "q"):
            self.canvas.close()
        elif kind == "pointer_down":
            self.drag = (event["x"], event["y"])
        elif kind == "pointer_up":
            self.drag = None
        elif kind == "pointer_move" and self.drag:
            dx, dy = event["x"] - self.drag[0], event["y"] - self.drag[1]
            self.drag = (event["x"], event["y"])
            self.orbit.yaw -= dx * 0.01
            self.orbit.pitch = min(max(self.orbit.pitch + dy * 0.01, -1.5), 1.5)
        elif kind == "wheel":
            self.orbit.distance = min(max(self.orbit.distance * (1.1 if event.get("dy", 0) > 0 else 0.9), 0.05), 50)


def run_viewer(given: ProgramArgs, camera: Camera, options: ProgramOptions, adapter: str | None,
               frames: int | None, screenshot: str | None, poll: float) -> int:
    """Open the window and draw until it is closed (or for ``frames`` frames); returns the exit status."""
    if screenshot:
        images.check_png_output(screenshot, "--screenshot")
    if frames is not None and frames < 1:
        raise ReliefError(f"--frames must be at least 1 (got {frames})")
    if not (math.isfinite(poll) and poll > 0):
        raise ReliefError(f"--poll must be a positive number of seconds (got {poll})")
    # Redrawn all the time (the program may animate with its time uniform), but at a display's
    # rate: uncapped, a light program ran at ~470 fps on lavapipe and kept both cores busy.
    canvas, loop = open_window(camera.width, camera.height, continuous=True,
                               max_fps=1000 if frames is not None else 60)
    viewer = ProgramViewer(given, camera, options, adapter, canvas, poll)
    canvas.add_event_handler(viewer.on_event, "key_down", "pointer_down", "pointer_up", "pointer_move", "wheel")
    signals = Signals(canvas, loop)

    def draw() -> None:
        if not signals.installed:
            signals.install()
            print(f"watching {', '.join(sorted(str(p) for p in viewer.watched))}", flush=True)
        viewer.draw()
        if frames is not None and viewer.frames >= frames:
            canvas.close()

    canvas.request_draw(draw)
    loop.run()
    status = signals.status or 0
    if status:
        print(f"relief-wgpu glsl: {'interrupted' if status == 130 else 'terminated'}", file=sys.stderr)
    if screenshot and viewer.last_frame is not None:
        images.save_png(screenshot, viewer.image())
        print(f"screenshot: {screenshot}", flush=True)
    print(f"relief-wgpu glsl: {viewer.frames} frames", flush=True)
    return status
