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


class Browser:
    """Chromium and a static server for the folder ``root``: pages of the exports below it."""

    def __init__(self, browser: object, port: int, timeout_s: float) -> None:
        self.browser, self.port, self.timeout_s = browser, port, timeout_s

    def open(self, folder: str = "") -> object:
        """The page exported to ``root/folder``, loaded and ready (its maps uploaded). RuntimeError
        with the page's own messages when it reports errors instead."""
        page = self.browser.new_page()
        page.goto(f"http://127.0.0.1:{self.port}/{folder.strip('/') + '/' if folder else ''}index.html")
        page.wait_for_function("window.relief && (window.relief.ready || window.relief.errors.length > 0)",
                               timeout=self.timeout_s * 1000)
        errors = page.evaluate("window.relief.errors")
        if errors:
            raise RuntimeError("the page reported: " + "; ".join(errors))
        return page


@contextlib.contextmanager
def browser(root: str | Path, timeout_s: float = 120.0) -> Iterator[Browser]:
    """Headless Chromium (one per process: Playwright's sync API runs one event loop) serving ``root``."""
    from playwright.sync_api import sync_playwright

    handler = functools.partial(_Quiet, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        with sync_playwright() as playwright:
            chrome = playwright.chromium.launch(executable_path=chromium(), headless=True, args=CHROMIUM_FLAGS)
            try:
                yield Browser(chrome, server.server_port, timeout_s)
            finally:
                chrome.close()
    finally:
        server.shutdown()


@contextlib.contextmanager
def open_page(folder: str | Path, timeout_s: float = 120.0) -> Iterator[object]:
    """The page exported to ``folder``, in its own browser (see :meth:`Browser.open`)."""
    with browser(folder, timeout_s) as chrome:
        yield chrome.open()


def page_image(page: object, technique: str) -> np.ndarray:
    """The page's frame of ``technique`` as (H, W, 4) uint8 sRGB, row 0 at the top."""
    camera = page.evaluate("window.relief.manifest.camera")
    data = base64.b64decode(page.evaluate("name => window.relief.readPixels(name)", technique))
    return np.frombuffer(data, np.uint8).reshape(camera["height"], camera["width"], 4).copy()


def page_ms(page: object, technique: str, frames: int = 11) -> float:
    """Median ms per frame of ``technique`` in the page (each frame waited for)."""
    return float(page.evaluate("([name, frames]) => window.relief.time(name, frames)", [technique, frames]))
