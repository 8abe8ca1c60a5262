"""The table of docs/web.md: every technique in the exported page (headless Chromium, SwiftShader)
against `relief-wgpu render` (lavapipe), image difference and ms per frame, one run.

    python tools/web_compare.py [--size 256] [--frames 11]
"""

from __future__ import annotations

import argparse
import tempfile

import numpy as np

from relief_wgpu import Camera, Renderer, Scene
from relief_wgpu.bench import scene_ms
from relief_wgpu.glsl_command import ProgramArgs
from relief_wgpu.program import run_program
from relief_wgpu.shaders import glsl_root
from relief_wgpu.techniques import REGISTRY
from relief_wgpu.web_check import open_page, page_image, page_ms
from relief_wgpu.web_export import export_web


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--frames", type=int, default=11)
    args = parser.parse_args()
    renderer = Renderer()
    camera = Camera(width=args.size, height=args.size)
    with tempfile.TemporaryDirectory() as tmp:
        export_web(tmp, Scene(camera=camera), renderer=renderer)
        with open_page(tmp) as page:
            adapter = page.evaluate("window.relief.adapter")
            print(f"page: Chromium WebGPU on {adapter['vendor']} {adapter['architecture']}; render: "
                  f"{renderer.gpu.name}; {args.size}x{args.size}, bricks, default camera, "
                  f"median of {args.frames} frames")
            print("| technique | mean diff | max diff | p99 diff | page ms/frame | render ms/frame |")
            print("|---|---:|---:|---:|---:|---:|")
            for technique in REGISTRY:
                scene = Scene(technique=technique.name, camera=camera)
                web = page_image(page, technique.name)[..., :3].astype(int)
                ours = renderer.render(scene).color[..., :3].astype(int)
                d = np.abs(web - ours)
                page_time = page_ms(page, technique.name, args.frames)
                render_time = scene_ms(renderer, scene, args.frames)
                print(f"| `{technique.name}` | {d.mean():.3f} | {d.max()} | {np.percentile(d.max(-1), 99):.0f} | "
                      f"{page_time:.1f} | {render_time:.1f} |")
        for slide in ("basic", "bump", "reflect", "skybox"):   # the course programs, as `relief-wgpu course` has them
            vertex, fragment = (glsl_root() / "course" / f"{slide}.{stage}" for stage in ("vert", "frag"))
            export_web(tmp, Scene(camera=camera), ["texture"], renderer=renderer,
                       program=ProgramArgs(vertex, fragment))
            with open_page(tmp) as page:
                name = page.evaluate("window.relief.manifest.program.name")
                web = page_image(page, name)[..., :3].astype(int)
                page_time = page_ms(page, name, args.frames)
            ours = run_program(vertex, fragment, camera=camera).color[..., :3].astype(int)
            d = np.abs(web - ours)
            print(f"| course `{slide}` (program) | {d.mean():.3f} | {d.max()} | {np.percentile(d.max(-1), 99):.0f} | "
                  f"{page_time:.1f} | - |")


if __name__ == "__main__":
    main()
