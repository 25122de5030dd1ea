"""A small, thread-safe memo keyed by content: the bytes of the arrays (and the values) a result is made of.

During a drag the studio analyses many layouts that share most of their numbers with the previous one,
and a release (or an undo, a redo, a new tab) analyses a layout it has just analysed. Results here are
looked up by what they are computed from, never by object identity, so a result is reused exactly when
recomputing it would give the same bits: the key holds every input byte, dtype and shape.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

import numpy as np

__all__ = ["ContentMemo", "array_key"]

T = TypeVar("T")


def array_key(*arrays: np.ndarray) -> tuple:
    """Return a hashable key holding every byte, the dtype and the shape of each array."""
    return tuple((a.dtype.str, a.shape, np.ascontiguousarray(a).tobytes()) for a in arrays)


class ContentMemo(Generic[T]):
    """Least-recently-used memo of at most ``maxsize`` results, safe to share between threads.

    The computation runs outside the lock (two threads asking for the same missing key both compute it,
    and both get equal results); only the dictionary is guarded.
    """

    def __init__(self, maxsize: int) -> None:
        if maxsize < 1:
            raise ValueError(f"maxsize must be >= 1, got {maxsize!r}")
        self._maxsize = maxsize
        self._items: OrderedDict[Hashable, T] = OrderedDict()
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def get(self, key: Hashable, compute: Callable[[], T]) -> T:
        """Return the result stored under ``key``, computing and storing it when absent."""
        with self._lock:
            value = self._items.get(key)
            if value is not None:
                self._items.move_to_end(key)
                self.hits += 1
                return value
        value = compute()
        with self._lock:
            self.misses += 1
            self._items[key] = value
            self._items.move_to_end(key)
            while len(self._items) > self._maxsize:
                self._items.popitem(last=False)
        return value

    def clear(self) -> None:
        """Forget every stored result (tests use it to get the full computation)."""
        with self._lock:
            self._items.clear()
            self.hits = 0
            self.misses = 0

    def __len__(self) -> int:
        return len(self._items)
