"""ms/frame of the shading techniques at 512², beside the trivial full-screen floor.

    .venv/bin/python tools/bench_shading.py [--size 512] [--rounds 3] [--techniques texture,bump,...]

Each figure is the median over rounds of per-round medians (11 timed frames after warm-up);
the floor is measured in every round, interleaved with the techniques, so drift hits both.
"""

from __future__ import annotations

import argparse

from relief_wgpu.bench import Floor, alternated_medians, scene_ms
from relief_wgpu.camera import Camera
from relief_wgpu.renderer import Renderer, Scene

DEFAULT = "texture,bump,normal,offset,displacement"


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--techniques", default=DEFAULT)
    args = parser.parse_args()
    renderer = Renderer()
    floor = Floor(renderer)
    names = args.techniques.split(",")
    camera = Camera(width=args.size, height=args.size)
    measures = {"floor": lambda: floor.ms(args.size, args.size)}
    measures.update({name: (lambda name=name: scene_ms(renderer, Scene(technique=name, camera=camera)))
                     for name in names})
    medians = alternated_medians(measures, args.rounds)
    base = medians["floor"]
    print(f"{renderer.gpu.name}, {args.size}x{args.size}, median of {args.rounds} rounds x 11 frames")
    print(f"{'technique':<14}{'ms/frame':>10}{'x floor':>10}")
    for name, ms in medians.items():
        print(f"{name:<14}{ms:>10.2f}{ms / base:>10.2f}")


if __name__ == "__main__":
    main()
