"""Memory estimated before the work: a render or a height map too large for the device or the host
is refused up front with the figure and what to do, instead of failing (or swapping) half-way.

The per-texel figure of a height map was measured (peak RSS of ``render --height`` at 1024², 2048²
and 4096²: 147 bytes per texel above a ~250 MB base, cone maps included); a render's is its targets,
their readback buffers and the arrays read back.
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import ImageError, ParameterError

# The measured 147, and the patch map and window max-mip (rgba32float, 16 and 16 x 4/3 bytes),
# added since, from their formats.
HEIGHT_MAP_BYTES_PER_TEXEL = 150 + 16 + 22
# A material's other maps, from their formats rather than measured: the decoded image and its
# texture with mips (albedo, roughness, AO, metallic: 4 + 4 x 4/3 bytes; a normal map: float32
# decoded, float16 texture, 16 + 8).
MAP_BYTES_PER_TEXEL = {"albedo": 10, "normal": 24, "roughness": 10, "ao": 10, "metallic": 10}
COLOR_BYTES, DEPTH_BYTES, AUX_BYTES = 4, 4, 2 * 16    # rgba8, depth32float, two rgba32float targets
GIB = 1024**3


def available_bytes() -> int | None:
    """Memory the system can give now (MemAvailable), or None where it cannot be read."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _gib(n: float) -> str:
    return f"{n / GIB:.1f} GB" if n >= 10 * GIB else f"{n / 2**20:.0f} MB"


def target_bytes(width: int, height: int, aux: bool) -> int:
    """Device bytes of an offscreen target: its attachments and the colour (and aux) readback buffers."""
    return width * height * (2 * COLOR_BYTES + DEPTH_BYTES + (2 * AUX_BYTES if aux else 0))


def check_render(limits: dict, width: int, height: int, aux: bool) -> None:
    """ParameterError unless a ``width`` x ``height`` render (with aux targets) fits the device's
    limits and the memory available."""
    side = limits["max-texture-dimension-2d"]
    if max(width, height) > side:
        raise ParameterError(f"a {width}x{height} image exceeds this device's {side}-pixel texture limit: render "
                             "smaller tiles")
    pixels = width * height
    largest = pixels * (16 if aux else COLOR_BYTES)            # one target's readback buffer
    if largest > limits["max-buffer-size"]:
        allowed = _gib(limits["max-buffer-size"])
        raise ParameterError(f"a {width}x{height} render{' with aux buffers' if aux else ''} needs a "
                             f"{_gib(largest)} readback buffer, more than this device's {allowed}: render smaller "
                             f"tiles{' or without --aux' if aux else ''}")
    need = target_bytes(width, height, aux) + pixels * (COLOR_BYTES + (AUX_BYTES if aux else 0))  # + arrays
    free = available_bytes()
    if free is not None and need > free:
        raise ParameterError(f"a {width}x{height} render{' with aux buffers' if aux else ''} needs about "
                             f"{_gib(need)}, and {_gib(free)} is available: render smaller tiles or free memory")


def check_height_map(path: str | os.PathLike[str], width: int, height: int) -> None:
    """ImageError unless a ``width`` x ``height`` height map and its maps fit the memory available."""
    need = width * height * HEIGHT_MAP_BYTES_PER_TEXEL
    free = available_bytes()
    if free is not None and need > free:
        raise ImageError(f"height map '{Path(path)}' is {width}x{height}: it and its maps need about {_gib(need)}, "
                         f"and {_gib(free)} is available: downscale it or free memory")


def check_material(maps: dict[str, tuple[str | os.PathLike[str], tuple[int, int]]]) -> None:
    """ImageError unless a material's maps ({kind: (file, (width, height))}, the height among them)
    fit the memory available, with the figure of each."""
    need = {kind: w * h * (HEIGHT_MAP_BYTES_PER_TEXEL if kind == "height" else MAP_BYTES_PER_TEXEL[kind])
            for kind, (_, (w, h)) in maps.items()}
    free = available_bytes()
    if free is not None and sum(need.values()) > free:
        listed = ", ".join(f"{kind} {Path(maps[kind][0]).name} {maps[kind][1][0]}x{maps[kind][1][1]} "
                           f"({_gib(n)})" for kind, n in need.items())
        raise ImageError(f"the material's maps need about {_gib(sum(need.values()))} ({listed}), and "
                         f"{_gib(free)} is available: use a smaller resolution of the set or free memory")
