"""Safe output paths: fail before the work, and never leave a half-written file behind.

Every writer in :mod:`ttvs.export` writes into a temporary file beside the target (same directory,
so the final :func:`os.replace` is an atomic rename on one file system) and renames it over the
target only when writing succeeded.

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> with atomic_output(d / "out.txt") as tmp:
...     _ = tmp.write_text("hello")
>>> (d / "out.txt").read_text(), sorted(p.name for p in d.iterdir())
('hello', ['out.txt'])
"""

from __future__ import annotations

import contextlib
import logging
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ttvs.errors import OutputError, TtvsError

logger = logging.getLogger(__name__)

#: Marker in temporary file names, ``.NAME.tmp-XXXXXXXX.EXT``.
TMP_MARK = ".tmp-"


def check_writable(path: str | os.PathLike[str]) -> Path:
    """Check that ``path`` can be created or replaced; call it before doing expensive work.

    Parameters
    ----------
    path : str or PathLike
        The output file.

    Returns
    -------
    Path
        ``path`` with ``~`` expanded.

    Raises
    ------
    OutputError
        One line naming the path and the reason: it is a directory, its directory does not exist
        or is not a directory, the directory or an existing file is not writable.
    """
    raw = os.fspath(path)
    if not str(raw).strip():
        raise OutputError("empty output path; give a file name")
    p = Path(raw).expanduser()
    if p.is_dir():
        raise OutputError(f"output path {str(p)!r} is a directory; give a file name")
    parent = p.parent
    if not parent.exists():
        raise OutputError(
            f"cannot write {str(p)!r}: directory {str(parent)!r} does not exist; create it first"
        )
    if not parent.is_dir():
        raise OutputError(f"cannot write {str(p)!r}: {str(parent)!r} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {str(p)!r}: directory {str(parent)!r} is not writable")
    if p.exists() and not os.access(p, os.W_OK):
        raise OutputError(f"cannot write {str(p)!r}: the existing file is read-only")
    return p


def _default_mode() -> int:
    """File mode a plain ``open(path, "w")`` would give: ``0o666`` minus the umask."""
    # /proc avoids the set-and-restore dance of os.umask(), which is not thread-safe.
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return 0o666 & ~int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str], suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it over ``path``.

    The temporary name is ``.STEM.tmp-XXXXXXXX`` + ``suffix`` (default: the real extension of
    ``path``, so libraries that choose a format from the extension, such as PyAV, matplotlib or
    soundfile, still work). On any exception the temporary file is deleted and the exception
    propagates; :class:`OSError` becomes :class:`OutputError` with one line. The temporary file
    exists (empty) when the block starts; writers may replace or truncate it.

    Parameters
    ----------
    path : str or PathLike
        The final output file (checked with :func:`check_writable` first).
    suffix : str, optional
        Extension for the temporary file, e.g. ``".mp4"``; default ``Path(path).suffix``.

    Yields
    ------
    Path
        The temporary file to write.
    """
    target = check_writable(path)
    ext = target.suffix if suffix is None else suffix
    try:
        fd, tmp_name = tempfile.mkstemp(
            prefix=f".{target.stem}{TMP_MARK}", suffix=ext, dir=target.parent
        )
    except OSError as e:
        raise OutputError(f"cannot write {str(target)!r}: {e.strerror or e}") from e
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        if not tmp.exists():
            raise OutputError(f"cannot write {str(target)!r}: the writer produced no file")
        # mkstemp creates 0600; give the result the mode an ordinary write would have.
        mode = target.stat().st_mode & 0o777 if target.exists() else _default_mode()
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException as e:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(e, OSError) and not isinstance(e, TtvsError):
            raise OutputError(f"cannot write {str(target)!r}: {e.strerror or e}") from e
        raise
    logger.debug("wrote %s", target)
