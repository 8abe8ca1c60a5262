"""ms/frame of the viewer with and without its overlays (the parameter panel, the HUD), in one run.

Runs ``relief-wgpu view --frames N`` under the current DISPLAY (start Xvfb first), alternating the
variants round by round so machine load falls on all alike, and prints each variant's median of
the viewer's own per-frame medians and its ratio to the bare window.

    Xvfb :99 -screen 0 1024x768x24 & DISPLAY=:99 .venv/bin/python tools/bench_viewer.py -t relief
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys

from relief_wgpu.bench import alternated_medians

VARIANTS = {"bare": ["--no-panel", "--keys", "i"], "HUD": ["--no-panel"], "HUD + panel": []}


def frame_ms(args: list[str]) -> float:
    proc = subprocess.run([sys.executable, "-m", "relief_wgpu", "view", *args], capture_output=True, text=True,
                          timeout=600)
    match = re.search(r"median ([0-9.]+) ms/frame", proc.stdout)
    if proc.returncode != 0 or match is None:
        sys.exit(f"view failed:\n{proc.stderr[-2000:]}")
    return float(match.group(1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-t", "--technique", default="relief")
    parser.add_argument("--size", default="512")
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    common = ["--frames", str(args.frames), "--size", args.size, "-t", args.technique]
    medians = alternated_medians({name: (lambda extra=extra: frame_ms(common + extra))
                                  for name, extra in VARIANTS.items()}, args.rounds)
    bare = medians["bare"]
    print(f"view -t {args.technique} --size {args.size}, median of {args.rounds} rounds x {args.frames} frames")
    for name, ms in medians.items():
        print(f"{name:<12} {ms:7.2f} ms/frame  {ms / bare:5.2f}x bare")


if __name__ == "__main__":
    main()
