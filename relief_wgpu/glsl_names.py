"""The course dialect's vocabulary: what the words of a GLSL program mean to it (mesh attribute
names, sampler kinds, legacy calls, qualifiers, reserved words, fixed-function built-ins) and the
names it gives what it declares."""

from __future__ import annotations

import re

DIALECT = "<dialect>"
BLOCK, DISPATCH = "@@BLOCK@@", "@@DISPATCH@@"   # where the uniform block and subroutine dispatchers go
VERTEX_BINDING, FRAGMENT_BINDING = 0, 1

# The mesh attributes, and the names a vertex input may call them by (compared without case or '_',
# after one of the prefixes below). Their types in the vertex buffer are the meshes' own.
ATTRIBUTE_NAMES = {
    "vp": ("vp", "position", "pos", "vertex", "vertexposition", "positions"),
    "norm": ("norm", "normal", "nor", "normals", "vertexnormal"),
    "texCoord": ("texcoord", "texcoords", "texcoord0", "uv", "uvs", "uv0", "st", "texturecoord",
                 "texturecoords", "vertexuv", "vertextexcoord"),
    "tangent": ("tangent", "tangents", "tan", "vertextangent"),
    "bitangent": ("bitangent", "bitangents", "binormal", "binormals", "bitan", "vertexbitangent", "vertexbinormal"),
}
_PREFIXES = ("", "a", "in", "v", "attr", "attrib", "i")
ATTRIBUTE_TYPES = {"vp": "vec3", "norm": "vec3", "texCoord": "vec2", "tangent": "vec4", "bitangent": "vec3"}
# Attributes the meshes do not store but tutorials' vertex shaders read: the stored ones each is made
# of, and how. The bitangent is the meshes' B = w * cross(N, T), which points along dP/dv (DESIGN §3).
DERIVED_ATTRIBUTES = {
    "bitangent": (("norm", "tangent"), "cross(relief_in_norm, relief_in_tangent.xyz) * relief_in_tangent.w"),
}

SAMPLERS = {"sampler1D": "1d", "sampler2D": "2d", "sampler3D": "3d", "samplerCube": "cube", "sampler2DRect": "rect"}
TEXTURE_TYPE = {"1d": "texture1D", "2d": "texture2D", "3d": "texture3D", "cube": "textureCube", "rect": "texture2D"}
COMBINED = {"1d": "sampler1D", "2d": "sampler2D", "3d": "sampler3D", "cube": "samplerCube", "rect": "sampler2D"}
UNSUPPORTED_OPAQUE = re.compile(r"^(?:[iu]?(?:sampler|image)\w+|atomic_uint)$")

LEGACY_CALLS = {
    **{f"texture{d}": "texture" for d in ("1D", "2D", "3D", "Cube")},
    **{f"texture{d}Lod": "textureLod" for d in ("1D", "2D", "3D", "Cube")},
    **{f"texture{d}Proj": "textureProj" for d in ("1D", "2D", "3D")},
    **{f"texture{d}ProjLod": "textureProjLod" for d in ("1D", "2D", "3D")},
    **{f"texture{d}Grad": "textureGrad" for d in ("1D", "2D", "3D", "Cube")},
}
# GL's window y runs up, the framebuffer's down: a y derivative changes sign (the dialect's
# relief_dFdy helpers), so dFdy(gl_FragCoord.y) is 1 as in GL and normals from cross(dFdx, dFdy) face out.
Y_DERIVATIVES = {name: f"relief_{name}" for name in ("dFdy", "dFdyFine", "dFdyCoarse")}
RECT_CALLS = {"texture", "texture2DRect", "textureProj", "texture2DRectProj", "textureSize", "texelFetch"}

QUALIFIERS = {"uniform", "in", "out", "inout", "attribute", "varying", "const", "buffer", "shared", "flat", "smooth",
              "noperspective", "centroid", "sample", "patch", "invariant", "precise", "highp", "mediump", "lowp"}
PRECISION = {"highp", "mediump", "lowp"}
INTERPOLATION = {"flat", "smooth", "noperspective"}
# Words that Vulkan GLSL 4.50 reserves but older programs may use as names.
RESERVED_NAMES = {"sample", "filter", "input", "output", "common", "partition", "active", "resource", "buffer",
                  "shared", "coherent", "volatile", "restrict", "readonly", "writeonly", "patch", "precise",
                  "noperspective", "superp", "sampler", "samplerShadow", "texture1D", "texture2D", "texture3D",
                  "textureCube", "texture", "subroutine", "layout", "smooth", "flat", "centroid"}
DOUBLE_TYPES = {"double": "float", **{f"dvec{n}": f"vec{n}" for n in (2, 3, 4)},
                **{f"dmat{c}": f"mat{c}" for c in (2, 3, 4)},
                **{f"dmat{c}x{r}": f"mat{c}x{r}" for c in (2, 3, 4) for r in (2, 3, 4)}}
# The fixed-function built-ins of GLSL 1.10-1.20 that map onto the project's well-known inputs.
# GLSL 1.10's fixed-function matrices, each with its Inverse, Transpose and InverseTranspose.
COMPAT_MATRICES = ("gl_ModelViewMatrix", "gl_ProjectionMatrix", "gl_ModelViewProjectionMatrix")
COMPAT_VARIANTS = ("", "Inverse", "Transpose", "InverseTranspose")
COMPAT_UNIFORMS = {**{f"{m}{v}": "mat4" for m in COMPAT_MATRICES for v in COMPAT_VARIANTS}, "gl_NormalMatrix": "mat3"}
COMPAT_ATTRIBUTES = {"gl_Vertex": ("vp", "vec4"), "gl_Normal": ("norm", "vec3"),
                     "gl_MultiTexCoord0": ("texCoord", "vec4")}
# A fragment-only program (Shadertoy, glslViewer style) may read these from the full-screen triangle.
FULLSCREEN_VARYINGS = {"v_texcoord": "vec2", "v_position": "vec4", "texCoord": "vec2", "uv": "vec2"}


def safe(name: str) -> str:
    """``name`` as the rewritten program calls it: renamed when Vulkan GLSL reserves it."""
    return f"relief_{name}" if name in RESERVED_NAMES else name


def texture_name(name: str) -> str:
    """The texture binding the dialect declares for sampler ``name``."""
    return f"relief_tex_{name}"


def sampler_name(name: str) -> str:
    """The sampler binding the dialect declares for sampler ``name``."""
    return f"relief_smp_{name}"


def attribute_sources(attribute: str) -> tuple[str, ...]:
    """The stored mesh attributes that vertex input ``attribute`` reads."""
    return DERIVED_ATTRIBUTES[attribute][0] if attribute in DERIVED_ATTRIBUTES else (attribute,)


def attribute_value(attribute: str) -> str:
    """The GLSL expression of vertex input ``attribute`` over the declared ``relief_in_*`` inputs."""
    return DERIVED_ATTRIBUTES[attribute][1] if attribute in DERIVED_ATTRIBUTES else f"relief_in_{attribute}"


def attribute_for(name: str) -> str | None:
    """The mesh attribute a vertex input called ``name`` reads, or None."""
    key = name.lower().replace("_", "")
    for prefix in _PREFIXES:
        if key.startswith(prefix):
            rest = key[len(prefix):]
            for attribute, aliases in ATTRIBUTE_NAMES.items():
                if rest in aliases:
                    return attribute
    return None
