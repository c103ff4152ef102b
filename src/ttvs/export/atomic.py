"""Safe output paths for the exporters: the kernel's :mod:`ttvs.kernel.atomic`, re-exported.

Kept so that ``from ttvs.export.atomic import atomic_output`` keeps working; the one
implementation is in the kernel (the face stage and the speech model cache use it too).
"""

from __future__ import annotations

from ttvs.kernel.atomic import (
    TMP_MARK,
    atomic_folder,
    atomic_output,
    check_writable,
    is_special,
    real_target,
    write_bytes,
    write_text,
)

__all__ = [
    "TMP_MARK",
    "atomic_folder",
    "atomic_output",
    "check_writable",
    "is_special",
    "real_target",
    "write_bytes",
    "write_text",
]
