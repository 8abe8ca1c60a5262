"""``relief-wgpu glsl --view`` under Xvfb: the window reloads the program when its file is saved,
keeps the last good program on an error and shows the error in the window and on stderr."""

from __future__ import annotations

import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from relief_wgpu.program_viewer import BANNER

PROGRAM = """#version 330
out vec4 colour;
void main() {
    colour = vec4(COLOUR, 1.0);
}
"""


def save(path: Path, text: str) -> None:
    """Write ``text`` and move the mtime on, as an editor's save does (even within one clock tick)."""
    before = path.stat().st_mtime_ns if path.exists() else 0
    path.write_text(text, encoding="utf-8")
    os.utime(path, ns=(max(before + 10_000_000, time.time_ns()),) * 2)


def lines_of(stream) -> queue.Queue:
    out: queue.Queue = queue.Queue()
    threading.Thread(target=lambda: [out.put(line) for line in stream], daemon=True).start()
    return out


def wait_for(lines: queue.Queue, text: str, seen: list[str], timeout: float = 60.0) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            line = lines.get(timeout=0.2)
        except queue.Empty:
            continue
        seen.append(line)
        if text in line:
            return line
    raise AssertionError(f"no {text!r} in:\n{''.join(seen)}")


def test_view_reloads_a_saved_program_and_shows_errors(display, tmp_path):
    frag = tmp_path / "live.frag"
    save(frag, PROGRAM.replace("COLOUR", "vec3(1.0, 0.0, 0.0)"))
    shot = tmp_path / "shot.png"
    env = {**os.environ, "DISPLAY": display}
    proc = subprocess.Popen([sys.executable, "-m", "relief_wgpu", "glsl", str(frag), "--view", "--size", "128",
                             "--poll", "0.05", "--screenshot", str(shot)], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    out, err, seen = lines_of(proc.stdout), lines_of(proc.stderr), []
    try:
        wait_for(out, "watching", seen)
        time.sleep(0.3)
        save(frag, PROGRAM.replace("COLOUR", "vec3(0.0, 0.0, 1.0)"))
        wait_for(out, "reloaded", seen)
        broken = PROGRAM.replace("COLOUR", "vec3(0.0, 0.0, 1.0)").replace("colour = ", "colour = undefinedThing + ")
        save(frag, broken)
        message = wait_for(err, "live.frag:4:", seen)
        assert "undefinedThing" in message
        time.sleep(0.5)   # a few frames with the banner
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)
    assert proc.returncode == 130                  # Ctrl-C, as every command reports it
    image = iio.imread(shot)
    # the last good program (blue) still draws under the error banner
    assert (image[-10:, :, :3] == [0, 0, 255]).all()
    band = image[:6, :, :3].astype(int)
    expected_band = np.round(np.array([0, 0, 255]) * (1 - BANNER[3] / 255) + np.array(BANNER[:3]) * BANNER[3] / 255)
    assert (np.abs(band - expected_band).max(-1) <= 1).mean() > 0.5


def test_view_reloads_when_a_missing_include_is_created(display, tmp_path):
    """The files watched were those of the last program that loaded: an include created after
    the error never counted, and the banner stayed until the program itself was saved again."""
    frag = tmp_path / "live.frag"
    save(frag, PROGRAM.replace("COLOUR", "vec3(1.0, 0.0, 0.0)"))
    env = {**os.environ, "DISPLAY": display}
    proc = subprocess.Popen([sys.executable, "-m", "relief_wgpu", "glsl", str(frag), "--view", "--size", "64",
                             "--poll", "0.05"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out, err, seen = lines_of(proc.stdout), lines_of(proc.stderr), []
    try:
        wait_for(out, "watching", seen)
        save(frag, '#version 330\n#include "colour.glsl"\nout vec4 c;\nvoid main() { c = vec4(COLOUR, 1.0); }\n')
        wait_for(err, "unknown include", seen)
        time.sleep(0.3)
        save(tmp_path / "colour.glsl", "#define COLOUR vec3(0.0, 1.0, 0.0)\n")
        wait_for(out, "reloaded", seen)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)


def test_an_error_only_a_draw_finds_fails_view_at_once(display, tmp_path):
    """A texture file that is not there (or a well-known uniform of the wrong type) is found by the
    first draw: under --view it was a traceback every frame over a black window, never ending."""
    frag = tmp_path / "tex.frag"
    frag.write_text("#version 330\nuniform sampler2D tex;\nout vec4 c;\nvoid main() { c = texture(tex, vec2(0.5)); }\n")
    run = subprocess.run([sys.executable, "-m", "relief_wgpu", "glsl", str(frag), "--texture", "tex=nope.png",
                          "--view", "--size", "32", "--frames", "3"], env={**os.environ, "DISPLAY": display},
                         capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert run.returncode == 2 and "nope.png' does not exist" in run.stderr and "Traceback" not in run.stderr
