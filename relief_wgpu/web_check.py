"""The page of ``relief-wgpu web`` opened in headless Chromium, for its test and for
``tools/web_compare.py``: a static server on localhost, the system Chromium driven by Playwright
over the DevTools protocol (never Playwright's own browser download), and the page's own
``window.relief`` calls for images and timings.

Chromium runs WebGPU headless on SwiftShader, its CPU Vulkan, with the flags below (without
``--enable-unsafe-webgpu`` there is no adapter; without the Vulkan/ANGLE/SwiftShader ones the
canvas cannot present).
"""

from __future__ import annotations

import base64
import contextlib
import functools
import http.server
import shutil
import threading
from collections.abc import Iterator
from pathlib import Path

import numpy as np

CHROMIUM_FLAGS = ["--headless=new", "--no-sandbox", "--enable-unsafe-webgpu", "--enable-features=Vulkan",
                  "--use-angle=vulkan", "--use-vulkan=swiftshader", "--disable-background-networking",
                  "--disable-component-update", "--no-first-run"]


def chromium() -> str | None:
    """The system Chromium, or None."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args: object) -> None:
        pass


@contextlib.contextmanager
def open_page(folder: str | Path, timeout_s: float = 120.0) -> Iterator[object]:
    """The exported page in ``folder``, loaded and ready (its maps uploaded): a Playwright page.
    RuntimeError with the page's own messages when it reports errors instead."""
    from playwright.sync_api import sync_playwright

    handler = functools.partial(_Quiet, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=chromium(), headless=True, args=CHROMIUM_FLAGS)
            try:
                page = browser.new_page()
                page.goto(f"http://127.0.0.1:{server.server_port}/index.html")
                page.wait_for_function("window.relief && (window.relief.ready || window.relief.errors.length > 0)",
                                       timeout=timeout_s * 1000)
                errors = page.evaluate("window.relief.errors")
                if errors:
                    raise RuntimeError("the page reported: " + "; ".join(errors))
                yield page
            finally:
                browser.close()
    finally:
        server.shutdown()


def page_image(page: object, technique: str) -> np.ndarray:
    """The page's frame of ``technique`` as (H, W, 4) uint8 sRGB, row 0 at the top."""
    camera = page.evaluate("window.relief.manifest.camera")
    data = base64.b64decode(page.evaluate("name => window.relief.readPixels(name)", technique))
    return np.frombuffer(data, np.uint8).reshape(camera["height"], camera["width"], 4).copy()


def page_ms(page: object, technique: str, frames: int = 11) -> float:
    """Median ms per frame of ``technique`` in the page (each frame waited for)."""
    return float(page.evaluate("([name, frames]) => window.relief.time(name, frames)", [technique, frames]))
