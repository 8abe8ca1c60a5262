"""The viewer's parameter panel: Dear ImGui through wgpu-py's own integration
(``wgpu.utils.imgui.ImguiRenderer``, imgui-bundle), the optional ``[gui]`` extra.

The panel reads the registry: the technique list, and for the current technique a slider per
registered parameter over its registered range; then mesh, pattern, shadows, the light and the
field of view; a second technique for the split view; an environment map (sky, faces, a folder,
an image) and its mode; a height map file or material set to load; the step heat map, error view
and HUD toggles; a graph of the last frame times. Every change goes through the viewer, so it is
checked as a key press is. Without imgui-bundle the viewer works
with keys and the HUD alone (``available()`` says which).
"""

from __future__ import annotations

import functools
import math
import os
from dataclasses import replace

import numpy as np

from .mesh import MESH_NAMES
from .patterns import pattern_names
from .renderer import in_order
from .techniques import PARAMETERS, REGISTRY, get_technique

WIDTH = 260


@functools.cache
def available() -> bool:
    """Whether imgui-bundle (the [gui] extra) can be imported (tried once per process)."""
    # imgui-bundle points PYGLFW_LIBRARY at its own libglfw when imported; the window's glfw is
    # loaded by then, and child processes must not inherit it (theirs crash on exit with it).
    previous = os.environ.get("PYGLFW_LIBRARY")
    try:
        import imgui_bundle  # noqa: F401
        from wgpu.utils.imgui import ImguiRenderer  # noqa: F401
    except Exception:  # not installed, or its native library cannot load
        return False
    finally:
        if previous is None:
            os.environ.pop("PYGLFW_LIBRARY", None)
        else:
            os.environ["PYGLFW_LIBRARY"] = previous
    return True


class Panel:
    """The panel of one viewer window (its widgets' rectangles kept for tests and tools)."""

    def __init__(self, viewer: object) -> None:
        from wgpu.utils.imgui import ImguiRenderer

        self.viewer = viewer
        self.imgui = ImguiRenderer(viewer.renderer.gpu.device, viewer.canvas, render_target_format=viewer.format)
        self._visible = True
        self.rects: dict[str, tuple[float, float, float, float]] = {}   # widget -> (x0, y0, x1, y1)
        # The panel is drawn into a texture of its own size, again only after input (and the few
        # frames imgui takes to settle) or four times a second for the graph; each frame blends that.
        self.texture: object | None = None
        self.view: object | None = None
        self.busy_frames = 3
        self.drawn_at = 0.0
        self.height_file = viewer.scene.height or ""
        self.material = viewer.scene.material or ""
        self.envmap = viewer.scene.envmap or "sky"
        # Before ImguiRenderer's own handlers (order -99), which stop the events ImGui captures: the
        # panel must see those too, to draw the frames in which ImGui takes them.
        viewer.canvas.add_event_handler(self._on_input, "pointer_move", "pointer_down", "pointer_up", "wheel",
                                        "key_down", "key_up", "char", order=-100)

    @property
    def visible(self) -> bool:
        """Whether the panel is drawn over the window (the viewer's 'g' key)."""
        return self._visible

    @visible.setter
    def visible(self, on: bool) -> None:
        self._visible = on
        if not on:
            # ImGui decides what it captures in the frames it draws, and a hidden panel draws none:
            # its last frame's flags would go on taking drags and keys where the panel was.
            io = self.imgui.backend.io
            io.want_capture_mouse = io.want_capture_keyboard = io.want_text_input = False

    def _on_input(self, event: dict) -> None:
        # ImGui sees input only in a frame it draws; the viewer's canvas draws on demand.
        self.busy_frames = 3
        self.viewer.canvas.request_draw()

    def _remember(self, name: str, framed: bool = True) -> None:
        """Keep the last widget's rectangle: its frame (the slider or box, without the label)."""
        from imgui_bundle import imgui

        lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        right = lo.x + imgui.calc_item_width() if framed else hi.x
        self.rects[name] = (lo.x, lo.y, min(right, hi.x), hi.y)

    def build(self) -> None:
        """The widgets of one frame (called by ImguiRenderer.render)."""
        from imgui_bundle import imgui

        v = self.viewer
        width, height = v.canvas.get_logical_size()
        imgui.set_next_window_pos(imgui.ImVec2(max(width - WIDTH, 0), 0), imgui.Cond_.always)
        imgui.set_next_window_size(imgui.ImVec2(WIDTH, height), imgui.Cond_.always)
        imgui.begin("relief-wgpu", None, imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_move)
        imgui.push_item_width(WIDTH - 110)   # room for the labels
        s = v.scene
        names = [t.name for t in REGISTRY]
        changed, index = imgui.combo("technique", names.index(s.technique), names)
        self._remember("technique")
        if changed:
            v.apply(technique=names[index])
        for name in get_technique(v.scene.technique).parameters:
            p = PARAMETERS[name]
            value = v.scene.value(name)
            label = name.replace("_", " ") + (" (auto)" if v.scene.automatic(name) else "")
            if p.integer:
                changed, new = imgui.slider_int(label, int(value), int(p.low), int(p.high))
            else:
                changed, new = imgui.slider_float(label, float(value), float(p.low), float(p.high))
            self._remember(name)
            if changed:
                v.apply(**in_order(v.scene, name, new))
        meshes = [m for m in MESH_NAMES if m != "grid"]
        if v.scene.mesh in meshes:
            changed, index = imgui.combo("mesh", meshes.index(v.scene.mesh), meshes)
            if changed:
                v.apply(mesh=meshes[index])
        if v.scene.pattern is not None:
            patterns = pattern_names()
            changed, index = imgui.combo("pattern", patterns.index(v.scene.pattern), patterns)
            if changed:
                v.apply(pattern=patterns[index])
        from .material import SHADOW_MODES

        changed, index = imgui.combo("shadows", SHADOW_MODES.index(v.scene.shadows), list(SHADOW_MODES))
        if changed:
            v.apply(shadows=SHADOW_MODES[index])
        old = math.degrees(math.atan2(v.light[2], v.light[0]))
        changed, angle = imgui.slider_float("light angle", old, -180.0, 180.0, "%.0f deg")
        if changed:
            v.turn_light(math.radians(angle - old))
        changed, fov = imgui.slider_float("fov", float(v.scene.camera.fov), 10.0, 120.0, "%.0f deg")
        if changed:
            v.apply(camera=replace(v.scene.camera, fov=fov))
        choices = ["(none)", *names]
        current = choices.index(v.compare) if v.compare in choices else 0
        changed, index = imgui.combo("compare", current, choices)
        self._remember("compare")
        if changed:
            v.set_compare(None if index == 0 else choices[index])
        changed, self.envmap = imgui.input_text("environment map", self.envmap)
        if imgui.button("load environment"):
            v.apply(envmap=self.envmap or None)
        if v.scene.envmap is not None:
            from .environment import ENV_MODES

            changed, index = imgui.combo("environment", ENV_MODES.index(v.scene.env.mode), list(ENV_MODES))
            if changed:
                v.apply(env=replace(v.scene.env, mode=ENV_MODES[index]))
        changed, self.height_file = imgui.input_text("height file", self.height_file)
        if imgui.button("load height"):
            v.apply(height=self.height_file or None, pattern=None if self.height_file else "bricks", material=None,
                    normal_convention=None)
        changed, self.material = imgui.input_text("material", self.material)
        if imgui.button("load material"):
            v.apply(material=self.material or None, height=None, albedo=None,
                    pattern=None if self.material else "bricks")
        changed, _ = imgui.checkbox("step heat map (k)", v.heat_mode)
        if changed:
            v.on_key("k")
        changed, _ = imgui.checkbox("error view (x)", v.error_mode)
        self._remember("error view", framed=False)
        if changed:
            v.on_key("x")
        changed, _ = imgui.checkbox("HUD (i)", v.show_hud)
        if changed:
            v.on_key("i")
        times = np.asarray(v.frame_ms[-120:] or [0.0], np.float32)
        imgui.plot_lines("ms/frame", times, 0, f"{times[-1]:.1f} ms", 0.0, float(max(times.max(), 1.0)),
                         imgui.ImVec2(0, 60))
        imgui.pop_item_width()
        imgui.end()

    def overlay(self) -> tuple[object, int, int, int, int] | None:
        """(texture view, x, y, width, height) of the panel for the viewer to blend over the window,
        drawn again when input came or a quarter second passed; None when hidden."""
        import time

        if not self.visible:
            return None
        width, height = (int(v) for v in self.viewer.canvas.get_physical_size())
        panel_w = min(WIDTH, width)
        size = (panel_w, height, 1)
        if self.texture is None or tuple(self.texture.size) != size:
            import wgpu

            self.texture = self.viewer.renderer.gpu.device.create_texture(
                size=size, format=self.viewer.format,
                usage=wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.TEXTURE_BINDING
                | wgpu.TextureUsage.COPY_SRC)
            self.view = self.texture.create_view()
            self.busy_frames = max(self.busy_frames, 1)
        now = time.perf_counter()
        if self.busy_frames > 0 or now - self.drawn_at > 0.25:
            self._draw(width - panel_w, panel_w, height)
            self.busy_frames = max(self.busy_frames - 1, 0)
            self.drawn_at = now
        return self.view, width - panel_w, 0, panel_w, height

    def image(self) -> np.ndarray | None:
        """The panel as the window last blended it, (H, W, 4) uint8 RGBA (None before its first frame)."""
        from .gpu import read_texture

        if self.texture is None:
            return None
        pixels = read_texture(self.viewer.renderer.gpu.device, self.texture, 4, np.uint8)
        return pixels[..., [2, 1, 0, 3]] if str(self.viewer.format).startswith("bgra") else pixels

    def _draw(self, x: int, width: int, height: int) -> None:
        """One imgui frame into the panel's texture: the window's region from x, width wide."""
        from imgui_bundle import imgui

        backend = self.imgui.backend
        imgui.set_current_context(self.imgui.imgui_context)
        backend.io.display_framebuffer_scale = (1.0, 1.0)
        backend.io.display_size = self.viewer.canvas.get_logical_size()
        imgui.new_frame()
        try:
            self.build()
        finally:
            imgui.render()
        draw_data = imgui.get_draw_data()
        draw_data.display_pos = imgui.ImVec2(x, 0)        # the panel's region becomes the whole texture
        draw_data.display_size = imgui.ImVec2(width, height)
        device = self.viewer.renderer.gpu.device
        encoder = device.create_command_encoder()
        rpass = encoder.begin_render_pass(color_attachments=[{
            "view": self.view, "clear_value": (0, 0, 0, 0), "load_op": "clear", "store_op": "store"}])
        backend.render(draw_data, rpass)
        rpass.end()
        device.queue.submit([encoder.finish()])
