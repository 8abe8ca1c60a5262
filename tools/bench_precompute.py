"""Precompute cost on this device: max-mip + cone map (one compute submission) per size.

    .venv/bin/python tools/bench_precompute.py [--sizes 256,512] [--repeats 3] [--pattern bricks]

Times the GPU work from submit to completion (no disk cache, no readback), median of repeats
after one warm-up run that absorbs shader compilation.
"""

from __future__ import annotations

import argparse
import statistics
import time

from relief_wgpu import patterns
from relief_wgpu.bench import wait_for_gpu
from relief_wgpu.gpu import get_gpu
from relief_wgpu.precompute import ConeMaps
from relief_wgpu.textures import upload_height


def main() -> None:
    """Print one line per size."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", default="256,512")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--pattern", default="bricks")
    args = parser.parse_args()
    gpu = get_gpu()
    kernels = ConeMaps(gpu)
    print(f"{gpu.name}; max-mip + cone map of '{args.pattern}', median of {args.repeats}")
    for size in (int(s) for s in args.sizes.split(",")):
        texture = upload_height(gpu, patterns.make_pattern(args.pattern, size).height)
        samples = []
        for k in range(args.repeats + 1):
            start = time.perf_counter()
            kernels.run(texture, wrap=False)
            wait_for_gpu(gpu.device)
            if k:
                samples.append(time.perf_counter() - start)
        print(f"{size:>5}²  {statistics.median(samples):7.3f} s")


if __name__ == "__main__":
    main()
