"""The technique registry: the one list the CLI, viewer, compare grid, benchmark and docs read.

Entries are ordered from fastest to best, as the survey's comparison figure and
three.js's parallax modes are. A technique is a fragment shader in ``glsl/`` (and
optionally its own vertex shader) plus the maps and parameters it uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import ParameterError


@dataclass(frozen=True)
class Parameter:
    """A tunable number: its default, inclusive valid range and meaning."""

    name: str
    default: float
    low: float
    high: float
    help: str
    integer: bool = False
    automatic: str | None = None   # what decides the value when none is given, where it is not `default`

    def check(self, value: float) -> float | int:
        """``value`` validated against the range (ParameterError naming the parameter otherwise)."""
        flag = "--" + self.name.replace("_", "-")
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ParameterError(f"{flag} must be a number (got {type(value).__name__} {value!r})")
        number = float(value)
        if not math.isfinite(number) or not self.low <= number <= self.high:
            raise ParameterError(f"{flag} must be between {self.low:g} and {self.high:g} (got {value!r}): {self.help}")
        if self.integer:
            if number != int(number):
                raise ParameterError(f"{flag} must be a whole number (got {value!r})")
            return int(number)
        return number


PARAMETERS: dict[str, Parameter] = {
    p.name: p
    for p in (
        Parameter("depth_scale", 0.08, 0.0, 1.0, "depth of H = 0 below the polygon, in uv units"),
        Parameter("tiling", 1.0, 0.01, 1000.0, "texture repeats per uv unit"),
        Parameter("steps", 32, 1, 1024, "linear search steps at grazing incidence", integer=True),
        Parameter("min_steps", 8, 1, 1024, "linear search steps at normal incidence", integer=True),
        Parameter("refine", 6, 0, 64, "binary or secant refinement steps", integer=True),
        Parameter("iters", 4, 1, 256, "iterations of iterative parallax / tracer budget", integer=True),
        Parameter("subdiv", 256, 1, 2048, "grid cells per side for per-vertex displacement", integer=True,
                  automatic="from the screen footprint"),
        Parameter("slices", 16, 2, 256, "depth slices of the 3-D distance map for sphere tracing", integer=True),
    )
}


@dataclass(frozen=True)
class Technique:
    """One registry entry."""

    name: str
    fragment: str
    description: str
    paper: str
    family: str  # "shading", "parallax", "search" or "vertex"
    maps: tuple[str, ...] = ()
    parameters: tuple[str, ...] = ("depth_scale", "tiling")
    vertex: str = "mesh.vert"
    defaults: dict[str, float] = field(default_factory=dict)
    # A per-vertex technique's shading on the standard grid from depth alone: the renderer (and
    # the web page) draws the grid with no fragment stage, then this shader (with grid_screen.vert)
    # once per pixel. On other meshes ``fragment`` runs on the triangles.
    deferred: str = ""

    @property
    def per_vertex(self) -> bool:
        """Whether the technique moves vertices (and so wants a dense mesh: the plane becomes a grid)."""
        return self.vertex != "mesh.vert"

    def uses(self, name: str, *, shadows: bool = False, mesh: str = "plane") -> bool:
        """Whether scene setting ``name`` (a parameter, or "shadows") can change this technique's
        image on ``mesh``: the parallax and search techniques trace self-shadows from the hit point,
        with the steps of their search (``shadows``: they are on); the grid's subdivision is the
        standard plane's alone."""
        shadowing = self.family in ("parallax", "search")
        if name == "shadows":
            return shadowing
        if name == "subdiv" and mesh not in ("plane", "grid"):
            return False
        return name in self.parameters or (shadows and shadowing and name in ("steps", "min_steps"))

    def default(self, name: str) -> float:
        """This technique's default for parameter ``name``."""
        return self.defaults.get(name, PARAMETERS[name].default)

    def as_dict(self) -> dict:
        """A JSON-ready description."""
        return {
            "name": self.name,
            "family": self.family,
            "description": self.description,
            "paper": self.paper,
            "vertex": f"glsl/{self.vertex}",
            "fragment": f"glsl/{self.fragment}",
            **({"deferred": f"glsl/{self.deferred}"} if self.deferred else {}),   # on the grid: depth, then this
            "maps": list(self.maps),
            "parameters": {
                # an automatic parameter's default is what decides it ("from the screen footprint"),
                # as the Markdown table says, not the number a caller gets without a scene
                p: {"default": PARAMETERS[p].automatic or self.default(p), "low": PARAMETERS[p].low,
                    "high": PARAMETERS[p].high, "help": PARAMETERS[p].help}
                for p in self.parameters
            },
        }


SEARCH = ("depth_scale", "tiling", "steps", "min_steps")

REGISTRY: tuple[Technique, ...] = (
    Technique(
        "texture", "texture.frag", "plain texture mapping lit with the geometric normal: the baseline",
        "Catmull 1974, A subdivision algorithm for computer display of curved surfaces",
        family="shading", maps=("albedo",), parameters=("tiling",),
    ),
    Technique(
        "bump", "bump.frag", "bump mapping: normal from three height lookups and a scale (course slide)",
        "Blinn 1978, Simulation of wrinkled surfaces",
        family="shading", maps=("albedo", "height"),
    ),
    Technique(
        "normal", "normal.frag", "normal mapping: normal from a precomputed normal map",
        "Cohen, Olano, Manocha 1998, Appearance-preserving simplification",
        family="shading", maps=("albedo", "normal"),
    ),
    Technique(
        "offset", "offset.frag", "normal from an offset map: the normal's two lateral displacements (course)",
        "Jacquemin, GLSL course: normal displacement storage",
        family="shading", maps=("albedo", "offset"),
    ),
    Technique(
        "parallax", "parallax.frag", "parallax mapping: uv' = uv - d(uv) V.xy / V.z, one height lookup",
        "Kaneko et al. 2001, Detailed shape representation with parallax mapping",
        family="parallax", maps=("albedo", "height", "normal"),
    ),
    Technique(
        "parallax_limit", "parallax_limit.frag", "parallax with offset limiting: uv' = uv - d(uv) V.xy",
        "Welsh 2004, Parallax mapping with offset limiting",
        family="parallax", maps=("albedo", "height", "normal"),
    ),
    Technique(
        "parallax_slope", "parallax_slope.frag", "parallax corrected by the local slope (normal)",
        "Premecz 2006, Iterative parallax mapping with slope information",
        family="parallax", maps=("albedo", "height", "normal"),
    ),
    Technique(
        "parallax_iter", "parallax_iter.frag", "iterative parallax: the slope step repeated k times",
        "Premecz 2006, Iterative parallax mapping with slope information",
        family="parallax", maps=("albedo", "height", "normal"), parameters=("depth_scale", "tiling", "iters"),
    ),
    Technique(
        "binary", "binary.frag", "binary search between slab entry and exit alone: misses thin features",
        "Policarpo, Oliveira, Comba 2005, Real-time relief mapping (binary stage)",
        family="search", maps=("albedo", "height", "normal"), parameters=("depth_scale", "tiling", "refine"),
        defaults={"refine": 8},
    ),
    Technique(
        "linear", "linear.frag", "linear search (ray marching), steps by view angle, first sample below",
        "Policarpo, Oliveira, Comba 2005 (linear stage); Tatarchuk 2006 (adaptive steps)",
        family="search", maps=("albedo", "height", "normal"), parameters=SEARCH,
    ),
    Technique(
        "secant", "secant.frag", "linear search, then secant refinement (parallax occlusion mapping)",
        "Tatarchuk 2006, Dynamic parallax occlusion mapping; Risser, Shah, Pattanaik 2007, secant method",
        family="search", maps=("albedo", "height", "normal"), parameters=(*SEARCH, "refine"),
        defaults={"refine": 3},
    ),
    Technique(
        "relief", "relief.frag", "linear search, then binary refinement (relief mapping)",
        "Policarpo, Oliveira, Comba 2005, Real-time relief mapping on arbitrary polygonal surfaces",
        family="search", maps=("albedo", "height", "normal"), parameters=(*SEARCH, "refine"),
    ),
    Technique(
        "relief_exact", "relief_exact.frag", "linear search, then the exact ray x bilinear-patch hit in its bracket",
        "Policarpo, Oliveira, Comba 2005 (linear search); Tevs, Ihrke, Seidel 2008 (exact patch intersection)",
        family="search", maps=("albedo", "height", "normal", "patches"), parameters=SEARCH,
    ),
    Technique(
        "linear_safe", "linear_safe.frag",
        "linear steps bounded by the max-mip, an exact patch walk where one may meet the surface: exact",
        "Tevs, Ihrke, Seidel 2008, Maximum mipmaps; Policarpo, Oliveira, Comba 2005 (the linear march)",
        family="search", maps=("albedo", "height", "normal", "window", "patches"), parameters=SEARCH,
        defaults={"steps": 6, "min_steps": 3},   # speed only: exact at any count (docs/results.md)
    ),
    Technique(
        "sphere", "sphere.frag", "sphere tracing through a conservative 3-D distance map",
        "Donnelly 2005, Per-pixel displacement mapping with distance functions (GPU Gems 2, ch. 8)",
        family="search", maps=("albedo", "height", "normal", "distance", "patches"),
        parameters=("depth_scale", "tiling", "iters", "slices"), defaults={"iters": 64},
    ),
    Technique(
        "cone", "cone.frag", "cone stepping on a conservative cone map, robust under bilinear filtering",
        "Dummer 2006, Cone step mapping; Bán, Valasek, Bálint, Vad 2024, Robust cone step mapping",
        family="search", maps=("albedo", "height", "normal", "cone", "patches"),
        parameters=("depth_scale", "tiling", "iters"),
        defaults={"iters": 64},
    ),
    Technique(
        "relaxed_cone", "relaxed_cone.frag", "relaxed cone stepping, then binary refinement",
        "Policarpo & Oliveira 2007, Relaxed cone stepping for relief mapping (GPU Gems 3, ch. 18)",
        family="search", maps=("albedo", "height", "normal", "relaxed"),
        parameters=("depth_scale", "tiling", "iters", "refine"), defaults={"iters": 15, "refine": 8},
    ),
    Technique(
        "maxmip", "maxmip.frag", "hierarchical max-mip tracing, exact ray x bilinear-patch hit",
        "Tevs, Ihrke, Seidel 2008, Maximum mipmaps; Oh, Ki, Lee 2006, Pyramidal displacement mapping",
        family="search", maps=("albedo", "height", "normal", "maxmip", "patches"),
        parameters=("depth_scale", "tiling", "iters"),
        defaults={"iters": 256},
    ),
    Technique(
        "displacement", "normal.frag", "per-vertex displacement of a dense mesh along its normal; real silhouettes",
        "Szirmay-Kalos & Umenhoffer 2008, per-vertex displacement mapping",
        family="vertex", maps=("albedo", "height", "normal"), parameters=("depth_scale", "tiling", "subdiv"),
        vertex="displacement.vert", deferred="displacement_grid.frag",
    ),
)

TECHNIQUES: dict[str, Technique] = {t.name: t for t in REGISTRY}

# What `relief-wgpu render` draws when no technique is named: the best per-pixel technique so far.
DEFAULT_TECHNIQUE = "relief"


def markdown_table() -> str:
    """The registry as the Markdown table of docs/techniques.md."""
    lines = [
        "| technique | what it does | maps | parameters (default) | shader | from |",
        "|---|---|---|---|---|---|",
    ]
    for t in REGISTRY:
        params = ", ".join(f"`{p}` ({PARAMETERS[p].automatic or f'{t.default(p):g}'})" for p in t.parameters)
        shader = f"`glsl/{t.fragment}`" if not t.per_vertex else f"`glsl/{t.vertex}` + `glsl/{t.fragment}`"
        if t.deferred:
            shader += f" (on the grid: depth, then `glsl/{t.deferred}`)"
        lines.append(f"| `{t.name}` | {t.description} | {', '.join(t.maps)} | {params} | {shader} | {t.paper} |")
    return "\n".join(lines) + "\n"


def get_technique(name: str) -> Technique:
    """The registry entry called ``name``; ParameterError listing the valid names otherwise."""
    try:
        return TECHNIQUES[name]
    except KeyError:
        raise ParameterError(f"unknown technique {name!r}; choose one of: {', '.join(TECHNIQUES)}") from None
