"""Helpers around native libraries (LiteRT, MediaPipe) that write log lines straight to fd 2."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator


@contextlib.contextmanager
def quiet_stderr() -> Iterator[None]:
    """Silence file descriptor 2 for the block: native libraries' ``INFO:``/``W0000`` lines.

    Python-level ``sys.stderr`` writes inside the block are silenced too; use it only around the
    native call (model loading, a detector run), never around code that reports errors.
    """
    try:
        saved = os.dup(2)
    except OSError:
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
