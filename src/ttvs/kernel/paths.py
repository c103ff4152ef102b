"""Output safety: an output is never one of the inputs, nor another output of the same run.

Two names are the same file when their resolved paths (symlinks, ``..``, ``~``) are equal, or when
both exist and are one file (:func:`os.path.samefile`: same device and inode, so hard links and
case-insensitive file systems count too). Special files (``/dev/null``, FIFOs) are written
through, never replaced, so they may be named more than once.

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> (d / "me.jpg").write_bytes(b"photo")
5
>>> check_distinct(
...     {"-o": d / "f.json", "--preview": d / "me.jpg"}, {"PHOTO": d / "me.jpg"}
... )  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ttvs.errors.UsageError: --preview ... is also the PHOTO ...: ttvs never writes over its own ...
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from ttvs.errors import InputError, UsageError
from ttvs.kernel.atomic import is_special, name_max

PathLike = str | os.PathLike[str]


def _resolved(path: PathLike) -> Path:
    return Path(os.path.realpath(Path(os.fspath(path)).expanduser()))


def same_file(a: PathLike, b: PathLike) -> bool:
    """True when ``a`` and ``b`` name one file (same resolved path, or same device and inode).

    >>> same_file("/tmp/x/../y", "/tmp/y")
    True
    """
    try:
        if _resolved(a) == _resolved(b):
            return True
        return os.path.exists(a) and os.path.exists(b) and os.path.samefile(a, b)
    except (OSError, ValueError):
        return False


def check_distinct(
    outputs: Mapping[str, PathLike | None], inputs: Mapping[str, PathLike | None] | None = None
) -> None:
    """Refuse a run whose output would overwrite one of its inputs or another output.

    Parameters
    ----------
    outputs : mapping of str to path or None
        What the run writes, keyed by how the user named it (``"-o"``, ``"--visemes"``);
        ``None`` entries are ignored.
    inputs : mapping of str to path or None, optional
        What the run reads (``"PHOTO"``, ``"--face"``, ``"--audio"``).

    Raises
    ------
    UsageError
        One line naming both: an output is also an input, or two outputs are one file.
    """
    outs = [(k, v) for k, v in outputs.items() if v is not None and os.fspath(v) != ""]
    ins = [(k, v) for k, v in (inputs or {}).items() if v is not None and os.fspath(v) != ""]
    for i, (label, out) in enumerate(outs):
        if is_special(out):  # written through (/dev/null, a FIFO): nothing is replaced
            continue
        for in_label, src in ins:
            if same_file(out, src):
                raise UsageError(
                    f"{label} {os.fspath(out)!r} is also the {in_label} {os.fspath(src)!r}: ttvs "
                    "never writes over its own input; give another file name"
                )
        for other_label, other in outs[i + 1 :]:
            if same_file(out, other):
                raise UsageError(
                    f"{label} {os.fspath(out)!r} and {other_label} {os.fspath(other)!r} are the "
                    "same file; give each output its own name"
                )


def check_names(paths: Mapping[str, PathLike | None]) -> None:
    """Refuse a path with a component longer than the file system's ``NAME_MAX`` in one line
    (the operating system would answer ``File name too long`` from deep inside a reader).

    Raises
    ------
    InputError
        Naming the option and the length.
    """
    for label, path in paths.items():
        if path is None:
            continue
        p = Path(os.fspath(path))
        for part in p.parts:
            n = len(os.fsencode(part))
            if n > 255 or n > name_max(p.parent if p.parent.is_dir() else "."):
                raise InputError(
                    f"{label} {part[:40]!r}...: the file name is {n} bytes, longer than a file "
                    "name can be on this file system"
                )
