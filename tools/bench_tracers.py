"""Frame time of the exact tracers against relief, at three view angles: alternated medians (each
round measures every technique in turn, so the machine's load falls on all alike).

    python tools/bench_tracers.py [--size 512] [--rounds 5] [--techniques relief,linear_safe,...]
"""

from __future__ import annotations

import argparse

from relief_wgpu.accuracy import VIEW_ANGLES, view_camera
from relief_wgpu.bench import alternated_medians, scene_ms
from relief_wgpu.renderer import Renderer, Scene

DEFAULT = "relief,relief_exact,linear_safe,cone,maxmip"


def main() -> None:
    """Print ms per frame and the ratio to the first technique, per angle."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--techniques", default=DEFAULT)
    args = parser.parse_args()
    names = args.techniques.split(",")
    renderer = Renderer()
    print(f"{renderer.gpu.name}; {args.size}², bricks, alternated medians of {args.rounds} rounds; ms and x {names[0]}")
    print("angle  " + "  ".join(f"{n:>12}" for n in names))
    for angle in VIEW_ANGLES:
        camera = view_camera(angle, args.size)
        ms = alternated_medians({n: (lambda n=n, c=camera: scene_ms(renderer, Scene(technique=n, camera=c)))
                                 for n in names}, args.rounds)
        print(f"{angle:4.0f}°  " + "  ".join(f"{ms[n]:6.2f} {ms[n] / ms[names[0]]:4.2f}x" for n in names))


if __name__ == "__main__":
    main()
