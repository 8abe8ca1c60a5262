"""``relief-wgpu view``: a glfw window (through rendercanvas) to orbit, switch technique and tune.

Frames are rendered offscreen by the same :class:`Renderer` as ``render`` and blitted to the
window. On lavapipe a relief frame at 512² costs tens of milliseconds, so while the camera or
light moves the viewer renders at a quarter of the pixels (half the width and height) and
returns to full resolution on the first frame after the motion stops. Pipelines and bind groups
are only made when the technique or a map changes (the Renderer's caches).
"""

from __future__ import annotations

import math
import os
import signal
import sys
import time
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from . import images, shaders
from .camera import Camera
from .environment import ENV_MODES
from .error_view import error_image, error_stats, heat_image
from .errors import DeviceError, ReliefError
from .gpu import COLOR_FORMAT
from .material import SHADOW_MODES
from .mesh import MESH_NAMES
from .patterns import pattern_names
from .renderer import REFERENCE_TECHNIQUE, Renderer, Scene, in_order
from .techniques import PARAMETERS, REGISTRY, get_technique

KEYS = {
    "n / b": "next / previous technique",
    "+ / -": "depth scale up / down",
    "] / [": "steps up / down",
    "s": "shadows: none, hard, soft",
    "m": "mesh cycle",
    "t": "pattern cycle",
    "e": "environment mode cycle (needs --envmap)",
    "c": "compiler: naga / glslang",
    "arrows": "orbit the light",
    "p": "screenshot to relief-wgpu-<time>.png (in --screenshot-dir); prints the path",
    "i": "HUD on / off (technique, parameters, ms/frame)",
    "x": "error view: each pixel's uv error in texels against the exact tracer, mean / p95 / hit-miss",
    "g": "parameter panel on / off (the [gui] extra)",
    "k": "step heat map: each pixel's height fetches, 0 to the frame's 99th percentile",
    "Esc / q": "quit",
    "r": "reset the view and parameters",
    "h": "print this list",
    "drag": "left: orbit, right or middle: pan, wheel: zoom, shift + left: move the light",
}
MOVING_SCALE = 0.5  # frame size factor while the camera moves
# The key names on_key takes (rendercanvas's), and the spellings --keys takes for them too.
KEY_NAMES = ("n", "b", "+", "=", "-", "]", "[", "s", "m", "t", "e", "c", "ArrowLeft", "ArrowRight", "ArrowUp",
             "ArrowDown", "p", "i", "x", "g", "k", "Escape", "q", "r", "h")
KEY_ALIASES = {"plus": "+", "minus": "-", "left": "ArrowLeft", "right": "ArrowRight", "up": "ArrowUp",
               "down": "ArrowDown", "esc": "Escape"}


def scripted_keys(text: str | None) -> list[str]:
    """The key names of ``--keys`` (comma-separated; "minus", "left", ... for -, ArrowLeft, ...);
    ReliefError naming one it does not know, which would be dropped."""
    keys = [KEY_ALIASES.get(k.strip(), k.strip()) for k in (text or "").split(",") if k.strip()]
    unknown = next((k for k in keys if k not in KEY_NAMES), None)
    if unknown is not None:
        raise ReliefError(f"--keys: no key {unknown!r}: use {', '.join(KEY_NAMES)} (or {', '.join(KEY_ALIASES)})")
    return keys


@dataclass
class Orbit:
    """The camera as yaw, pitch and distance around a target."""

    target: np.ndarray
    yaw: float
    pitch: float
    distance: float

    @classmethod
    def from_camera(cls, camera: Camera) -> Orbit:
        """The orbit that reproduces ``camera``'s eye."""
        target = np.array(camera.target)
        offset = np.array(camera.eye) - target
        distance = float(np.linalg.norm(offset))
        return cls(target, math.atan2(offset[0], offset[2]), math.asin(offset[1] / distance), distance)

    def eye(self) -> tuple[float, float, float]:
        """The eye position."""
        c = math.cos(self.pitch)
        offset = np.array([c * math.sin(self.yaw), math.sin(self.pitch), c * math.cos(self.yaw)]) * self.distance
        return tuple(self.target + offset)


def fullscreen_pipeline(device: object, compiler: str, fragment: str, entries: list[dict],
                        target: dict) -> tuple[object, object]:
    """(bind group layout, pipeline) of a full-screen triangle (viewer/blit.vert) shaded by
    ``fragment`` with the bind group ``entries`` (all fragment-stage), drawing into ``target``."""
    import wgpu

    modules = [shaders.create_module(device, shaders.preprocess(f), compiler) for f in ("viewer/blit.vert", fragment)]
    layout = device.create_bind_group_layout(entries=[{"visibility": wgpu.ShaderStage.FRAGMENT, **e} for e in entries])
    pipeline = device.create_render_pipeline(
        layout=device.create_pipeline_layout(bind_group_layouts=[layout]),
        vertex={"module": modules[0], "entry_point": "main", "buffers": []},
        primitive={"topology": "triangle-list"},
        fragment={"module": modules[1], "entry_point": "main", "targets": [target]},
    )
    return layout, pipeline


def begin_surface_pass(encoder: object, surface_view: object) -> object:
    """A render pass over the window's surface, cleared to black."""
    return encoder.begin_render_pass(color_attachments=[{
        "view": surface_view, "load_op": "clear", "store_op": "store", "clear_value": (0, 0, 0, 1)}])


TEXTURE_ENTRY = {"texture": {"sample_type": "float", "view_dimension": "2d"}}
SAMPLER_ENTRY = {"sampler": {"type": "filtering"}}


class Blitter:
    """Draws an offscreen colour texture over a window's surface (a full-screen triangle)."""

    def __init__(self, device: object, surface_format: str) -> None:
        self.device = device
        self.format = surface_format
        self.sampler = device.create_sampler(mag_filter="linear", min_filter="linear")
        self._pipelines: dict[str, tuple[object, object]] = {}
        self._groups: dict[str, tuple[object, object]] = {}   # compiler -> (source view, its bind group)

    def _pipeline(self, compiler: str, blend: bool = False) -> tuple[object, object]:
        key = f"{compiler}{'+blend' if blend else ''}"
        if key not in self._pipelines:
            over = {"src_factor": "src-alpha", "dst_factor": "one-minus-src-alpha", "operation": "add"}
            target = {"format": self.format, **({"blend": {"color": over, "alpha": over}} if blend else {})}
            self._pipelines[key] = fullscreen_pipeline(self.device, compiler, "viewer/blit.frag",
                                                       [{"binding": 0, **TEXTURE_ENTRY},
                                                        {"binding": 1, **SAMPLER_ENTRY}], target)
        return self._pipelines[key]

    def _group(self, key: str, layout: object, view: object) -> object:
        held, group = self._groups.get(key, (None, None))
        if held is not view:  # a new source (the window was resized): one bind group, the old one freed
            group = self.device.create_bind_group(layout=layout, entries=[
                {"binding": 0, "resource": view}, {"binding": 1, "resource": self.sampler}])
            self._groups[key] = (view, group)
        return group

    def encode(self, source_view: object, surface_view: object, compiler: str,
               overlays: tuple[tuple[object, int, int, int, int] | None, ...] = ()) -> object:
        """A command buffer drawing ``source_view`` over ``surface_view``, and each overlay (the
        view of an RGBA image and the x, y, width, height it covers: the HUD, the panel) blended over."""
        layout, pipeline = self._pipeline(compiler)
        group = self._group(compiler, layout, source_view)
        encoder = self.device.create_command_encoder()
        rpass = begin_surface_pass(encoder, surface_view)
        rpass.set_pipeline(pipeline)
        rpass.set_bind_group(0, group)
        rpass.draw(3)
        self.draw_overlays(rpass, compiler, overlays)
        rpass.end()
        return encoder.finish()

    def draw_overlays(self, rpass: object, compiler: str,
                      overlays: tuple[tuple[object, int, int, int, int] | None, ...]) -> None:
        """Blend each overlay (view, x, y, width, height) over its rectangle, in an open render pass."""
        layout, pipeline = self._pipeline(compiler, blend=True)
        rpass.set_pipeline(pipeline)
        for k, overlay in enumerate(overlays):   # k by slot, so hiding one keeps the others' bind groups
            if overlay is None:
                continue
            view, x, y, width, height = overlay
            rpass.set_bind_group(0, self._group(f"{compiler}+overlay{k}", layout, view))
            rpass.set_viewport(x, y, width, height, 0, 1)   # only the overlay's pixels pay for the blend
            rpass.draw(3)


class SplitBlitter:
    """Two frames side by side over the window (``view --compare a,b``), split at a divider."""

    def __init__(self, device: object, surface_format: str) -> None:
        import wgpu

        self.device = device
        self.format = surface_format
        self.uniform = device.create_buffer(size=16, usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
        self._pipelines: dict[str, tuple[object, object]] = {}
        self._group: tuple[tuple[object, object], object] | None = None
        self.left: object | None = None      # the copy of technique A's frame
        self.left_view: object | None = None

    def _pipeline(self, compiler: str) -> tuple[object, object]:
        if compiler not in self._pipelines:
            self._pipelines[compiler] = fullscreen_pipeline(
                self.device, compiler, "viewer/split.frag",
                [{"binding": 0, **TEXTURE_ENTRY}, {"binding": 1, **SAMPLER_ENTRY}, {"binding": 2, **TEXTURE_ENTRY},
                 {"binding": 3, "buffer": {}}], {"format": self.format})
        return self._pipelines[compiler]

    def keep_left(self, target: object) -> object:
        """A command buffer copying technique A's frame (``target``'s colour) aside."""
        import wgpu

        size = (target.width, target.height, 1)
        if self.left is None or tuple(self.left.size) != size:
            self.left = self.device.create_texture(size=size, format=COLOR_FORMAT,
                                                   usage=wgpu.TextureUsage.TEXTURE_BINDING
                                                   | wgpu.TextureUsage.COPY_DST)
            self.left_view = self.left.create_view()
        encoder = self.device.create_command_encoder()
        encoder.copy_texture_to_texture({"texture": target.color}, {"texture": self.left}, size)
        return encoder.finish()

    def encode(self, right_view: object, surface_view: object, compiler: str, divider: float, width: int,
               overlays: tuple, blitter: Blitter) -> object:
        """A command buffer drawing the split frame (and the HUD, through ``blitter``'s blend)."""
        import struct

        layout, pipeline = self._pipeline(compiler)
        views = (self.left_view, right_view)
        if self._group is None or self._group[0][0] is not views[0] or self._group[0][1] is not views[1]:
            group = self.device.create_bind_group(layout=layout, entries=[
                {"binding": 0, "resource": views[0]}, {"binding": 1, "resource": blitter.sampler},
                {"binding": 2, "resource": views[1]},
                {"binding": 3, "resource": {"buffer": self.uniform, "offset": 0, "size": 16}}])
            self._group = (views, group)
        self.device.queue.write_buffer(self.uniform, 0, struct.pack("4f", divider_column(divider, width), 0, 0, 0))
        encoder = self.device.create_command_encoder()
        rpass = begin_surface_pass(encoder, surface_view)
        rpass.set_pipeline(pipeline)
        rpass.set_bind_group(0, self._group[1])
        rpass.draw(3)
        blitter.draw_overlays(rpass, compiler, overlays)
        rpass.end()
        return encoder.finish()


class ImageUpload:
    """An RGBA image from the CPU shown in the window: a texture rewritten each frame, remade only
    when the size changes (the error view, the GLSL viewer's frames)."""

    def __init__(self, device: object) -> None:
        self.device = device
        self.size: tuple[int, int] | None = None
        self.view: object | None = None
        self.texture: object | None = None

    def __call__(self, image: np.ndarray) -> object:
        """The texture view holding ``image`` (H, W, 4) uint8 sRGB."""
        size = (image.shape[1], image.shape[0])
        self._sized(size)
        self.device.queue.write_texture({"texture": self.texture}, np.ascontiguousarray(image),
                                        {"bytes_per_row": size[0] * 4, "rows_per_image": size[1]}, (*size, 1))
        return self.view

    def copy(self, texture: object) -> object:
        """The texture view holding a copy of ``texture`` (rgba8, its bytes taken as sRGB), copied on
        the GPU: a frame drawn offscreen is shown without a trip through the CPU."""
        size = tuple(texture.size[:2])
        self._sized(size)
        encoder = self.device.create_command_encoder()
        encoder.copy_texture_to_texture({"texture": texture}, {"texture": self.texture}, (*size, 1))
        self.device.queue.submit([encoder.finish()])
        return self.view

    def _sized(self, size: tuple[int, int]) -> None:
        import wgpu

        if size != self.size:
            self.texture = self.device.create_texture(size=(*size, 1), format=COLOR_FORMAT,
                                                      usage=wgpu.TextureUsage.TEXTURE_BINDING
                                                      | wgpu.TextureUsage.COPY_DST)
            self.view, self.size = self.texture.create_view(), size


class Hud:
    """Text over the window's top-left corner in the project's font (the parameters and frame
    time), in an RGBA texture the size of its band, rewritten only when the text changes."""

    def __init__(self, device: object) -> None:
        self.upload = ImageUpload(device)
        self.shown: tuple[str, int, int] | None = None   # what the texture holds: text and window size
        self.view: object | None = None

    def image(self, lines: list[str], width: int, height: int) -> np.ndarray:
        """The HUD's band for a ``width`` x ``height`` window: white text on translucent dark, the
        lines wrapped to the window's width."""
        from .font import GLYPH_H, draw_text

        columns = max((width - 8) // 6, 1)
        lines = [line[k:k + columns] for line in lines for k in range(0, max(len(line), 1), columns)]
        rows = max(min(len(lines), (height - 6) // (GLYPH_H + 3)), 1)
        band = np.zeros((min(6 + rows * (GLYPH_H + 3), height), min(8 + 6 * max(map(len, lines[:rows])), width), 4),
                        np.uint8)
        band[:] = (10, 12, 16, 170)
        for k, line in enumerate(lines[:rows]):
            draw_text(band, line, 4, 4 + k * (GLYPH_H + 3), (255, 255, 255, 255))
        return band

    def update(self, lines: list[str], width: int, height: int) -> tuple[object, int, int, int, int]:
        """(texture view, x, y, width, height) of the band of ``lines`` in a ``width`` x ``height``
        window, uploaded again only when the text or the window changes."""
        key = ("\n".join(lines), width, height)
        if key != self.shown:
            self.view = self.upload(self.image(lines, width, height))
            self.shown = key
        return self.view, 0, 0, *self.upload.size


def open_window(width: int, height: int, continuous: bool, max_fps: int = 1000) -> tuple[object, object]:
    """(canvas, loop) of a glfw window drawing at most ``max_fps`` frames a second; DeviceError
    saying what to do when none can be opened."""
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise DeviceError("no display to open a window on: render offscreen instead (-o FILE.png or "
                          "`relief-wgpu render`), or run under Xvfb (`xvfb-run relief-wgpu ...`)")
    try:
        import glfw
        from rendercanvas.glfw import RenderCanvas, loop
    except Exception as exc:  # glfw missing or unable to initialise
        raise DeviceError(f"cannot open a glfw window ({exc}): render offscreen instead") from exc
    with warnings.catch_warnings():   # glfw's own warning says what the message below says
        warnings.simplefilter("ignore")
        # Asked first: with no display to reach, rendercanvas goes on with no window and glfw aborts
        # the process on a C assertion (exit 134).
        reachable = glfw.init()
    if not reachable:
        display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        raise DeviceError(f"cannot open a window on display {display!r} (no display server answers there): render "
                          "offscreen, or run under Xvfb")
    try:
        canvas = RenderCanvas(size=(width, height), title="relief-wgpu",
                              update_mode="continuous" if continuous else "ondemand", max_fps=max_fps, vsync=False)
    except Exception as exc:
        raise DeviceError(f"cannot open a window on display {os.environ.get('DISPLAY')!r} ({exc}): "
                          "render offscreen, or run under Xvfb") from exc
    return canvas, loop


class Viewer:
    """The window's state: a Scene that key and pointer events change, and the draw function."""

    def __init__(self, scene: Scene, renderer: Renderer, canvas: object, compare: str | None = None) -> None:
        self.compare = compare      # technique B of the split view (technique A is the scene's)
        self.divider = 0.5          # where the split view divides the window, in window widths
        self.initial_compiler = renderer.compiler   # what r goes back to
        self.initial = scene
        self.last_drawn = scene   # the scene of the last frame drawn: what a refused change goes back to
        self.scene = scene
        self.renderer = renderer
        self.canvas = canvas
        self.orbit = Orbit.from_camera(scene.camera)
        self.light = np.array(scene.light.position, float)
        self.moving_until = 0.0
        self.frame_ms: list[float] = []
        self.screenshot_requests: list[str] = []
        self.screenshot_dir = "."
        device = renderer.gpu.device
        self.context = canvas.get_wgpu_context()
        self.format = self.context.get_preferred_format(renderer.gpu.adapter)
        self.context.configure(device=device, format=self.format)
        self.blitter = Blitter(device, self.format)
        self.split = SplitBlitter(device, self.format) if compare else None
        self.panel: object | None = None   # the imgui parameter panel, when the [gui] extra is there
        self.hud = Hud(device)
        self.show_hud = True
        self.error_mode = False
        self.heat_mode = False
        self.cpu_frame = ImageUpload(device)   # the error view and heat map are made on the CPU
        self.error_summary = ""
        self._hud_ms = (0.0, 0.0)   # (frame time shown, when it was last refreshed)
        self.drag: tuple[str, float, float] | None = None

    # -- state ---------------------------------------------------------------------------------

    def say(self, message: str) -> None:
        """Print one line about a change."""
        print(message, flush=True)

    def _cycle(self, options: tuple | list, current: object, step: int = 1) -> object:
        """The option ``step`` after ``current``; the first one from a value not among them (an OBJ
        mesh, say)."""
        options = list(options)
        if current not in options:
            return options[0]
        return options[(options.index(current) + step) % len(options)]

    def toggle_panel(self) -> None:
        """Open the parameter panel (made on first use), or hide or show it again."""
        from . import panel as panels

        if self.panel is None:
            if not panels.available():
                self.say("panel: needs the [gui] extra (pip install 'relief-wgpu[gui]')")
                return
            self.panel = panels.Panel(self)
        else:
            self.panel.visible = not self.panel.visible
        self.say(f"panel: {'on' if self.panel.visible else 'off'}")

    def set_compare(self, technique: str | None) -> None:
        """Split the window with ``technique`` on the right (None: one technique again)."""
        if technique is not None:
            get_technique(technique)
            if self.split is None:
                self.split = SplitBlitter(self.renderer.gpu.device, self.format)
        self.compare = technique
        self.say(f"split view: {self.scene.technique} | {technique}" if technique else "split view: off")
        self.canvas.request_draw()

    def apply(self, **changes: object) -> None:
        """Change the scene (from the panel), checked as a key press is, and redraw."""
        self._set(**changes)
        self.canvas.request_draw()

    def _set(self, **changes: object) -> None:
        try:
            self.scene = replace(self.scene, **changes).validated()
        except ReliefError as exc:
            self.say(f"refused: {exc}")

    def on_key(self, key: str, modifiers: tuple[str, ...] = ()) -> None:
        """Apply one key press."""
        s = self.scene
        names = [t.name for t in REGISTRY]
        # the techniques on screen: a key that changes either half of the split view applies
        shown = [get_technique(s.technique)] + ([get_technique(self.compare)] if self.compare else [])
        drawn, s_ = " and ".join(t.name for t in shown), "s" if len(shown) == 1 else ""   # "a draws", "a and b draw"
        if key in ("n", "b"):
            self._set(technique=self._cycle(names, s.technique, 1 if key == "n" else -1))
            self.say(f"technique: {self.scene.technique}")
        elif key in ("+", "=", "-") and not any(t.uses("depth_scale") for t in shown):
            self.say(f"depth scale: {drawn} draw{s_} no relief")
        elif key in ("+", "=", "-"):
            value = s.value("depth_scale")
            # from 0, + starts again at a hundredth (a product of 0 stays 0)
            value = value * (0.8 if key == "-" else 1.25) if value > 0 else (0.0 if key == "-" else 0.01)
            self._set(depth_scale=round(min(value, PARAMETERS["depth_scale"].high), 5))
            self.say(f"depth scale: {self.scene.value('depth_scale'):g}")
        elif key in ("]", "[") and not any("steps" in t.parameters for t in shown):
            budget = next((p for t in shown for p in ("iters", "refine") if p in t.parameters), None)
            self.say(f"steps: {drawn} {'has' if s_ else 'have'} no linear search"
                     + (f" (its budget is --{budget}: the panel sets it)" if budget else ""))
        elif key in ("]", "["):
            steps = int(s.value("steps"))
            self._set(**in_order(s, "steps", min(steps * 2, 1024) if key == "]" else max(steps // 2, 1)))
            self.say(f"steps: {self.scene.value('min_steps')}..{self.scene.value('steps')}")
        elif key == "s" and not any(t.uses("shadows") for t in shown):
            self.say(f"shadows: {drawn} draw{s_} no self-shadows")
        elif key == "s":
            self._set(shadows=self._cycle(SHADOW_MODES, s.shadows))
            self.say(f"shadows: {self.scene.shadows}")
        elif key == "m":
            self._set(mesh=self._cycle([m for m in MESH_NAMES if m != "grid"], s.mesh if s.mesh != "grid" else "plane"))
            self.say(f"mesh: {self.scene.mesh}")
        elif key == "t" and s.pattern is None:
            self.say(f"pattern: none to cycle, the maps are {s.material or s.height}'s (start without --height or "
                     "--material to cycle the built-in patterns)")
        elif key == "t":
            self._set(pattern=self._cycle(pattern_names(), s.pattern))
            self.say(f"pattern: {self.scene.pattern}")
        elif key == "e":
            if s.envmap is None:
                self.say("environment: none loaded (start with --envmap sky)")
            else:
                self._set(env=replace(s.env, mode=self._cycle(ENV_MODES, s.env.mode)))
                self.say(f"environment mode: {self.scene.env.mode}")
        elif key == "c":
            self.renderer.compiler = self._cycle(shaders.COMPILERS, self.renderer.compiler)
            self.say(f"compiler: {self.renderer.compiler}")
        elif key in ("ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown"):
            if key in ("ArrowLeft", "ArrowRight"):
                self.turn_light(math.radians(10 if key == "ArrowLeft" else -10))
            else:
                self.light[1] = max(self.light[1] + (0.1 if key == "ArrowUp" else -0.1), 0.05)
            self.say(f"light: {', '.join(f'{v:.2f}' for v in self.light)}")
        elif key == "p":
            stamp = time.strftime("%Y%m%d-%H%M%S")
            path = Path(self.screenshot_dir) / f"relief-wgpu-{stamp}.png"
            taken = 1
            while path.exists() or str(path.resolve()) in self.screenshot_requests:   # two in one second
                taken += 1
                path = Path(self.screenshot_dir) / f"relief-wgpu-{stamp}-{taken}.png"
            self.screenshot_requests.append(str(path.resolve()))
        elif key in ("Escape", "q"):
            self.canvas.close()
            return
        elif key == "g":
            self.toggle_panel()
        elif key == "k":   # the heat map and the error view replace the image: one at a time
            self.heat_mode, self.error_mode = not self.heat_mode, False
            self.say(f"step heat map: {'on' if self.heat_mode else 'off'}")
        elif key == "x":
            self.error_mode, self.heat_mode = not self.error_mode, False
            self.say(f"error view: {'on (uv error against ' + REFERENCE_TECHNIQUE + ')' if self.error_mode else 'off'}")
        elif key == "i":
            self.show_hud = not self.show_hud
            self.say(f"HUD: {'on' if self.show_hud else 'off'}")
        elif key == "r":   # everything a key or a drag changes, as the window opened
            self.scene = self.initial
            self.orbit = Orbit.from_camera(self.initial.camera)
            self.light = np.array(self.initial.light.position, float)
            self.renderer.compiler = self.initial_compiler
            self.divider, self.error_mode, self.heat_mode = 0.5, False, False
            self.say("reset")
        elif key == "h":
            self.say("\n".join(f"  {k:<8} {v}" for k, v in KEYS.items()))
        else:
            return
        self.canvas.request_draw()

    @property
    def frames(self) -> int:
        """Frames drawn so far."""
        return len(self.frame_ms)

    def turn_light(self, angle: float) -> None:
        """Orbit the light about the vertical axis through the origin by ``angle`` radians."""
        x, z = self.light[0], self.light[2]
        c, s = math.cos(angle), math.sin(angle)
        self.light[0], self.light[2] = x * c - z * s, x * s + z * c

    def on_event(self, event: dict) -> None:
        """rendercanvas event handler: keys, drags and the wheel."""
        kind = event["event_type"]   # what the panel takes, ImguiRenderer's handlers stop before here
        if kind == "key_down":
            self.on_key(event["key"], tuple(event.get("modifiers", ())))
        elif kind == "pointer_down":
            button = event.get("button", 1)
            mode = "pan" if button in (2, 3) else ("light" if "Shift" in event.get("modifiers", ()) else "orbit")
            width = max(self.canvas.get_logical_size()[0], 1) if hasattr(self.canvas, "get_logical_size") else 1
            if self.compare and button == 1 and abs(event["x"] - self.divider * width) <= 6:
                mode = "divider"
            self.drag = (mode, event["x"], event["y"])
        elif kind == "pointer_up":
            self.drag = None
        elif kind == "pointer_move" and self.drag:
            mode, x0, y0 = self.drag
            dx, dy = event["x"] - x0, event["y"] - y0
            self.drag = (mode, event["x"], event["y"])
            if mode == "divider":
                width = max(self.canvas.get_logical_size()[0], 1)
                self.divider = min(max(event["x"] / width, 0.0), 1.0)
                self.canvas.request_draw()
                return
            if mode == "orbit":
                self.orbit.yaw -= dx * 0.01
                self.orbit.pitch = min(max(self.orbit.pitch + dy * 0.01, -1.5), 1.5)
            elif mode == "light":
                self.turn_light(-dx * 0.01)
            else:
                camera = self.frame_scene(1, 1).camera   # as orbited now, not as the scene started
                right = np.linalg.inv(camera.view)[:3, 0]
                up = np.linalg.inv(camera.view)[:3, 1]
                self.orbit.target = self.orbit.target + (-dx * right + dy * up) * 0.002 * self.orbit.distance
            self.moving_until = time.perf_counter() + 0.15
            self.canvas.request_draw()
        elif kind == "wheel":
            self.orbit.distance = min(max(self.orbit.distance * (1.1 if event.get("dy", 0) > 0 else 0.9), 0.05), 50)
            self.moving_until = time.perf_counter() + 0.15
            self.canvas.request_draw()

    # -- drawing -------------------------------------------------------------------------------

    def frame_scene(self, width: int, height: int) -> Scene:
        """The scene to draw at this size, with the current camera and light."""
        camera = replace(self.scene.camera, eye=self.orbit.eye(), target=tuple(self.orbit.target), width=width,
                         height=height)
        return replace(self.scene, camera=camera, light=replace(self.scene.light, position=tuple(self.light)))

    def draw(self) -> None:
        """Render one frame offscreen and blit it to the window."""
        device = self.renderer.gpu.device
        width, height = self.canvas.get_physical_size()
        if width < 1 or height < 1:
            return
        moving = time.perf_counter() < self.moving_until
        scale = MOVING_SCALE if moving else 1.0
        w, h = max(int(width * scale), 1), max(int(height * scale), 1)
        start = time.perf_counter()
        try:
            if self.error_mode or self.heat_mode:
                source, commands = self.cpu_frame(self.analysis_image(w, h)), None
            elif self.compare:  # technique A, kept aside, then B into the same target
                target, commands = self.renderer.encode(self.frame_scene(w, h))
                device.queue.submit([commands, self.split.keep_left(target)])
                target, commands = self.renderer.encode(replace(self.frame_scene(w, h), technique=self.compare))
                source = target.color_view
            else:
                target, commands = self.renderer.encode(self.frame_scene(w, h))
                source = target.color_view
        except ReliefError as exc:   # the change that made it: undone, the others kept
            self.say(f"refused: {exc}")
            self.scene = self.last_drawn
            return
        self.last_drawn = self.scene
        overlays = (self.hud.update(self.hud_lines(moving), width, height) if self.show_hud else None,
                    self.panel.overlay() if self.panel is not None else None)
        surface = self.context.get_current_texture().create_view()
        if self.compare and not (self.error_mode or self.heat_mode):
            # the divider in the window's pixels, which the split shader compares, not the (smaller, while
            # moving) frame's
            blit = self.split.encode(source, surface, self.renderer.compiler, self.divider, width, overlays,
                                     self.blitter)
        else:
            blit = self.blitter.encode(source, surface, self.renderer.compiler, overlays)
        device.queue.submit([commands, blit] if commands is not None else [blit])
        device._poll_wait()  # so the title's ms/frame is the frame's own cost
        self.frame_ms.append((time.perf_counter() - start) * 1000)
        requests, self.screenshot_requests = self.screenshot_requests, []   # each tried once, not every frame
        for path in requests:
            try:
                self.save_screenshot(path)
            except ReliefError as exc:
                self.say(f"screenshot refused: {exc}")
        s = self.scene
        ms = self.frame_ms[-1]
        fps = 1000.0 / max(ms, 1e-3)
        self.canvas.set_title(f"relief-wgpu — {s.technique}, depth {s.value('depth_scale'):g}, "
                              f"steps {s.value('steps')}, shadows {s.shadows} — {ms:.1f} ms "
                              f"({fps:.0f} fps){' (moving: half size)' if moving else ''}")
        if moving:
            self.canvas.request_draw()  # refine once the motion stops

    def hud_lines(self, moving: bool) -> list[str]:
        """What the HUD shows: the technique, its parameters, the frame time (refreshed 4 times a second)."""
        s = self.scene
        technique = get_technique(s.technique)
        now = time.perf_counter()
        if self.frame_ms and now - self._hud_ms[1] > 0.25:
            self._hud_ms = (self.frame_ms[-1], now)
        params = ", ".join(f"{name.replace('_', ' ')} {shown_value(s, name)}" for name in technique.parameters)
        title = f"{s.technique} | {self.compare}" if self.compare else s.technique
        lines = [title + (" (moving: half size)" if moving else ""), params,
                 f"mesh {s.mesh}, shadows {s.shadows}, {self.renderer.compiler}",
                 f"{self._hud_ms[0]:.1f} ms/frame" if self.frame_ms else ""]
        if self.error_mode:
            lines.append(self.error_summary)
        return [*lines, "h: keys, i: hide, x: error view"]

    def analysis_image(self, width: int, height: int) -> np.ndarray:
        """The error view (the uv error against the exact reference, rendered twice and read back)
        or the heat map (the per-pixel fetch counts, --aux steps) of the current view."""
        scenes = [self.frame_scene(width, height)]
        if self.compare:   # each half its own technique's, as the split view shows them
            scenes.append(replace(scenes[0], technique=self.compare))
        if self.error_mode:   # one reference render for both halves
            uvs = [self.renderer.render(scene, aux=("uv",)).aux["uv"] for scene in scenes]
            errors = self.renderer.uv_errors(scenes, uvs)
            pictures = [error_image(error) for error in errors]
            summaries = []
            for scene, error in zip(scenes, errors, strict=True):
                mean, p95, disagree = error_stats(error)
                named = f"{scene.technique} " if self.compare else ""
                summaries.append(f"{named}error {mean:.3f} texel mean, p95 {p95:.3f}, hit/miss {disagree:.2%}")
            self.error_summary = " | ".join(summaries)
        else:
            pictures = [heat_image(self.renderer.render(scene, aux=("steps",)).aux["steps"]) for scene in scenes]
        return self.split_image(*pictures) if self.compare else pictures[0]

    def split_image(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        """The split view of two images: ``left`` up to the divider, ``right`` after it, the
        divider's column white, as the window draws it."""
        width = left.shape[1]
        column = divider_column(self.divider, width)
        image = np.where((np.arange(width) > column)[None, :, None], right, left)
        image[:, column] = 255
        return image

    def screenshot_image(self, width: int, height: int) -> np.ndarray:
        """The current view at ``width`` x ``height``, rendered as `render` would (the split view: A
        left of the divider, B right of it, the divider's column white, as in the window; the error
        view or the heat map where one is on)."""
        if self.error_mode or self.heat_mode:
            return self.analysis_image(width, height)
        image = self.renderer.render(self.frame_scene(width, height)).color
        if self.compare:
            right = self.renderer.render(replace(self.frame_scene(width, height), technique=self.compare)).color
            image = self.split_image(image, right)
        return image

    def save_screenshot(self, path: str) -> None:
        """Write the current view at the window's full size."""
        width, height = self.canvas.get_physical_size()
        images.save_png(path, self.screenshot_image(width, height))
        self.say(f"screenshot: {path}")


def divider_column(divider: float, width: int) -> int:
    """The window column the split view's divider (in window widths) is drawn in: one column,
    chosen here for the window and the screenshot alike (a test on uv distances, in float32 on
    the GPU and float64 here, split a tie differently: columns 99 and 100)."""
    return min(max(int(divider * width), 0), max(width - 1, 0))


def shown_value(scene: Scene, name: str) -> str:
    """Parameter ``name`` as the HUD and panel show it: 'auto' where none is given and something
    other than a default decides it (the displacement grid follows the footprint)."""
    return "auto" if scene.automatic(name) else f"{scene.value(name):g}"


class Signals:
    """Ctrl-C and SIGTERM while a window is open: the window closes (which ends the loop, as
    rendercanvas's own handler would stop it) and the signal is remembered, so the command exits
    130 or 143 like every other command. Installed from inside the running loop, over the handler
    rendercanvas puts in place."""

    def __init__(self, canvas: object, loop: object) -> None:
        self.canvas = canvas
        self.loop = loop
        self.received: int | None = None
        self.installed = False

    def install(self) -> None:
        """Take over SIGINT and SIGTERM (once)."""
        if self.installed:
            return
        self.installed = True
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

    def _on_signal(self, sig: int, frame: object) -> None:
        self.received = sig
        self.loop.call_soon(self.canvas.close)  # on the loop, between frames: not inside a draw

    @property
    def status(self) -> int | None:
        """The exit status a signal asks for (None: no signal came)."""
        return None if self.received is None else 128 + self.received


def run(scene: Scene, renderer: Renderer, frames: int | None = None, screenshot: str | None = None,
        keys: list[str] | None = None, screenshot_dir: str = ".", compare: str | None = None,
        panel: bool = True) -> int:
    """Open the window and run until it is closed (or for ``frames`` frames; with ``screenshot``
    alone, one); returns the exit status (130 after Ctrl-C, 143 after SIGTERM)."""
    if screenshot:
        images.check_png_output(screenshot, "--screenshot")
        frames = frames or 1
    if frames is not None and keys:   # one key a frame: every key is applied before the last frame
        frames = max(frames, len(keys))
    if not Path(screenshot_dir).is_dir():
        raise ReliefError(f"--screenshot-dir {screenshot_dir!r} is not a folder: make it first")
    canvas, loop = open_window(scene.camera.width, scene.camera.height, continuous=bool(frames))
    viewer = Viewer(scene, renderer, canvas, compare)
    viewer.screenshot_dir = screenshot_dir
    if panel:
        from . import panel as panels

        if panels.available():
            viewer.toggle_panel()
    canvas.add_event_handler(viewer.on_event, "key_down", "pointer_down", "pointer_up", "pointer_move", "wheel")
    pending = list(keys or [])
    saved: list[str] = []
    refused: list[ReliefError] = []
    ended: list[bool] = []
    signals = Signals(canvas, loop)

    def draw() -> None:
        if ended:   # the last frame is drawn; the window is closing
            return
        if not signals.installed:
            signals.install()
            print("relief-wgpu view: window open (Esc or q closes it, h lists the keys)", flush=True)
        if pending:
            viewer.on_key(pending.pop(0))
            if canvas.get_closed():   # a scripted q or Escape: no frame into a window that has gone
                return
        viewer.draw()
        if frames is not None and viewer.frames >= frames:
            ended.append(True)   # once: a screenshot the renderer refuses is not tried again each frame
            if screenshot:
                try:
                    viewer.save_screenshot(screenshot)
                    saved.append(screenshot)
                except ReliefError as exc:
                    refused.append(exc)
            canvas.close()

    canvas.request_draw(draw)
    loop.run()
    steady = viewer.frame_ms[2:] or viewer.frame_ms  # the first frames pay for shader compilation
    median = float(np.median(steady)) if steady else float("nan")
    print(f"relief-wgpu view: {viewer.frames} frames, median {median:.1f} ms/frame ({1000 / median:.1f} fps)")
    if signals.status is not None:
        print(f"relief-wgpu view: {'interrupted' if signals.received == signal.SIGINT else 'terminated'}",
              file=sys.stderr)
        return signals.status
    if refused:
        raise ReliefError(f"--screenshot {screenshot}: {refused[0]}")
    if screenshot and not saved:
        raise ReliefError(f"--screenshot {screenshot}: the window closed after {viewer.frames} of {frames} frames "
                          "(a scripted q or Escape): nothing was written")
    return 0


