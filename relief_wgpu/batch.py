"""``relief-wgpu batch JOB.toml``: scenes × techniques × views to PNG (and aux npz), turntables.

A job file (TOML, read with the standard library)::

    [output]
    dir = "out/batch"                         # created if missing
    name = "{scene}-{technique}-{view:03d}"   # file name template (without .png)
    size = 256                                # or "320x240"
    aux = ["uv", "depth"]                     # optional: NAME.npz beside each PNG
    gif = true                                # optional: one turntable GIF per scene x technique
    mp4 = false                               # optional: the same as MP4 (needs imageio-ffmpeg)

    [[scene]]                                 # one or more; any `render` scene option
    name = "bricks"
    pattern = "bricks"
    depth_scale = 0.08

    [views]                                   # explicit eyes, or an orbit, or both
    eyes = [[0.0, 0.9, 1.1]]
    orbit = { count = 8, radius = 1.3, height = 0.9 }
    target = [0.0, 0.0, 0.0]

    techniques = ["relief", "cone"]           # top level; default: the whole registry

One Renderer serves the whole job, so the device, shaders, pipelines and maps are made once.
Rendering and readback run on the calling thread while PNG encoding runs on worker threads.
Every output is written atomically; ``--resume`` skips outputs that exist; a failing item is
reported at the end and makes the exit status 1 without stopping the others.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from . import images
from .camera import Camera, parse_size
from .errors import ParameterError, ReliefError
from .material import Light
from .renderer import Renderer, Scene, check_aux
from .techniques import REGISTRY, get_technique

SCENE_KEYS = {"name", "pattern", "height", "albedo", "mesh", "depth_scale", "tiling", "steps", "min_steps", "refine",
              "iters", "subdiv", "slices", "shadows", "envmap", "fov", "light"}


@dataclass(frozen=True)
class Item:
    """One image of the job."""

    scene: Scene
    scene_name: str
    technique: str
    view: int
    path: Path


@dataclass
class Job:
    """A parsed job file."""

    items: list[Item]
    aux: tuple[str, ...]
    gif: bool
    mp4: bool
    out_dir: Path


def _fail(source: str, key: str, problem: str) -> ParameterError:
    return ParameterError(f"{source}: [{key}] {problem}")


def _size(value: object, source: str) -> tuple[int, int]:
    try:
        return parse_size(value)
    except ParameterError as exc:
        raise _fail(source, "output.size", str(exc)) from None


def _vec3(value: object, source: str, key: str) -> tuple[float, float, float]:
    if (isinstance(value, list) and len(value) == 3 and all(isinstance(v, (int, float)) for v in value)
            and all(math.isfinite(v) for v in value)):
        return (float(value[0]), float(value[1]), float(value[2]))
    raise _fail(source, key, f"must be three numbers [x, y, z] (got {value!r})")


def _views(table: dict, source: str) -> list[tuple[float, float, float]]:
    eyes = [_vec3(e, source, "views.eyes") for e in table.get("eyes", [])]
    orbit = table.get("orbit")
    if orbit is not None:
        if not isinstance(orbit, dict):
            raise _fail(source, "views.orbit", "must be a table {count, radius, height}")
        count, radius, height = orbit.get("count", 8), orbit.get("radius", 1.3), orbit.get("height", 0.9)
        if not (isinstance(count, int) and count >= 1):
            raise _fail(source, "views.orbit.count", f"must be a whole number >= 1 (got {count!r})")
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (radius, height)) or radius <= 0:
            raise _fail(source, "views.orbit", f"radius must be > 0 and height finite (got {radius!r}, {height!r})")
        angles = [2 * math.pi * k / count for k in range(count)]
        eyes += [(radius * math.sin(a), float(height), radius * math.cos(a)) for a in angles]
    if not eyes:
        raise _fail(source, "views", "give eyes = [[x, y, z], ...] and/or orbit = {count, radius, height}")
    return eyes


def load_job(path: str | Path) -> Job:
    """Parse and check a job file; every mistake is a ParameterError naming the key or line."""
    try:
        import tomllib
    except ImportError:  # Python 3.10
        raise ParameterError("batch jobs need Python 3.11 or newer (tomllib)") from None
    source = str(path)
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as exc:
        raise ParameterError(f"job file '{source}' cannot be read: {exc.strerror or exc}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"job file '{source}' is not valid TOML: {exc}") from exc
    unknown = set(data) - {"output", "scene", "views", "techniques"}
    if unknown:
        raise _fail(source, sorted(unknown)[0], "unknown key; the job has output, scene, views, techniques")
    output = data.get("output", {})
    out_dir = Path(output.get("dir", "out/batch"))
    template = output.get("name", "{scene}-{technique}-{view:03d}")
    width, height = _size(output.get("size", 256), source)
    aux = check_aux(tuple(output.get("aux", ())))
    techniques = data.get("techniques", [t.name for t in REGISTRY])
    if not isinstance(techniques, list) or not techniques:
        raise _fail(source, "techniques", "must be a non-empty list of technique names")
    scenes = data.get("scene")
    if not isinstance(scenes, list) or not scenes:
        raise _fail(source, "scene", "give at least one [[scene]] table")
    eyes = _views(data.get("views", {}), source)
    target = _vec3(data.get("views", {}).get("target", [0.0, 0.0, 0.0]), source, "views.target")
    job = Job([], aux, bool(output.get("gif", False)), bool(output.get("mp4", False)), out_dir)
    for index, table in enumerate(scenes):
        bad = set(table) - SCENE_KEYS
        if bad:
            raise _fail(source, f"scene[{index}].{sorted(bad)[0]}",
                        f"unknown scene key; known: {', '.join(sorted(SCENE_KEYS))}")
        name = str(table.get("name", f"scene{index}"))
        fields = {k: v for k, v in table.items() if k not in ("name", "fov", "light")}
        if "light" in table:
            fields["light"] = Light(position=_vec3(table["light"], source, f"scene[{index}].light"))
        if "height" in fields:
            fields["pattern"] = None
        for technique in techniques:
            for view, eye in enumerate(eyes):
                camera = Camera(eye=eye, target=target, fov=float(table.get("fov", 45.0)), width=width, height=height)
                scene = Scene(technique=technique, camera=camera, **fields)
                try:
                    stem = template.format(scene=name, technique=technique, view=view)
                except (KeyError, ValueError, IndexError) as exc:
                    raise _fail(source, "output.name", f"bad template {template!r}: {exc}") from exc
                job.items.append(Item(scene, name, technique, view, out_dir / f"{stem}.png"))
    return job


class Progress:
    """A one-line progress bar on stderr: count, rate, ETA."""

    def __init__(self, total: int, quiet: bool) -> None:
        self.total, self.quiet, self.done, self.start = total, quiet, 0, time.perf_counter()

    def step(self, label: str) -> None:
        """Count one item."""
        self.done += 1
        if self.quiet:
            return
        elapsed = time.perf_counter() - self.start
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else 0.0
        width = 24
        filled = int(width * self.done / max(self.total, 1))
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
                         f"{rate:5.1f} img/s ETA {eta:5.1f} s  {label[:40]:<40}")
        if self.done == self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


@dataclass
class Report:
    """What a run did."""

    written: int = 0
    skipped: int = 0
    failures: list[tuple[str, str]] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def rate(self) -> float:
        """Images written per second."""
        return self.written / self.seconds if self.seconds > 0 else 0.0


def _write(item: Item, color: np.ndarray, arrays: dict[str, np.ndarray]) -> None:
    images.save_png(item.path, color)
    if arrays:
        images.save_npz(item.path.with_suffix(".npz"), **arrays)


def run_job(job: Job, renderer: Renderer, resume: bool = False, quiet: bool = False, overlap: bool = True,
            encode: bool = True, workers: int = 2) -> Report:
    """Render every item; with ``overlap`` PNGs are encoded on worker threads while the next renders.

    ``encode=False`` renders and reads back only (the render-only throughput to compare with).
    """
    report = Report()
    job.out_dir.mkdir(parents=True, exist_ok=True)
    progress = Progress(len(job.items), quiet)
    frames: dict[tuple[str, str], list[np.ndarray]] = {}
    pending: list[tuple[Item, Future]] = []
    start = time.perf_counter()

    def attempt(item: Item, write: Callable[[], object]) -> None:
        try:
            write()
            report.written += 1
        except ReliefError as exc:
            report.failures.append((str(item.path), str(exc)))

    with ThreadPoolExecutor(max_workers=workers) as pool:
        for item in job.items:
            if resume and item.path.is_file():
                report.skipped += 1
                progress.step(f"skip {item.path.name}")
                continue
            try:
                get_technique(item.technique)
                result = renderer.render(item.scene, job.aux)
            except ReliefError as exc:
                report.failures.append((str(item.path), str(exc)))
                progress.step(f"FAILED {item.path.name}")
                continue
            if job.gif or job.mp4:
                frames.setdefault((item.scene_name, item.technique), []).append(result.color)
            if not encode:
                report.written += 1
            elif overlap:
                pending.append((item, pool.submit(_write, item, result.color, result.aux)))
                while pending and pending[0][1].done():
                    done_item, future = pending.pop(0)
                    attempt(done_item, future.result)
            else:
                attempt(item, partial(_write, item, result.color, result.aux))
            progress.step(item.path.name)
        for item, future in pending:
            attempt(item, future.result)
    kinds = [kind for kind, wanted in (("gif", job.gif), ("mp4", job.mp4)) if wanted and encode]
    for (scene_name, technique), stills in frames.items():
        for kind in kinds:
            path = job.out_dir / f"{scene_name}-{technique}.{kind}"
            try:
                save_turntable(path, stills)
            except ReliefError as exc:
                report.failures.append((str(path), str(exc)))
    report.seconds = time.perf_counter() - start
    return report


def save_turntable(path: Path, frames: list[np.ndarray], fps: int = 12) -> None:
    """An animated GIF (or MP4, with imageio-ffmpeg) of ``frames``, written atomically."""
    import imageio.v3 as iio

    stack = np.stack([f[..., :3] for f in frames])

    if path.suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise images.ImageError(f"'{path}': MP4 needs imageio-ffmpeg: pip install 'relief-wgpu[mp4]'") from None

    def write(tmp: str) -> None:
        if path.suffix == ".mp4":
            iio.imwrite(tmp, stack, fps=fps, extension=".mp4")
        else:
            iio.imwrite(tmp, stack, duration=1000 / fps, loop=0, extension=".gif")

    images.atomic_write(path, path.suffix, write)


