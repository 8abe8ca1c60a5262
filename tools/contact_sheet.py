"""Tile PNGs into one labelled-by-order sheet for looking at many golden images at once.

    python tools/contact_sheet.py OUT.png IMAGE.png [IMAGE.png ...] [--columns N]
"""

from __future__ import annotations

import argparse

import imageio.v3 as iio
import numpy as np


def main() -> None:
    """Write the sheet."""
    parser = argparse.ArgumentParser()
    parser.add_argument("output")
    parser.add_argument("images", nargs="+")
    parser.add_argument("--columns", type=int, default=4)
    args = parser.parse_args()
    tiles = [iio.imread(p)[..., :3] for p in args.images]
    h, w = max(t.shape[0] for t in tiles), max(t.shape[1] for t in tiles)
    rows = -(-len(tiles) // args.columns)
    sheet = np.zeros((rows * (h + 2), args.columns * (w + 2), 3), np.uint8)
    for k, tile in enumerate(tiles):
        r, c = divmod(k, args.columns)
        sheet[r * (h + 2) : r * (h + 2) + tile.shape[0], c * (w + 2) : c * (w + 2) + tile.shape[1]] = tile
    iio.imwrite(args.output, sheet)
    print(args.output)


if __name__ == "__main__":
    main()
