"""Caches: a thread-safe LRU in memory, result files on disk capped in bytes, cache keys."""

from __future__ import annotations

import hashlib
import json
import threading
import time
from collections import OrderedDict
from pathlib import Path
from typing import Any

#: Bumped when the result format changes (part of the cache key).
CACHE_VERSION = 1


class LRU:
    """A small thread-safe LRU mapping."""

    def __init__(self, capacity: int) -> None:
        self.capacity = max(1, capacity)
        self._d: OrderedDict[str, Any] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: str) -> Any:
        with self._lock:
            if key not in self._d:
                return None
            self._d.move_to_end(key)
            return self._d[key]

    def put(self, key: str, value: Any) -> None:
        with self._lock:
            self._d[key] = value
            self._d.move_to_end(key)
            while len(self._d) > self.capacity:
                self._d.popitem(last=False)

    def __len__(self) -> int:
        return len(self._d)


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


def cache_key(kind: str, body: dict) -> str:
    """24 hex digits naming ``body`` of ``kind`` (a prefix of a SHA-256 of its JSON)."""
    blob = json.dumps([CACHE_VERSION, kind, body], sort_keys=True, ensure_ascii=False)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()[:24]
