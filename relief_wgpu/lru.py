"""A cache bounded by bytes: the least recently used entries go first when a new one would not fit.

The Renderer keeps GPU textures by key (height maps, per-depth-scale surface maps, render
targets); without a bound a long session (a batch over many depth scales, a viewer resized or
re-tuned for an hour) grows without end. Dropping the last reference to a wgpu texture frees it.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterable
from typing import Generic, TypeVar

V = TypeVar("V")

BYTES_PER_TEXEL = {"r8unorm": 1, "r16float": 2, "r32float": 4, "rg16float": 4, "rg32float": 8, "rgba8unorm": 4,
                   "rgba8unorm-srgb": 4, "rgba16float": 8, "rgba32float": 16, "depth32float": 4}


def texture_bytes(texture: object | None) -> int:
    """GPU bytes of a wgpu texture (its mip chain counted as a third more)."""
    if texture is None:
        return 0
    w, h, layers = texture.size
    base = w * h * layers * BYTES_PER_TEXEL.get(str(texture.format), 16)
    return base * 4 // 3 if texture.mip_level_count > 1 else base


def textures_bytes(textures: Iterable[object | None]) -> int:
    """The bytes of several textures."""
    return sum(texture_bytes(t) for t in textures)


class LruCache(Generic[V]):
    """A mapping whose entries' sizes (``size_of``) add up to at most ``budget`` bytes, the most
    recently used entry always kept."""

    def __init__(self, budget: int, size_of: Callable[[V], int]) -> None:
        self.budget = budget
        self.size_of = size_of
        self._entries: OrderedDict[Hashable, V] = OrderedDict()

    def __contains__(self, key: Hashable) -> bool:
        return key in self._entries

    def __getitem__(self, key: Hashable) -> V:
        self._entries.move_to_end(key)
        return self._entries[key]

    def __setitem__(self, key: Hashable, value: V) -> None:
        self._entries[key] = value
        self._entries.move_to_end(key)
        self.trim()

    def __len__(self) -> int:
        return len(self._entries)

    def keys(self) -> list[Hashable]:
        """The keys, least recently used first."""
        return list(self._entries)

    def discard(self, key: Hashable) -> None:
        """Drop ``key``'s entry if there is one."""
        self._entries.pop(key, None)

    @property
    def bytes(self) -> int:
        """The entries' total size (sizes can grow after insertion: maps built on demand)."""
        return sum(self.size_of(v) for v in self._entries.values())

    def trim(self) -> None:
        """Drop the least recently used entries until the rest fit the budget (keeping the newest)."""
        while len(self._entries) > 1 and self.bytes > self.budget:
            self._entries.popitem(last=False)
