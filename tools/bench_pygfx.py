"""A normal-mapped sphere, relief-wgpu against pygfx, in one run (frame rate ratio).

pygfx is not a dependency: give the Python of a venv that has it (``python3 -m venv /tmp/pgv &&
/tmp/pgv/bin/pip install pygfx``). Both draw a 64x32 sphere, normal-mapped with the bricks
pattern's albedo and normal map, lit by one point light, at --size², and read the frame back
(pygfx: ``canvas.draw()`` of an offscreen canvas, at pixel ratio 1 without its post-process
anti-aliasing, which by default render 4x the pixels and filter them; here: ``Renderer.render``).
Rounds alternate between the two so machine load falls on both alike.

    .venv/bin/python tools/bench_pygfx.py --pygfx-python /tmp/pgv/bin/python
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

PYGFX_SCRIPT = r'''
import json, sys, time, statistics
import numpy as np
import pygfx as gfx
from rendercanvas.offscreen import RenderCanvas
size, repeats, maps = int(sys.argv[1]), int(sys.argv[2]), np.load(sys.argv[3])
canvas = RenderCanvas(size=(size, size), pixel_ratio=1)
renderer = gfx.WgpuRenderer(canvas, pixel_ratio=1, ppaa="none")  # one sample per pixel, as here
scene = gfx.Scene()
albedo = gfx.Texture(maps["albedo"], dim=2)
normal = gfx.Texture(maps["normal"], dim=2)
material = gfx.MeshPhongMaterial(map=albedo)
material.normal_map = normal  # a property, not a constructor argument, in pygfx 0.17
sphere = gfx.Mesh(gfx.sphere_geometry(0.5, 64, 32), material)
scene.add(sphere, gfx.AmbientLight(0.3))
light = gfx.PointLight(intensity=2.0)
light.local.position = (0.6, 1.6, 0.9)
scene.add(light)
camera = gfx.PerspectiveCamera(45, 1)
camera.local.position = (0.0, 0.0, 3.0)
camera.look_at((0, 0, 0))
canvas.request_draw(lambda: renderer.render(scene, camera))
image = np.asarray(canvas.draw())
times = []
for _ in range(repeats):
    start = time.perf_counter()
    np.asarray(canvas.draw())
    times.append((time.perf_counter() - start) * 1000)
print(json.dumps({"ms": statistics.median(times), "shape": list(image.shape), "mean": float(image.mean())}))
'''


def tangent_normal_map(height: np.ndarray, depth_scale: float = 0.08) -> np.ndarray:
    """The renderer's own normal map of ``height`` (precompute.normal_map_reference), as RGBA8."""
    from relief_wgpu.precompute import normal_map_reference

    return np.round(normal_map_reference(height, depth_scale, wrap=True) * 255).astype(np.uint8)


def ours(size: int, repeats: int) -> float:
    """Median ms/frame (render + readback) of relief-wgpu's normal-mapped sphere."""
    from relief_wgpu import Camera, Renderer, Scene
    from relief_wgpu.bench import median_ms

    renderer = Renderer()
    scene = Scene(technique="normal", mesh="sphere", camera=Camera(eye=(0.0, 0.0, 3.0), width=size, height=size))
    return median_ms(lambda: renderer.render(scene), renderer.gpu.device, repeats, warmup=1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pygfx-python", required=True, help="the Python of a venv with pygfx installed")
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--repeats", type=int, default=31)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    from relief_wgpu.bench import alternated_medians
    from relief_wgpu.patterns import make_pattern

    pattern = make_pattern("bricks", 256)
    with tempfile.TemporaryDirectory() as tmp:
        maps = Path(tmp) / "maps.npz"
        np.savez(maps, albedo=pattern.albedo, normal=tangent_normal_map(pattern.height))
        script = Path(tmp) / "pygfx_sphere.py"
        script.write_text(PYGFX_SCRIPT)

        def pygfx_ms() -> float:
            proc = subprocess.run([args.pygfx_python, str(script), str(args.size), str(args.repeats), str(maps)],
                                  capture_output=True, text=True, timeout=600)
            if proc.returncode != 0:
                sys.exit(f"pygfx run failed:\n{proc.stderr[-2000:]}")
            return json.loads(proc.stdout.strip().splitlines()[-1])["ms"]

        medians = alternated_medians({"ours": lambda: ours(args.size, args.repeats), "pygfx": pygfx_ms}, args.rounds)
    a, b = medians["ours"], medians["pygfx"]
    print(f"normal-mapped sphere, {args.size}², render + readback, median of {args.rounds} rounds x {args.repeats}")
    print(f"relief-wgpu {a:7.2f} ms/frame ({1000 / a:6.1f} fps)")
    print(f"pygfx       {b:7.2f} ms/frame ({1000 / b:6.1f} fps)")
    print(f"frame rate ratio relief-wgpu / pygfx: {b / a:.2f}x")


if __name__ == "__main__":
    main()
