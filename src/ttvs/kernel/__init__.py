"""The shared kernel's helpers: small modules every stage may import (stages never import each
other, so what several stages need lives here once instead of being copied into each).

- :mod:`ttvs.kernel.atomic` -- atomic file writes (temporary file beside the target, renamed on
  success), written *through* special files (``/dev/null``, FIFOs), symlinks followed;
- :mod:`ttvs.kernel.paths` -- output safety: an output may never be one of the inputs or another
  output (same path, hard link or symlink);
- :mod:`ttvs.kernel.audio` -- reading an audio file as mono float32;
- :mod:`ttvs.kernel.pinyin` -- the official pinyin scheme: initials, finals, the y/w spellings,
  the abbreviations and the initial/final split.

Kernel modules import only the other kernel modules (``ttvs.errors``, ``ttvs.types``, ...), never a
stage (an import-linter contract in ``pyproject.toml``).
"""
