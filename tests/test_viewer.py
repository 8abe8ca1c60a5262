"""The viewer under Xvfb: it starts, draws, takes keys, screenshots what `render` renders, exits 0."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace

import imageio.v3 as iio
import numpy as np
import pytest
from conftest import image_difference

from relief_wgpu import images
from relief_wgpu.camera import Camera
from relief_wgpu.renderer import Scene


def view(args: list[str], display: str | None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    if display:
        env["DISPLAY"] = display
    return subprocess.run([sys.executable, "-m", "relief_wgpu", "view", *args], env=env, capture_output=True,
                          text=True, timeout=120)


def test_viewer_draws_takes_keys_and_screenshots_what_render_renders(display, tmp_path, renderer):
    shot = tmp_path / "shot.png"
    run = view(["--frames", "4", "--screenshot", str(shot), "--size", "96", "--technique", "secant",
                "--keys", "n,s"], display)
    assert run.returncode == 0, run.stderr
    # The key presses were applied and said so, one line each.
    assert "technique: relief" in run.stdout and "shadows: hard" in run.stdout
    assert "4 frames" in run.stdout
    expected = renderer.render(Scene(technique="relief", shadows="hard", camera=Camera(width=96, height=96))).color
    worst, mean = image_difference(iio.imread(shot), expected)
    assert worst <= 4 and mean < 0.1   # the orbit re-derives the eye: last-bit camera differences


def test_viewer_without_a_display_says_what_to_do(tmp_path):
    run = view(["--frames", "1"], None)
    assert run.returncode == 2
    assert "no display" in run.stderr and "relief-wgpu render" in run.stderr and "Traceback" not in run.stderr


def test_orbit_reproduces_the_camera_and_moves_the_eye():
    import numpy as np

    from relief_wgpu.viewer import Orbit

    camera = Camera(eye=(0.3, 0.9, 1.1), target=(0.0, 0.1, 0.0))
    orbit = Orbit.from_camera(camera)
    assert np.allclose(orbit.eye(), camera.eye)
    orbit.yaw += 0.5
    moved = np.array(orbit.eye())
    assert np.isclose(np.linalg.norm(moved - orbit.target), orbit.distance)   # same distance, new place
    assert not np.allclose(moved, camera.eye)


class _FakeContext:
    def get_preferred_format(self, adapter):
        return "rgba8unorm-srgb"

    def configure(self, **kwargs):
        self.config = kwargs


class _FakeCanvas:
    def __init__(self):
        self.draw_requests = 0

    def get_wgpu_context(self):
        return _FakeContext()

    def request_draw(self, draw=None):
        self.draw_requests += 1

    def get_logical_size(self):
        return (200.0, 100.0)


def test_pointer_and_keys_drive_the_view(renderer, capsys):
    import numpy as np

    from relief_wgpu.viewer import Viewer

    scene = Scene(technique="linear", camera=Camera(width=64, height=64))
    canvas = _FakeCanvas()
    viewer = Viewer(scene, renderer, canvas)
    start_eye = np.array(viewer.frame_scene(64, 64).camera.eye)

    viewer.on_event({"event_type": "pointer_down", "x": 10, "y": 10, "button": 1, "modifiers": ()})
    viewer.on_event({"event_type": "pointer_move", "x": 60, "y": 10})
    viewer.on_event({"event_type": "pointer_up", "x": 60, "y": 10})
    orbited = np.array(viewer.frame_scene(64, 64).camera.eye)
    assert not np.allclose(orbited, start_eye)
    assert np.isclose(np.linalg.norm(orbited), np.linalg.norm(start_eye))   # orbit keeps the distance

    viewer.on_event({"event_type": "wheel", "dy": 1.0})
    assert np.linalg.norm(viewer.frame_scene(64, 64).camera.eye) > np.linalg.norm(orbited)

    viewer.on_event({"event_type": "pointer_down", "x": 0, "y": 0, "button": 2, "modifiers": ()})
    viewer.on_event({"event_type": "pointer_move", "x": 20, "y": 0})
    assert not np.allclose(viewer.frame_scene(64, 64).camera.target, (0, 0, 0))   # panned

    light = viewer.light.copy()
    viewer.on_event({"event_type": "pointer_down", "x": 0, "y": 0, "button": 1, "modifiers": ("Shift",)})
    viewer.on_event({"event_type": "pointer_move", "x": 30, "y": 0})
    assert not np.allclose(viewer.light, light)

    viewer.on_event({"event_type": "key_down", "key": "n", "modifiers": ()})
    viewer.on_event({"event_type": "key_down", "key": "]", "modifiers": ()})
    assert viewer.scene.technique == "secant" and viewer.scene.value("steps") == 64
    viewer.on_event({"event_type": "key_down", "key": "r", "modifiers": ()})
    assert viewer.scene == scene and np.allclose(viewer.frame_scene(64, 64).camera.eye, start_eye)
    out = capsys.readouterr().out
    assert "technique: secant" in out and "steps: 8..64" in out and "reset" in out
    assert canvas.draw_requests >= 6


def test_a_scene_that_cannot_render_exits_2_before_the_window(display, tmp_path):
    (tmp_path / "bad.obj").write_text("v 0 0 0\nf 1 2 3\n")
    start = time.monotonic()
    run = view(["--frames", "3", "--mesh", str(tmp_path / "bad.obj")], display)
    assert run.returncode == 2 and "bad.obj" in run.stderr and "refused" not in run.stdout
    assert len(run.stderr.strip().splitlines()) == 1 and time.monotonic() - start < 60


def test_screenshot_alone_renders_one_frame_and_exits(display, tmp_path):
    shot = tmp_path / "first.png"
    run = view(["--screenshot", str(shot), "--size", "64", "--technique", "texture"], display)
    assert run.returncode == 0, run.stderr
    assert iio.imread(shot).shape == (64, 64, 4) and "1 frames" in run.stdout


def test_q_quits_and_p_says_where_it_wrote(display, tmp_path):
    run = view(["--size", "64", "--technique", "texture", "--keys", "p,n,p,q", "--screenshot-dir", str(tmp_path)],
               display)
    assert run.returncode == 0, run.stderr
    written = sorted(tmp_path.glob("relief-wgpu-*.png"))   # two in one second: two files, not one overwritten
    assert len(written) == 2 and all(f"screenshot: {path}" in run.stdout for path in written)
    assert "Traceback" not in run.stderr   # q drew no frame into the closed window (which crashed it)
    first = view(["--size", "64", "--keys=q", "--frames", "2"], display)   # segfaulted with --frames
    assert first.returncode == 0 and "Traceback" not in first.stderr, first.stderr


def test_keys_on_what_they_cannot_change_say_so(renderer, capsys, tmp_path):
    """m from an OBJ mesh (not among the built-in ones) raised ValueError; ] on a tracer without
    a linear search printed new steps that changed nothing."""
    from relief_wgpu.viewer import Viewer

    quad = tmp_path / "quad.obj"
    quad.write_text("v -0.5 0 0.5\nv 0.5 0 0.5\nv 0.5 0 -0.5\nv -0.5 0 -0.5\nf 1 2 3 4\n")
    viewer = Viewer(Scene(technique="cone", mesh=str(quad), camera=Camera(width=32, height=32)), renderer,
                    _FakeCanvas())
    viewer.on_key("m")
    assert viewer.scene.mesh == "plane"
    viewer.on_key("]")
    assert viewer.scene.steps is None and "cone has no linear search" in capsys.readouterr().out
    height = tmp_path / "h.png"
    images.save_png(height, np.full((8, 8), 128, np.uint8))
    viewer.scene = replace(viewer.scene, pattern=None, height=str(height))
    viewer.on_key("t")   # said nothing: the key cycles the built-in patterns, and a height map is given
    assert viewer.scene.pattern is None and f"none to cycle, the maps are {height}'s" in capsys.readouterr().out


@pytest.mark.parametrize(("sig", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["Ctrl-C", "SIGTERM"])
def test_a_signal_closes_the_window_with_its_exit_status(display, sig, status):
    env = {**os.environ, "DISPLAY": display}
    proc = subprocess.Popen([sys.executable, "-m", "relief_wgpu", "view", "--size", "64", "--technique", "texture"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    line = ""
    while "window open" not in line and time.monotonic() < deadline:
        line = proc.stdout.readline()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err
    assert "Traceback" not in err


def test_the_hud_shows_the_technique_and_the_frame_time(renderer, capsys):

    from relief_wgpu.viewer import Viewer

    viewer = Viewer(Scene(technique="relief", camera=Camera(width=160, height=120)), renderer, _FakeCanvas())
    viewer.frame_ms.append(12.5)
    lines = viewer.hud_lines(moving=False)
    assert lines[0] == "relief" and "depth scale 0.08" in lines[1] and "steps 32" in lines[1]
    assert "12.5 ms/frame" in lines[3]
    band = viewer.hud.image(lines, 160, 120)
    assert band.shape[0] < 120 and band.shape[1] <= 160               # a band, not the whole window ...
    assert (band[..., 0] == 255).any() and (band[..., 3] == 170).any()  # ... white text on translucent dark
    viewer.on_key("i")
    assert not viewer.show_hud and "HUD: off" in capsys.readouterr().out


def test_the_hud_says_auto_where_the_footprint_decides_the_grid(renderer):
    from relief_wgpu.viewer import Viewer

    camera = Camera(width=160, height=120)
    auto = Viewer(Scene(technique="displacement", camera=camera), renderer, _FakeCanvas())
    given = Viewer(Scene(technique="displacement", subdiv=96, camera=camera), renderer, _FakeCanvas())
    assert "subdiv auto" in auto.hud_lines(moving=False)[1]
    assert "subdiv 96" in given.hud_lines(moving=False)[1]


def test_the_error_view_key_shows_the_error_and_its_summary(renderer, capsys):
    from relief_wgpu.error_view import DISAGREE, error_image, ramp

    viewer = fake_viewer(renderer)
    viewer.on_key("x")
    assert viewer.error_mode and "error view: on" in capsys.readouterr().out
    error = np.array([[np.nan, np.inf], [0.001, 10.0]], np.float32)
    image = error_image(error)
    assert tuple(image[0, 1, :3]) == DISAGREE and tuple(image[1, 0, :3]) == tuple(ramp(np.array([0.001]))[0])
    assert image[1, 1, 0] > 200 and image[1, 1, 2] < 60                # 10 texels: red


def fake_viewer(renderer):
    from relief_wgpu.viewer import Viewer

    return Viewer(Scene(technique="relief", camera=Camera(width=64, height=64)), renderer, _FakeCanvas())


def test_split_view_shows_two_techniques_under_one_camera(display, tmp_path, renderer):
    shot = tmp_path / "split.png"
    run = view(["--compare", "texture,normal", "--size", "96", "--screenshot", str(shot)], display)
    assert run.returncode == 0, run.stderr
    image = iio.imread(shot).astype(int)
    camera = Camera(width=96, height=96)
    left = renderer.render(Scene(technique="texture", camera=camera)).color.astype(int)
    right = renderer.render(Scene(technique="normal", camera=camera)).color.astype(int)
    assert np.abs(image[:, :47] - left[:, :47]).max() <= 4 and np.abs(image[:, 49:] - right[:, 49:]).max() <= 4
    assert (image[:, 47:49] == 255).all(axis=-1).any(axis=1).all()      # the divider
    assert np.abs(left[:, 49:] - right[:, 49:]).max() > 20               # the two halves do differ


def test_split_view_needs_two_known_techniques(display):
    run = view(["--compare", "texture", "--frames", "1"], display)
    assert run.returncode == 2 and "--compare takes two techniques" in run.stderr
    run = view(["--compare", "texture,magic", "--frames", "1"], display)
    assert run.returncode == 2 and "unknown technique 'magic'" in run.stderr


def test_heat_map_and_split_choice(renderer, capsys):
    from relief_wgpu.error_view import BOTH_MISS, heat_image

    viewer = fake_viewer(renderer)
    viewer.on_key("k")
    assert viewer.heat_mode and "step heat map: on" in capsys.readouterr().out
    image = heat_image(np.array([[np.nan, 0.0], [5.0, 10.0]], np.float32))
    assert tuple(image[0, 0, :3]) == BOTH_MISS and image[1, 1, 0] > 200 and image[0, 1, 2] > 60   # red at the top
    # The scale is the 99th percentile, not the maximum: one grazing pixel does not turn the rest blue.
    steps = np.r_[np.arange(200.0), 1e4].astype(np.float32)[None, :]
    scaled = heat_image(steps)
    assert np.array_equal(scaled[0, 198, :3], scaled[0, 200, :3]) and scaled[0, 198, 0] > 200
    viewer.set_compare("cone")
    assert viewer.compare == "cone" and viewer.split is not None
    viewer.set_compare(None)
    assert viewer.compare is None and "split view: off" in capsys.readouterr().out


def test_the_split_views_divider_is_dragged(renderer):
    viewer = fake_viewer(renderer)
    viewer.set_compare("cone")
    yaw = viewer.orbit.yaw
    viewer.on_event({"event_type": "pointer_down", "x": 101, "y": 50, "button": 1, "modifiers": ()})  # on it
    viewer.on_event({"event_type": "pointer_move", "x": 150, "y": 50})
    viewer.on_event({"event_type": "pointer_up", "x": 150, "y": 50})
    assert viewer.divider == 0.75 and viewer.orbit.yaw == yaw         # the divider moved, the camera did not
    viewer.on_event({"event_type": "pointer_down", "x": 20, "y": 50, "button": 1, "modifiers": ()})   # elsewhere
    viewer.on_event({"event_type": "pointer_move", "x": 60, "y": 50})
    assert viewer.divider == 0.75 and viewer.orbit.yaw != yaw         # an orbit


@pytest.mark.parametrize(("divider", "column"), [(0.5, 100), (30 / 200, 30), (1.0, 199), (0.0, 0)])
def test_the_divider_is_one_column_the_window_and_the_screenshot_agree_on(renderer, divider, column):
    """The window tested uv distances in float32 and the screenshot in float64: at a tie (the
    divider on a pixel boundary) they drew columns 99 and 100, or two columns, or none."""
    from relief_wgpu.viewer import divider_column

    viewer = fake_viewer(renderer)
    viewer.set_compare("texture")
    viewer.divider = divider
    assert divider_column(divider, 200) == column
    white = np.all(viewer.screenshot_image(200, 16)[..., :3] == 255, axis=(0, 2))
    assert np.flatnonzero(white).tolist() == [column]


def test_the_heat_map_and_the_error_view_are_one_at_a_time_and_screenshots_show_them(renderer, capsys):
    """Both could be on, the heat map hidden behind the error view while its key said "on"; and
    a screenshot saved the plain render whichever was shown."""
    from relief_wgpu.error_view import heat_image

    viewer = fake_viewer(renderer)
    viewer.on_key("k")
    viewer.on_key("x")
    assert viewer.error_mode and not viewer.heat_mode
    viewer.on_key("k")
    assert viewer.heat_mode and not viewer.error_mode
    capsys.readouterr()
    steps = renderer.render(viewer.frame_scene(48, 40), aux=("steps",)).aux["steps"]
    assert np.array_equal(viewer.screenshot_image(48, 40), heat_image(steps))
    viewer.on_key("k")
    assert np.array_equal(viewer.screenshot_image(48, 40), renderer.render(viewer.frame_scene(48, 40)).color)


def test_keys_that_would_change_nothing_drawn_say_so_and_depth_comes_back_from_zero(renderer, capsys):
    """+ and s on texture printed a new depth scale and shadow mode that the image did not show
    (render refuses them), ] on binary named --iters for its budget, and + from depth 0 stayed 0."""
    from relief_wgpu.viewer import Viewer

    viewer = Viewer(Scene(technique="texture", camera=Camera(width=32, height=32)), renderer, _FakeCanvas())
    for key in ("+", "s"):
        viewer.on_key(key)
    assert viewer.scene == viewer.initial
    out = capsys.readouterr().out
    assert "depth scale: texture draws no relief" in out and "shadows: texture draws no self-shadows" in out
    viewer = Viewer(Scene(technique="binary", depth_scale=0.0, camera=Camera(width=32, height=32)), renderer,
                    _FakeCanvas())
    viewer.on_key("]")
    assert "binary has no linear search (its budget is --refine" in capsys.readouterr().out
    viewer.on_key("+")
    assert viewer.scene.depth_scale == 0.01


def test_a_pan_moves_along_the_camera_as_it_is_orbited_now(renderer):
    """The pan read the scene's first camera: half an orbit round, a drag moved the view backwards."""
    import numpy as np

    from relief_wgpu.viewer import Viewer

    viewer = Viewer(Scene(technique="texture", camera=Camera(eye=(0.0, 0.9, 1.1), width=32, height=32)), renderer,
                    _FakeCanvas())
    viewer.orbit.yaw += np.pi   # the camera now looks along +z: its right is -x
    target = np.array(viewer.orbit.target, float)
    viewer.on_event({"event_type": "pointer_down", "x": 100, "y": 50, "button": 2})
    viewer.on_event({"event_type": "pointer_move", "x": 150, "y": 50})
    moved = np.array(viewer.orbit.target) - target
    assert moved[0] > 0   # dragged right, the scene follows the hand: the target moves to the camera's left, +x


@pytest.mark.parametrize(("keys", "message"), [("n,zz", "--keys: no key 'zz'"), ("n, Left", "--keys: no key 'Left'")])
def test_scripted_keys_it_does_not_know_are_refused(keys, message):
    """They were dropped without a word (and " n" with its space too)."""
    from relief_wgpu.errors import ReliefError
    from relief_wgpu.viewer import scripted_keys

    assert scripted_keys("n, n,minus,left") == ["n", "n", "-", "ArrowLeft"]
    with pytest.raises(ReliefError, match=message):
        scripted_keys(keys)


def test_every_scripted_key_is_applied_and_a_screenshot_a_q_prevents_is_an_error(display, tmp_path, renderer):
    """With --screenshot alone one frame was drawn, so n,n,+ applied the first n only; a q before
    the last frame exited 0 without the screenshot."""
    shot = tmp_path / "s.png"
    run = view(["--size", "48", "--keys", "n,n,+", "--screenshot", str(shot), "--no-panel"], display)
    assert run.returncode == 0, run.stderr
    expected = renderer.render(Scene(technique="linear_safe", depth_scale=0.1,
                                     camera=Camera(width=48, height=48))).color
    worst, _ = image_difference(iio.imread(shot), expected)
    assert worst <= 4
    run = view(["--size", "32", "--keys", "n,q", "--frames", "5", "--screenshot", str(tmp_path / "q.png"),
                "--no-panel"], display)
    assert run.returncode == 2 and "the window closed after" in run.stderr and not (tmp_path / "q.png").exists()


def test_a_display_nothing_answers_on_is_one_clear_error():
    """glfw aborted the process on a C assertion (exit 134) after rendercanvas made no window."""
    run = view(["--frames", "1", "--size", "32"], ":1234")
    assert run.returncode == 2 and "cannot open a window on display ':1234'" in run.stderr
    assert "Traceback" not in run.stderr and "Assertion" not in run.stderr


def test_r_resets_what_every_key_and_drag_changes(renderer):
    """r left the compiler (c), the split divider and the error and heat views as they were."""
    from relief_wgpu.viewer import Viewer

    viewer = Viewer(Scene(technique="relief", camera=Camera(width=32, height=32)), renderer, _FakeCanvas())
    compiler = renderer.compiler
    for key in ("c", "x", "+"):
        viewer.on_key(key)
    viewer.divider = 0.2
    assert renderer.compiler != compiler and viewer.error_mode
    viewer.on_key("r")
    assert (renderer.compiler, viewer.divider, viewer.error_mode, viewer.heat_mode) == (compiler, 0.5, False, False)
    assert viewer.scene == viewer.initial


def test_a_technique_beside_compare_is_refused(display):
    """view -t cone --compare relief,texture drew relief and texture: -t was dropped silently."""
    run = view(["-t", "cone", "--compare", "relief,texture", "--frames", "1", "--size", "32", "--no-panel"], display)
    assert run.returncode == 2 and "--compare A,B names both techniques" in run.stderr


def test_a_refused_view_keeps_its_settings_and_a_refused_screenshot_ends_the_run(display, tmp_path):
    """m turned the cylinder into the plane, beyond --far: the error view's refusal put every
    setting back to the start (depth 0.1 became 0.08 again), and the --screenshot the renderer
    refused was tried again every frame, a traceback each, until killed."""
    run = view(["--mesh", "cylinder", "--far", "0.8", "--size", "64", "--no-panel", "--keys", "n,+,s,m,x,x,+",
                "--frames", "8"], display)
    assert run.returncode == 0, run.stderr
    assert "refused: the mesh lies" in run.stdout and "depth scale: 0.125" in run.stdout
    shot = tmp_path / "end.png"
    run = view(["--mesh", "cylinder", "--far", "0.8", "--size", "64", "--no-panel", "--keys", "m", "--frames", "2",
                "--screenshot", str(shot)], display)
    assert run.returncode == 2 and "--screenshot" in run.stderr and "beyond the far plane" in run.stderr
    assert run.stderr.count("Traceback") == 0 and not shot.exists()


def test_environment_options_without_an_environment_are_refused(display):
    run = view(["--env-mode", "reflect", "--frames", "1", "--size", "16"], display)
    assert run.returncode == 2 and "--env-mode is about the environment map" in run.stderr


def test_the_split_view_s_error_view_shows_each_half_s_own_error(renderer):
    """--compare linear,relief with x showed linear's error across the window and its numbers only."""
    from dataclasses import replace

    from relief_wgpu.error_view import error_image
    from relief_wgpu.viewer import Viewer

    scene = Scene(technique="linear", camera=Camera(width=64, height=64))
    viewer = Viewer(scene, renderer, _FakeCanvas(), compare="relief")
    viewer.error_mode = True
    drawn = []
    render = renderer.render
    with pytest.MonkeyPatch.context() as m:
        m.setattr(renderer, "render", lambda scene, aux=(): drawn.append(scene.technique) or render(scene, aux))
        image = viewer.analysis_image(64, 64)
    assert sorted(drawn) == ["linear", "maxmip", "relief"]   # the reference once, for both halves
    halves = [error_image(renderer.render(replace(scene, technique=t), aux=("error",)).aux["error"])
              for t in ("linear", "relief")]
    assert np.array_equal(image[:, :32], halves[0][:, :32]) and np.array_equal(image[:, 33:], halves[1][:, 33:])
    assert "linear error" in viewer.error_summary and "| relief error" in viewer.error_summary


def test_the_split_view_s_keys_change_what_either_half_draws(renderer, capsys):
    """--compare texture,relief: +, ] and s were refused as "texture draws no relief", and relief's
    half could not be changed."""
    from relief_wgpu.viewer import Viewer

    viewer = Viewer(Scene(technique="texture", camera=Camera(width=64, height=64)), renderer, _FakeCanvas(),
                    compare="relief")
    for key in ("+", "]", "s"):
        viewer.on_key(key)
    said = capsys.readouterr().out
    assert "depth scale: 0.1" in said and "steps: 8..64" in said and "shadows: hard" in said, said
    Viewer(Scene(technique="texture", camera=Camera(width=64, height=64)), renderer, _FakeCanvas(),
           compare="normal").on_key("s")
    assert "shadows: texture and normal draw no self-shadows" in capsys.readouterr().out
