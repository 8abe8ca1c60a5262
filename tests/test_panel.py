"""The viewer's parameter panel (the [gui] extra) in a real window under Xvfb, driven through
imgui's own input: a click on a checkbox, a click on a slider, a drag over the panel. The window
lives in a child process, as every other window test's does."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import imageio.v3 as iio
import pytest

from relief_wgpu.panel import available

# panel.available() imports imgui-bundle and puts back the PYGLFW_LIBRARY its import changes, which
# every later window process of the session would otherwise inherit.
if not available():
    pytest.skip("the [gui] extra is not installed or cannot load (make test installs it)", allow_module_level=True)

DRIVER = r"""
import json
from relief_wgpu.camera import Camera
from relief_wgpu.panel import Panel
from relief_wgpu.renderer import Renderer, Scene
from relief_wgpu.viewer import Viewer, open_window

canvas, _ = open_window(480, 320, continuous=False)
viewer = Viewer(Scene(technique="relief", camera=Camera(width=480, height=320)), Renderer(), canvas)
viewer.panel = Panel(viewer)
panel_frames = [0]   # ImGui frames the panel drew before the events, then for each: ImGui takes input only in one
draw_panel = viewer.panel._draw
def counted(*args):
    panel_frames[-1] += 1
    return draw_panel(*args)
viewer.panel._draw = counted
canvas.add_event_handler(viewer.on_event, "key_down", "pointer_down", "pointer_up", "pointer_move", "wheel")
canvas.request_draw(viewer.draw)


def pointer(kind, x, y):
    # one event as the window delivers it, then a frame (imgui takes one event per frame)
    canvas.submit_event({"event_type": kind, "x": x, "y": y, "button": 1, "buttons": () if kind == "pointer_up"
                         else (1,), "modifiers": (), "ntouches": 0, "touches": {}, "time_stamp": 0})
    canvas._events.flush()   # delivered now, not mixed with the (idle) Xvfb cursor's events
    panel_frames.append(0)
    canvas.force_draw()


for _ in range(3):
    canvas.force_draw()
rects = dict(viewer.panel.rects)
requested = []   # the window draws on demand: input over the panel must ask for a frame
canvas.request_draw = lambda function=None: requested.append(function)
x0, y0, x1, y1 = rects["error view"]
canvas.submit_event({"event_type": "pointer_move", "x": (x0 + x1) / 2, "y": (y0 + y1) / 2, "button": 0,
                     "buttons": (), "modifiers": (), "ntouches": 0, "touches": {}, "time_stamp": 0})
canvas._events.flush()
hover_requests = len(requested)
for kind in ("pointer_move", "pointer_down", "pointer_up"):
    pointer(kind, (x0 + x1) / 2, (y0 + y1) / 2)
error_mode = viewer.error_mode
x0, y0, x1, y1 = rects["steps"]
for kind in ("pointer_move", "pointer_down", "pointer_up"):
    pointer(kind, x0 + 0.9 * (x1 - x0), (y0 + y1) / 2)
steps = viewer.scene.value("steps")
yaw = viewer.orbit.yaw
for kind, x in (("pointer_down", x0 + 5), ("pointer_move", x0 + 60), ("pointer_up", x0 + 60)):
    pointer(kind, x, (y0 + y1) / 2)
orbited = viewer.orbit.yaw != yaw
shown_frames = list(panel_frames)
# With the panel hidden ('g'), the same drag where it was orbits: ImGui, which draws no frame then,
# must not go on taking the pointer by its last frame's capture.
pointer("pointer_move", x0 + 5, (y0 + y1) / 2)
viewer.on_event({"event_type": "key_down", "key": "g", "modifiers": ()})
hidden_yaw = viewer.orbit.yaw
for kind, x in (("pointer_down", x0 + 5), ("pointer_move", x0 + 60), ("pointer_up", x0 + 60)):
    pointer(kind, x, (y0 + y1) / 2)
import sys
from relief_wgpu import images
images.save_png(sys.argv[1], viewer.panel.image())   # the panel as the window blends it
print(json.dumps({"rects": sorted(rects), "error_mode": error_mode, "steps": steps, "hover": hover_requests,
                  "panel_frames": shown_frames,
                  "orbited": orbited, "hidden": not viewer.panel.visible,
                  "orbited_hidden": viewer.orbit.yaw != hidden_yaw, "frames": viewer.frames}))
canvas.close()
"""


def test_the_panel_drives_the_viewer(display, tmp_path):
    shot = tmp_path / "panel.png"
    proc = subprocess.run([sys.executable, "-c", DRIVER, str(shot)], env={**os.environ, "DISPLAY": display},
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert {"technique", "steps", "error view"} <= set(result["rects"])
    assert result["hover"] >= 1                   # a hover over the panel asks for a frame to draw it in
    # every event over the panel gets an ImGui frame, those ImGui captures too (it stops them before
    # the panel's handler unless that runs first: clicks were then lost, now and then)
    assert min(result["panel_frames"][1:]) >= 1, result["panel_frames"]
    assert result["error_mode"]                   # the checkbox turned the error view on
    assert result["steps"] > 500                  # the slider runs over the registry's range (1..1024)
    assert not result["orbited"]                  # a drag over the panel does not orbit the camera
    assert result["hidden"] and result["orbited_hidden"]   # ... and with the panel hidden, it does
    assert result["frames"] >= 9
    panel = iio.imread(shot)
    assert panel.shape[1] == 260                                             # the panel's column of the window
    assert (panel[..., 3] > 200).mean() > 0.9                                # an opaque window ...
    assert (panel[..., :3].min(-1) > 200).mean() > 0.01                      # ... with light text on it
