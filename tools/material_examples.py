"""The images of docs/materials.md: one texture set named like a Poly Haven download, rendered with
one more of its maps each time.

    python tools/material_examples.py [--out docs/materials] [--size 256]

The set is made here from the procedural bricks (the project ships no downloaded textures): the
height and albedo of `bricks`, a GL normal map that adds fine scratches the height map does not
have, roughness (glossy glazed bricks, rough mortar), ambient occlusion (the mortar joints) and a
metallic map (a few bricks made copper). Each image is rendered through ``--material`` exactly
as a user's folder would be.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from relief_wgpu import Camera, Renderer, Scene
from relief_wgpu.environment import EnvironmentParams
from relief_wgpu.patterns import make_pattern
from relief_wgpu.precompute import normal_map_reference

PREFIX = "brick_wall_demo"


def write_set(folder: Path, size: int = 256) -> dict[str, Path]:
    """The demo set's files in ``folder``: {kind: path}."""
    folder.mkdir(parents=True, exist_ok=True)
    bricks = make_pattern("bricks", size)
    h = bricks.height.astype(np.float64)
    rng = np.random.default_rng(5)
    mortar = h < 0.2
    brick_id = np.floor((np.arange(size) + 0.5) / size * 8)[:, None] * 4 + np.floor(
        (np.arange(size) + 0.5) / size * 4)[None, :]
    copper = np.isin(brick_id, rng.choice(32, 5, replace=False)) & ~mortar
    # Scratches: thin diagonal grooves in the normal map only.
    c = (np.arange(size) + 0.5) / size
    u, v = np.meshgrid(c, c)
    scratches = 0.004 * np.sin(2 * np.pi * 90 * (u + 0.3 * v)) * (~mortar)
    normals = normal_map_reference((h + scratches).astype(np.float32), 0.08, wrap=True)[..., :3]  # internal (DX)
    normals[..., 1] = 1.0 - normals[..., 1]                                                  # saved as GL
    albedo = bricks.albedo[..., :3].copy()
    albedo[copper] = (200, 120, 80)
    maps = {
        "diff": albedo,
        "disp": np.round(h * 65535).astype(np.uint16),
        "nor_gl": np.round(normals * 255).astype(np.uint8),
        "rough": np.round(np.where(mortar, 0.95, np.where(copper, 0.25, 0.3)) * 255).astype(np.uint8),
        "ao": np.round(np.clip(0.35 + 0.65 * (h / 0.45), 0, 1) * 255).astype(np.uint8),
        "metal": np.round(copper * 255).astype(np.uint8),
    }
    paths = {}
    for suffix, data in maps.items():
        paths[suffix] = folder / f"{PREFIX}_{suffix}_1k.png"
        iio.imwrite(paths[suffix], data)
    return paths


STEPS = (
    ("height", ("disp",), "the height map alone: relief, a neutral grey albedo"),
    ("albedo", ("disp", "diff"), "+ albedo (sRGB)"),
    ("normal", ("disp", "diff", "nor_gl"), "+ a GL normal map: the scratches are in it, not in the height"),
    ("roughness", ("disp", "diff", "nor_gl", "rough"), "+ roughness: glazed bricks, rough mortar"),
    ("ao", ("disp", "diff", "nor_gl", "rough", "ao"), "+ ambient occlusion: the joints darken"),
    ("metallic", ("disp", "diff", "nor_gl", "rough", "ao", "metal"), "+ metallic: five copper bricks"),
)


def main() -> None:
    """Write the set's renders into ``--out``."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", default="docs/materials")
    parser.add_argument("--size", type=int, default=256)
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    renderer = Renderer()
    camera = Camera(eye=(0.55, 0.55, 0.75), target=(0.0, -0.05, 0.0), width=args.size, height=args.size)
    env = EnvironmentParams(mode="reflect", reflectivity=0.15, skybox=False)
    with tempfile.TemporaryDirectory() as tmp:
        full = write_set(Path(tmp) / "full")
        for name, suffixes, caption in STEPS:
            folder = Path(tmp) / name
            folder.mkdir()
            for suffix in suffixes:
                shutil.copy(full[suffix], folder / full[suffix].name)
            scene = Scene(technique="relief", material=str(folder), camera=camera, envmap="sky", env=env,
                          shadows="soft")
            if name == "height":
                print(scene.material_set().describe())
            iio.imwrite(out / f"{name}.png", renderer.render(scene).color)
            print(out / f"{name}.png", "-", caption)


if __name__ == "__main__":
    main()
