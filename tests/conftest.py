"""Shared fixtures: one Renderer per test session, and the golden-image comparison."""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from relief_wgpu.camera import Camera
from relief_wgpu.gpu import get_gpu, mesa_version
from relief_wgpu.renderer import Renderer

GOLDEN_DIR = Path(__file__).parent / "golden"
DIFF_DIR = Path(__file__).parent / "diffs"
REGENERATE = os.environ.get("RELIEF_WGPU_REGENERATE") == "1"


@pytest.fixture(scope="session", autouse=True)
def isolated_cache(tmp_path_factory):
    """SPIR-V and precomputed maps go to a fresh cache, so no test reads another run's files."""
    os.environ["RELIEF_WGPU_CACHE"] = str(tmp_path_factory.mktemp("cache"))


@pytest.fixture(scope="session")
def gpu():
    """The device the suite runs on (lavapipe in CI)."""
    return get_gpu()


@pytest.fixture(scope="session")
def renderer(gpu) -> Renderer:
    """One renderer for the whole session, as a batch user would keep one."""
    return Renderer()


@pytest.fixture(scope="session")
def glslang_renderer(gpu) -> Renderer:
    """A renderer whose pipelines come from glslangValidator's SPIR-V."""
    return Renderer(compiler="glslang")


def small_camera(size: int = 128, **kw) -> Camera:
    """The suite's standard view: small, so the whole suite stays fast on lavapipe."""
    return Camera(width=size, height=size, **kw)


def triangles_shaded(monkeypatch: pytest.MonkeyPatch, name: str) -> str:
    """The name of technique ``name`` with its fragment stage on the triangles, registered for
    this test: a deferred technique (Technique.deferred) as other meshes draw it."""
    from dataclasses import replace

    from relief_wgpu.techniques import TECHNIQUES

    forward = replace(TECHNIQUES[name], name=f"{name}_forward", deferred="")
    monkeypatch.setitem(TECHNIQUES, forward.name, forward)
    return forward.name


def image_difference(actual: np.ndarray, expected: np.ndarray) -> tuple[float, float]:
    """(max, mean) absolute difference of two uint8 images over RGB, in 1/255 units."""
    d = np.abs(actual[..., :3].astype(np.int16) - expected[..., :3].astype(np.int16))
    return float(d.max()), float(d.mean())


def write_diff(name: str, actual: np.ndarray, expected: np.ndarray) -> Path:
    """Write the actual image and an amplified difference ((d/255)^0.25, as pygfx does) to tests/diffs/."""
    DIFF_DIR.mkdir(exist_ok=True)
    d = np.abs(actual[..., :3].astype(np.float64) - expected[..., :3].astype(np.float64)).max(axis=-1)
    amplified = (np.power(d / 255.0, 0.25) * 255.0).astype(np.uint8)
    iio.imwrite(DIFF_DIR / f"{name}-actual.png", actual)
    iio.imwrite(DIFF_DIR / f"{name}-diff.png", amplified)
    return DIFF_DIR / f"{name}-diff.png"


# Tolerances bounded by lavapipe (Mesa 22.3.6, LLVM 15) on x86-64: llvmpipe's reciprocal and
# rsqrt approximations differ in the low bits between CPU vendors (pygfx#1318), which moves a
# few edge pixels by several levels but leaves the mean well under one level.
GOLDEN_MAX = 24.0
GOLDEN_MEAN = 0.5


def compare_golden(name: str, actual: np.ndarray, max_tol: float = GOLDEN_MAX, mean_tol: float = GOLDEN_MEAN) -> None:
    """Assert ``actual`` matches tests/golden/NAME.png; RELIEF_WGPU_REGENERATE=1 rewrites it."""
    gpu = get_gpu()
    path = GOLDEN_DIR / f"{name}.png"
    if REGENERATE:
        if not gpu.is_lavapipe:
            pytest.fail("regenerate golden images on lavapipe only (RELIEF_WGPU_ADAPTER=llvmpipe)")
        GOLDEN_DIR.mkdir(exist_ok=True)
        iio.imwrite(path, actual)
        (GOLDEN_DIR / "MESA_VERSION").write_text(f"{mesa_version(gpu)}\n")
        return
    if not gpu.is_lavapipe:
        pytest.skip("golden images are made on lavapipe; other adapters round differently")
    assert path.is_file(), f"no golden image {path}; run RELIEF_WGPU_REGENERATE=1 and look at it before committing"
    expected = iio.imread(path)
    assert expected.shape == actual.shape, f"{name}: shape {actual.shape} != golden {expected.shape}"
    worst, mean = image_difference(actual, expected)
    if worst > max_tol or mean > mean_tol:
        diff = write_diff(name, actual, expected)
        pytest.fail(
            f"{name}: max diff {worst:.0f}/255 (tol {max_tol:.0f}), mean {mean:.3f} (tol {mean_tol}); see {diff}"
        )


@contextlib.contextmanager
def xvfb():
    """A private Xvfb display (its name, ":N") for as long as the block runs."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (make test installs it)")
    for number in range(90, 130):
        if not os.path.exists(f"/tmp/.X11-unix/X{number}") and not os.path.exists(f"/tmp/.X{number}-lock"):
            break
    server = subprocess.Popen(["Xvfb", f":{number}", "-screen", "0", "640x480x24", "-nolisten", "tcp"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for _ in range(50):
        if os.path.exists(f"/tmp/.X11-unix/X{number}"):
            break
        time.sleep(0.1)
    try:
        yield f":{number}"
    finally:
        server.terminate()
        server.wait(timeout=10)


@pytest.fixture(scope="session")
def display():
    """A private Xvfb display for the session's window tests (run in subprocesses)."""
    with xvfb() as name:
        yield name
