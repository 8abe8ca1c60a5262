"""Iteration heat maps (``--aux steps``) of several techniques side by side, as Risser et al. show.

    .venv/bin/python tools/heatmap.py -o out/heatmap.png [--techniques linear,cone,maxmip] [--size 256]

Black = 0 height fetches, white = the 99th percentile of all counts in the figure (printed),
through a black-purple-red-orange-white ramp; background pixels are dark blue. One shared
scale, so tiles compare; the few grazing pixels above it saturate.
"""

from __future__ import annotations

import argparse

import numpy as np

from relief_wgpu import images
from relief_wgpu.camera import Camera
from relief_wgpu.error_view import ramp_at
from relief_wgpu.renderer import Renderer, Scene

RAMP = np.array([[0, 0, 0], [90, 20, 120], [200, 60, 60], [250, 170, 40], [255, 255, 255]], float)


def colour(steps: np.ndarray, top: float) -> np.ndarray:
    """Map fetch counts to RGB with RAMP; NaN (no hit) becomes the background colour."""
    rgb = ramp_at(np.nan_to_num(steps, nan=0.0) / max(top, 1.0), RAMP)
    rgb[np.isnan(steps)] = (10, 14, 30)
    return rgb


def main() -> None:
    """Render and write the figure."""
    parser = argparse.ArgumentParser()
    parser.add_argument("-o", "--output", default="out/heatmap.png")
    parser.add_argument("--techniques", default="linear,cone,maxmip")
    parser.add_argument("--pattern", default="bricks")
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--eye", default="0,0.5,1.0")
    args = parser.parse_args()
    images.check_writable(args.output)
    eye = tuple(float(v) for v in args.eye.split(","))
    renderer = Renderer()
    camera = Camera(eye=eye, width=args.size, height=args.size)
    steps = {}
    for name in args.techniques.split(","):
        result = renderer.render(Scene(technique=name, pattern=args.pattern, camera=camera), aux=("steps",))
        steps[name] = result.aux["steps"]
    top = float(np.nanpercentile(np.concatenate([s.ravel() for s in steps.values()]), 99))
    tiles = [colour(s, top) for s in steps.values()]
    images.save_png(args.output, np.concatenate(tiles, axis=1))
    for name, s in steps.items():
        print(f"{name:<10} mean {np.nanmean(s):6.1f}  max {np.nanmax(s):5.0f} fetches")
    print(f"{args.output}: white = {top:.0f} fetches")


if __name__ == "__main__":
    main()
