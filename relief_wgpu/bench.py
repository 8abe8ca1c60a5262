"""Timing: medians of repeated GPU frames, and the trivial full-screen shader as the floor.

Frames are timed as the viewer and plain renders draw them: colour and depth, no aux targets.

Frames are timed from encode to GPU completion (no readback), after warm-up frames that
absorb lavapipe's deferred shader JIT. Compare numbers only within one run: the machine is
shared and noisy, so every figure is also reported as a ratio to the floor of the same run.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

from . import shaders
from .gpu import DEPTH_FORMAT, color_formats
from .renderer import BACKGROUND, Renderer, Scene, aux_defines


def wait_for_gpu(device: object) -> None:
    """Block until the queue is idle."""
    # queue.on_submitted_work_done_sync is broken in wgpu-py 0.32 with wgpu-native 29; a
    # blocking device poll waits for the same thing.
    device._poll_wait()


def median_ms(frame: Callable[[], None], device: object, repeats: int = 11, warmup: int = 2) -> float:
    """Median wall time in ms of ``frame()`` followed by a GPU wait."""
    for _ in range(warmup):
        frame()
        wait_for_gpu(device)
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        frame()
        wait_for_gpu(device)
        samples.append((time.perf_counter() - start) * 1000.0)
    return statistics.median(samples)


def alternated_medians(measures: dict[str, Callable[[], float]], rounds: int) -> dict[str, float]:
    """Each measurement's median over ``rounds`` rounds, the measurements taken in turn within a
    round, so load on a shared machine falls on all of them alike."""
    samples: dict[str, list[float]] = {name: [] for name in measures}
    for _ in range(rounds):
        for name, measure in measures.items():
            samples[name].append(measure())
    return {name: statistics.median(values) for name, values in samples.items()}


def scene_ms(renderer: Renderer, scene: Scene, repeats: int = 11) -> float:
    """Median ms per frame of ``scene`` (uniform writes + draw, waited for)."""
    queue = renderer.gpu.device.queue

    def frame() -> None:
        _, commands = renderer.encode(scene)
        queue.submit([commands])

    return median_ms(frame, renderer.gpu.device, repeats)


class Floor:
    """The trivial full-screen shader, drawn into the same targets as every technique."""

    def __init__(self, renderer: Renderer) -> None:
        device = renderer.gpu.device
        compiler = renderer.compiler
        self.renderer = renderer
        modules = [shaders.create_module(device, shaders.preprocess(f, aux_defines(False)), compiler)
                   for f in ("bench/fullscreen.vert", "bench/floor.frag")]

        self.pipeline = device.create_render_pipeline(
            label="floor",
            layout=device.create_pipeline_layout(bind_group_layouts=[]),
            vertex={"module": modules[0], "entry_point": "main", "buffers": []},
            primitive={"topology": "triangle-list"},
            depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": True, "depth_compare": "less"},
            fragment={"module": modules[1], "entry_point": "main",
                      "targets": [{"format": f} for f in color_formats(False)]},
        )

    def ms(self, width: int, height: int, repeats: int = 11) -> float:
        """Median ms per full-screen frame at ``width`` x ``height``."""
        device = self.renderer.gpu.device
        target = self.renderer.target(width, height, aux=False)

        def frame() -> None:
            encoder = device.create_command_encoder()
            rpass = encoder.begin_render_pass(
                color_attachments=target.color_attachments(BACKGROUND),
                depth_stencil_attachment=target.depth_attachment(),
            )
            rpass.set_pipeline(self.pipeline)
            rpass.draw(3)
            rpass.end()
            device.queue.submit([encoder.finish()])

        return median_ms(frame, device, repeats)


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats in both cost and error (lower is better), by cost."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def pareto_plot(rows: list[dict], path: str, title: str) -> None:
    """Cost (ms/frame, x floor) against mean uv error, the Pareto front drawn; needs matplotlib."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import images

    rows = [r for r in rows if r["mean_texels"] == r["mean_texels"]]  # drop NaN errors
    fig, ax = plt.subplots(figsize=(8, 5.5), dpi=110)
    xs = [r["ms"] for r in rows]
    ys = [max(r["mean_texels"], 1e-4) for r in rows]
    ax.scatter(xs, ys, color="#c0504d")
    for r, x, y in zip(rows, xs, ys, strict=True):
        ax.annotate(r["technique"], (x, y), textcoords="offset points", xytext=(4, 3), fontsize=8)
    front = pareto_front(list(zip(xs, ys, strict=True)))
    ax.plot([xs[i] for i in front], [ys[i] for i in front], color="#4f81bd", linewidth=1, label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("ms / frame (median)")
    ax.set_ylabel("mean uv error, texels (floored at 1e-4)")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", bbox_inches="tight")
    plt.close(fig)
    import imageio.v3 as iio

    images.save_png(path, iio.imread(buffer.getvalue()))
