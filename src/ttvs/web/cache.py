"""Caches: an LRU in memory bounded in bytes, and result files on disk capped in bytes."""

from __future__ import annotations

import sys
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np


class LRU:
    """A thread-safe LRU mapping bounded in entries and, when ``max_bytes`` is set, in bytes.

    Each entry is put with its size (:func:`deep_nbytes` of the value, or the caller's figure);
    the least recently used entries go first until both bounds hold. An entry larger than the
    whole byte budget is not kept at all (the caller still has it).
    """

    def __init__(self, capacity: int, max_bytes: int | None = None) -> None:
        self.capacity = max(1, capacity)
        self.max_bytes = max_bytes
        self._d: OrderedDict[str, tuple[Any, int]] = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()

    def get(self, key: str) -> Any:
        with self._lock:
            hit = self._d.get(key)
            if hit is None:
                return None
            self._d.move_to_end(key)
            return hit[0]

    def put(self, key: str, value: Any, nbytes: int = 0) -> bool:
        """Keep ``value`` (``nbytes`` large); False when it alone is over the byte budget."""
        with self._lock:
            old = self._d.pop(key, None)
            if old is not None:
                self._bytes -= old[1]
            if self.max_bytes is not None and nbytes > self.max_bytes:
                return False
            self._d[key] = (value, nbytes)
            self._bytes += nbytes
            while len(self._d) > self.capacity or (
                self.max_bytes is not None and self._bytes > self.max_bytes
            ):
                _k, (_v, n) = self._d.popitem(last=False)
                self._bytes -= n
            return True

    def pop(self, key: str) -> Any:
        with self._lock:
            hit = self._d.pop(key, None)
            if hit is None:
                return None
            self._bytes -= hit[1]
            return hit[0]

    @property
    def total_bytes(self) -> int:
        """The summed sizes of the entries kept."""
        return self._bytes

    def __len__(self) -> int:
        return len(self._d)


#: Leaves counted by ``sys.getsizeof`` alone (once each: small ints and names are shared).
_ATOMS = frozenset({str, bytes, bytearray, int, float, bool, complex, np.float64, np.int64})
#: Objects shared by everything (classes, modules, functions): owned by nobody.
_SHARED = (type, ModuleType, Callable)


def deep_nbytes(obj: Any) -> int:
    """Approximate bytes held by ``obj`` and everything it references (each object once).

    NumPy arrays count their buffer (views count their base once); dataclasses, dicts,
    lists, tuples and sets are walked; other objects count ``sys.getsizeof``. Types,
    modules and functions are shared, not owned, and count nothing.

    >>> deep_nbytes(np.zeros((1000, 8))) >= 64_000
    True
    """
    seen: set[int] = set()
    total = 0
    stack = [obj]
    atoms, containers = _ATOMS, (list, tuple, set, frozenset)
    while stack:
        o = stack.pop()
        t = type(o)
        if o is None or id(o) in seen:
            continue
        seen.add(id(o))
        if t in atoms:  # the common leaves first
            total += sys.getsizeof(o)
            continue
        if isinstance(o, _SHARED):
            continue
        if t is np.ndarray:
            base = o
            while isinstance(base.base, np.ndarray):
                base = base.base
            if base is not o:  # a view: its header here, the buffer once with its base
                stack.append(base)
                total += 112
            else:
                total += o.nbytes + 112
            continue
        total += sys.getsizeof(o)
        if t is dict:
            stack.extend(o.keys())
            stack.extend(o.values())
        elif t in containers:
            stack.extend(o)
        else:
            d = getattr(o, "__dict__", None)
            if d is not None:
                stack.append(d)
            for name in getattr(t, "__slots__", ()):
                stack.append(getattr(o, name, None))
    return total


class FileCache:
    """Result files under generated names in one folder, at most ``cap_bytes`` in all."""

    def __init__(self, root: Path, cap_bytes: int) -> None:
        self.root = root
        self.cap_bytes = cap_bytes
        self._lock = threading.Lock()
        root.mkdir(parents=True, exist_ok=True)

    def path(self, name: str) -> Path:
        # Only generated names reach here (ids from hashes, fixed extensions).
        return self.root / name

    def tmp_path(self, name: str) -> Path:
        return self.root / f".tmp-{threading.get_ident()}-{time.monotonic_ns()}-{name}"

    def commit(self, tmp: Path, name: str) -> Path:
        final = self.path(name)
        tmp.replace(final)
        self.trim(keep=final)
        return final

    def trim(self, keep: Path | None = None) -> None:
        """Delete the least recently written files until the folder is under the cap."""
        with self._lock:
            files = [p for p in self.root.iterdir() if p.is_file() and not p.name.startswith(".")]
            sizes = {p: p.stat().st_size for p in files}
            total = sum(sizes.values())
            for p in sorted(files, key=lambda q: q.stat().st_mtime):
                if total <= self.cap_bytes:
                    break
                if p == keep:
                    continue
                total -= sizes[p]
                p.unlink(missing_ok=True)

    def total_bytes(self) -> int:
        return sum(p.stat().st_size for p in self.root.iterdir() if p.is_file())
