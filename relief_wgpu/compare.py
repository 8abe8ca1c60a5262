"""The survey's side-by-side figure: every technique on one scene at a grazing view, labelled."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from .bench import scene_ms
from .camera import Camera
from .font import GLYPH_H, draw_text
from .progress import Progress
from .renderer import Renderer, Scene

GRAZING_EYE = (0.25, 0.32, 0.85)
GRAZING_TARGET = (0.0, -0.04, -0.05)
LABEL_SCALE = 2
LABEL_HEIGHT = 2 * (GLYPH_H * LABEL_SCALE + 4)


def compare_grid(renderer: Renderer, techniques: Sequence[str], base: Scene, size: int = 256,
                 columns: int | None = None, repeats: int = 5) -> tuple[np.ndarray, dict[str, float]]:
    """The labelled grid (sRGB uint8) and each technique's ms/frame, in the given order."""
    camera = Camera(eye=base.camera.eye, target=base.camera.target, fov=base.camera.fov, width=size, height=size)
    columns = columns or min(len(techniques), max(1, math.ceil(math.sqrt(len(techniques)))))
    rows = math.ceil(len(techniques) / columns)
    cell_h = size + LABEL_HEIGHT
    grid = np.full((rows * cell_h, columns * size, 3), 18, np.uint8)
    timings: dict[str, float] = {}
    progress = Progress(len(techniques), "tiles")
    for k, name in enumerate(techniques):
        scene = replace(base, technique=name, camera=camera)
        image = renderer.render(scene).color[..., :3]
        timings[name] = scene_ms(renderer, scene, repeats=repeats)
        r, c = divmod(k, columns)
        y, x = r * cell_h, c * size
        grid[y : y + size, x : x + size] = image
        draw_text(grid, name, x + 4, y + size + 3, (235, 235, 235), LABEL_SCALE)
        draw_text(grid, f"{timings[name]:.1f} ms", x + 4, y + size + 6 + GLYPH_H * LABEL_SCALE, (160, 200, 255),
                  LABEL_SCALE)
        progress.step(name)
    return grid, timings
