"""Pipeline jobs: bounded concurrency, a first-come-first-served queue, timeouts.

Loop-agnostic: threading primitives only, so the limiter works under any event loop (and the
test client's).
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from ttvs.web.errors import ApiError


class JobLimiter:
    """At most ``max_jobs`` pipeline jobs run at once in worker threads; ``max_queue`` wait."""

    def __init__(self, max_jobs: int, max_queue: int) -> None:
        self.max_jobs = max_jobs
        self.max_queue = max_queue
        self._slots = threading.BoundedSemaphore(max_jobs)
        self._lock = threading.Lock()
        self._waiting = 0
        self._running = 0
        self._queue: deque[object] = deque()
        self._executor = concurrent.futures.ThreadPoolExecutor(
            max_workers=max_jobs, thread_name_prefix="ttvs-job"
        )

    @property
    def running(self) -> int:
        return self._running

    def _release(self, _fut: object = None) -> None:
        with self._lock:
            self._running -= 1
        self._slots.release()

    def submit(self, fn: Callable[[], Any]) -> concurrent.futures.Future:
        """Start ``fn`` in a worker once a slot is free (the caller holds the slot)."""
        fut = self._executor.submit(fn)
        fut.add_done_callback(self._release)
        return fut

    async def acquire(self, deadline: float) -> None:
        """Take a slot, waiting until ``deadline`` (monotonic); 503 if the queue is full."""
        with self._lock:
            if self._waiting >= self.max_queue and (
                self._running >= self.max_jobs or self._waiting > 0
            ):
                raise ApiError(
                    503, "server busy: too many jobs; retry shortly", {"Retry-After": "2"}
                )
            self._waiting += 1
            ticket = object()
            self._queue.append(ticket)
        try:
            # first come, first served: only the head of the queue may take a free slot
            while not (self._queue[0] is ticket and self._slots.acquire(blocking=False)):
                if time.monotonic() >= deadline:
                    raise ApiError(504, "timed out waiting for a free job slot")
                await asyncio.sleep(0.005)
            with self._lock:
                self._running += 1
        finally:
            with self._lock:
                self._waiting -= 1
                self._queue.remove(ticket)

    def give_back(self) -> None:
        """Return a slot taken by :meth:`acquire` without submitting a job."""
        with self._lock:
            self._running -= 1
        self._slots.release()

    def shutdown(self) -> None:
        self._executor.shutdown(wait=False, cancel_futures=True)
