"""The dynamic cube map demo: a mirror ball over a relief-mapped floor, reflecting that floor.

The floor is rendered into the six faces of a cube from the ball's centre
(:meth:`Renderer.capture_cube`), the faces become an environment map, and the ball reflects it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .camera import Camera
from .environment import EnvironmentParams
from .renderer import Renderer, Scene

PROBE_NAME = "dynamic probe"
BALL_CENTRE = (0.0, 0.35, 0.0)
BALL_RADIUS = 0.3  # the unit-diameter sphere mesh scaled by 0.6


def demo_camera(size: int) -> Camera:
    """The demo's view."""
    return Camera(eye=(0.0, 0.7, 1.5), target=(0.0, 0.25, 0.0), width=size, height=size)


def mirror_ball(renderer: Renderer, technique: str = "relief", size: int = 320, cube_size: int = 128,
                envmap: str = "sky") -> np.ndarray:
    """The demo image (H, W, 4) sRGB: a mirror ball reflecting a tiled relief floor."""
    camera = demo_camera(size)
    centre = BALL_CENTRE
    floor = Scene(technique=technique, pattern="bricks", envmap=envmap, scale=3.0, tiling=4.0, shadows="soft",
                  camera=camera)
    renderer.set_environment(PROBE_NAME, renderer.capture_cube([floor], probe=centre, size=cube_size))
    ball = Scene(technique="texture", mesh="sphere", pattern="flat", envmap=PROBE_NAME,
                 env=EnvironmentParams(mode="reflect", skybox=False), position=centre, scale=2 * BALL_RADIUS)
    return renderer.render([floor, replace(ball, camera=camera)]).color
