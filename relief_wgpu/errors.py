"""Errors that reach the user: each says what is wrong, where, and what to do.

The command line prints the message of any :class:`ReliefError` without a
traceback and exits with status 2; everything else is a bug.
"""

from __future__ import annotations


class ReliefError(Exception):
    """Base class of every error the user can cause and fix."""


class ParameterError(ReliefError, ValueError):
    """A parameter is missing, NaN, out of range or of the wrong form."""


class ImageError(ReliefError):
    """An input image is missing, unreadable, empty or of an unusable size."""


class MeshError(ReliefError):
    """A mesh name is unknown or a mesh file is malformed."""


class DeviceError(ReliefError):
    """No usable Vulkan adapter or device."""


class ShaderError(ReliefError):
    """A shader failed to preprocess or compile; the message names file:line."""
