"""Precompute cost on this device: max-mip + cone map, relaxed cone map, and distance map.

    .venv/bin/python tools/bench_precompute.py [--sizes 256,512] [--slices 32] [--repeats 3] [--pattern bricks]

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
from relief_wgpu.precompute import ConeMaps, DistanceMaps, RelaxedConeMaps
from relief_wgpu.textures import upload_height


def main() -> None:
    """Print one line per size."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", default="256,512")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--pattern", default="bricks")
    parser.add_argument("--slices", type=int, default=32)
    args = parser.parse_args()
    gpu = get_gpu()
    cones, relaxed, distances = ConeMaps(gpu), RelaxedConeMaps(gpu), DistanceMaps(gpu)

    def median_s(work, *work_args, **work_kwargs) -> float:
        samples = []
        for k in range(args.repeats + 1):
            start = time.perf_counter()
            work(*work_args, **work_kwargs)
            wait_for_gpu(gpu.device)
            if k:
                samples.append(time.perf_counter() - start)
        return statistics.median(samples)

    print(f"{gpu.name}; '{args.pattern}', median of {args.repeats}, seconds")
    print(f"{'size':>6}{'max-mip + cone':>16}{'relaxed cone':>14}{f'distance x{args.slices}':>16}")
    for size in (int(s) for s in args.sizes.split(",")):
        texture = upload_height(gpu, patterns.make_pattern(args.pattern, size).height)
        maxmip, _ = cones.run(texture, wrap=False)
        cone_s = median_s(cones.run, texture, wrap=False)
        relaxed_s = median_s(relaxed.run, texture, wrap=False)
        distance_s = median_s(distances.run, maxmip, (size, size), 0.08, args.slices, wrap=False)
        print(f"{size:>5}²{cone_s:>16.3f}{relaxed_s:>14.3f}{distance_s:>16.3f}")


if __name__ == "__main__":
    main()
