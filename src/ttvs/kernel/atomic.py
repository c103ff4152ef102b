"""Safe output paths: fail before the work, never leave a half-written file, never replace what
is not a regular file.

Every writer writes into a temporary file beside the target (same directory, so the final
:func:`os.replace` is an atomic rename on one file system) and renames it over the target only
when writing succeeded. Three kinds of target are treated differently:

- a *special file* (``/dev/null``, a FIFO, a character device): the data is written *through* it
  (the finished temporary file, kept in the system's temporary folder, is copied into the opened
  target), so ``-o /dev/null`` works and ``/dev/null`` stays a device;
- a *symlink*: the file it points to is written (atomically), the link itself stays;
- a name longer than the file system allows (``NAME_MAX``, 255 bytes on most): one clear line. The
  temporary name is shortened so that every legal name can be written.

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
import shutil
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ttvs.errors import OutputError, TtvsError

logger = logging.getLogger(__name__)

#: Marker in temporary file names, ``.NAME.tmp-XXXXXXXX.EXT``.
TMP_MARK = ".tmp-"

#: Length of the random part :func:`tempfile.mkstemp` adds to a name.
_RANDOM_LEN = 8

#: NAME_MAX where the file system does not say (Linux, macOS, Windows all use 255).
_DEFAULT_NAME_MAX = 255


def name_max(directory: str | os.PathLike[str]) -> int:
    """Longest file name in bytes the file system of ``directory`` accepts (``NAME_MAX``)."""
    try:
        return int(os.pathconf(os.fspath(directory), "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return _DEFAULT_NAME_MAX


def _name_bytes(name: str) -> int:
    return len(os.fsencode(name))


def _check_name(name: str, parent: Path) -> None:
    """:class:`OutputError` for a file name longer than the file system allows."""
    n = _name_bytes(name)
    if n > _DEFAULT_NAME_MAX or n > name_max(parent if parent.is_dir() else "."):
        limit = name_max(parent) if parent.is_dir() else _DEFAULT_NAME_MAX
        raise OutputError(
            f"cannot write {name[:40]!r}...: the file name is {n} bytes, longer than the "
            f"{limit} this file system allows; use a shorter name"
        )


def is_special(path: str | os.PathLike[str]) -> bool:
    """True for an existing file that is neither a regular file nor a folder (device, FIFO,
    socket), following symlinks."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def real_target(path: str | os.PathLike[str]) -> Path:
    """The file a write to ``path`` must change: ``path`` itself, or what its symlinks point to."""
    p = Path(os.fspath(path)).expanduser()
    return Path(os.path.realpath(p)) if p.is_symlink() else p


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
        or is not a directory, the directory or an existing file is not writable, the name is
        longer than the file system allows.
    """
    raw = os.fspath(path)
    if not str(raw).strip():
        raise OutputError("empty output path; give a file name")
    p = Path(raw).expanduser()
    _check_name(p.name, p.parent)
    real = real_target(p)
    if p.is_symlink() and real.is_symlink():  # realpath stops inside a loop of links
        raise OutputError(f"cannot write {str(p)!r}: it is a loop of symlinks")
    if real.is_dir():
        raise OutputError(f"output path {str(p)!r} is a directory; give a file name")
    if is_special(real):  # written through, never replaced: only the file itself must be writable
        if not os.access(real, os.W_OK):
            raise OutputError(f"cannot write {str(p)!r}: it is not writable")
        return p
    parent = real.parent
    if not parent.exists():
        raise OutputError(
            f"cannot write {str(p)!r}: directory {str(parent)!r} does not exist; create it first"
        )
    if not parent.is_dir():
        raise OutputError(f"cannot write {str(p)!r}: {str(parent)!r} is not a directory")
    _check_name(real.name, parent)
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {str(p)!r}: directory {str(parent)!r} is not writable")
    if real.exists() and not os.access(real, os.W_OK):
        raise OutputError(f"cannot write {str(p)!r}: the existing file is read-only")
    return p


def temp_prefix(target: Path, suffix: str, stem: str | None = None) -> str:
    """``.STEM.tmp-`` for a temporary file beside ``target``, ``STEM`` cut so that the whole
    temporary name (prefix, 8 random characters, ``suffix``) fits the file system's ``NAME_MAX``.

    >>> temp_prefix(Path("/tmp/out.wav"), ".wav")
    '.out.tmp-'
    >>> len(temp_prefix(Path("/tmp/" + "a" * 240 + ".wav"), ".wav")) + 8 + 4 <= 255
    True
    """
    stem = target.stem if stem is None else stem
    room = name_max(target.parent) - _name_bytes(f".{TMP_MARK}{suffix}") - _RANDOM_LEN
    raw = os.fsencode(stem)
    if len(raw) > room:
        # cut on a character boundary of the file system encoding
        stem = os.fsdecode(raw[: max(room, 0)].decode("utf-8", "ignore").encode("utf-8"))
    return f".{stem}{TMP_MARK}"


def _default_mode(base: int = 0o666) -> int:
    """File mode a plain ``open(path, "w")`` would give: ``0o666`` minus the umask (``base``
    0o777: the mode of a plain ``os.mkdir``)."""
    # /proc avoids the set-and-restore dance of os.umask(), which is not thread-safe.
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return base & ~int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return base & ~mask


def _as_output_error(e: BaseException, target: Path) -> BaseException:
    if isinstance(e, OSError) and not isinstance(e, TtvsError):
        return OutputError(f"cannot write {str(target)!r}: {e.strerror or e}")
    return e


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str], suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path for ``path``; on success it becomes ``path``.

    The temporary name is ``.STEM.tmp-XXXXXXXX`` + ``suffix`` (default: the real extension of
    ``path``, so libraries that choose a format from the extension, such as PyAV, matplotlib or
    soundfile, still work). On any exception (``KeyboardInterrupt`` and ``SystemExit`` included)
    the temporary file is deleted and the exception propagates; :class:`OSError` becomes
    :class:`OutputError` with one line. The temporary file exists (empty) when the block starts;
    writers may replace or truncate it.

    A special file (``/dev/null``, a FIFO) is written through, a symlink's target is replaced
    (the link stays); see the module docstring.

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
    shown = check_writable(path)
    target = real_target(shown)
    ext = target.suffix if suffix is None else suffix
    special = is_special(target)
    try:
        if special:  # the device's folder may not be writable (/dev): keep the temporary elsewhere
            fd, tmp_name = tempfile.mkstemp(prefix=f".ttvs{TMP_MARK}", suffix=ext)
        else:
            fd, tmp_name = tempfile.mkstemp(
                prefix=temp_prefix(target, ext), suffix=ext, dir=target.parent
            )
    except OSError as e:
        raise OutputError(f"cannot write {str(shown)!r}: {e.strerror or e}") from e
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        if not tmp.exists():
            raise OutputError(f"cannot write {str(shown)!r}: the writer produced no file")
        if special:
            with open(tmp, "rb") as src, open(target, "wb") as dst:
                shutil.copyfileobj(src, dst, 1 << 20)
            tmp.unlink()
        else:
            # mkstemp creates 0600; give the result the mode an ordinary write would have.
            mode = target.stat().st_mode & 0o777 if target.exists() else _default_mode()
            os.chmod(tmp, mode)
            os.replace(tmp, target)
    except BaseException as e:
        with contextlib.suppress(OSError):
            tmp.unlink()
        err = _as_output_error(e, shown)
        if err is not e:
            raise err from e
        raise
    logger.debug("wrote %s", shown)


@contextlib.contextmanager
def atomic_folder(path: str | os.PathLike[str], stale: str = "*") -> Iterator[Path]:
    """Yield a temporary folder beside ``path``; on success it becomes the folder ``path``.

    A folder that already exists is updated in place: its entries matching the glob ``stale``
    are deleted and the new files moved in, so anything else the user put there stays. On any
    exception the temporary folder is removed; :class:`OSError` becomes :class:`OutputError`.

    Parameters
    ----------
    path : str or PathLike
        The folder to create or update; its parent must exist.
    stale : str
        Glob of the entries of an existing folder that the new contents replace.

    Yields
    ------
    Path
        The temporary folder to fill.
    """
    shown = Path(os.fspath(path)).expanduser()
    target = real_target(shown)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=temp_prefix(target, "", target.name), dir=target.parent))
    except OSError as e:
        raise OutputError(f"cannot write {str(shown)!r}: {e.strerror or e}") from e
    try:
        yield tmp
        if target.is_dir():
            for old in target.glob(stale):
                old.unlink()
            for f in tmp.iterdir():
                os.replace(f, target / f.name)
            tmp.rmdir()
        else:
            # mkdtemp creates 0700: a new folder gets the mode os.mkdir would give it
            os.chmod(tmp, _default_mode(0o777))
            os.replace(tmp, target)
    except BaseException as e:
        shutil.rmtree(tmp, ignore_errors=True)
        err = _as_output_error(e, shown)
        if err is not e:
            raise err from e
        raise
    logger.debug("wrote %s", shown)


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_output`); returns the path."""
    with atomic_output(path) as tmp:
        tmp.write_bytes(data)
    return Path(os.fspath(path))


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` as UTF-8 to ``path`` atomically (see :func:`atomic_output`)."""
    with atomic_output(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(os.fspath(path))
