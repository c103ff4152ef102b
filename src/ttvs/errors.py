"""The exception hierarchy of ttvs.

Every error a user can cause is a :class:`TtvsError`; the CLI prints its message as one line on
stderr and exits with :attr:`TtvsError.exit_code` (2 for usage errors, 1 for the rest). Anything
else escaping is a bug.
"""

from __future__ import annotations

from pathlib import Path


def one_line(text: str, limit: int | None = None) -> str:
    """``text`` with line breaks and other control characters escaped (``\\n``), cut to
    ``limit`` characters: a key or file name from a hostile file keeps the message one line.

    >>> one_line("a\\nb"), one_line("x" * 10, 6)
    ('a\\\\nb', 'xxx...')
    """
    if not text.isprintable():
        text = "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in text)
    if limit is not None and len(text) > limit:
        text = text[: limit - 3] + "..."
    return text


class TtvsError(Exception):
    """Root of all errors ttvs reports to a user."""

    exit_code = 1


class UsageError(TtvsError):
    """A bad option value (fps <= 0, alpha outside [0, 0.5), an unknown engine, ...)."""

    exit_code = 2


class InputError(TtvsError):
    """Bad content: empty or non-Chinese text, unknown pinyin, a text over the length limit."""


class DataFileError(TtvsError):
    """A data or user file (profile, face JSON, alignment, ``.fap``) that cannot be used.

    Parameters
    ----------
    file : str or Path
        The offending file.
    message : str
        What is wrong with it.
    row : str or int, optional
        The row, key or line where the problem is.
    """

    def __init__(self, file: str | Path, message: str, row: str | int | None = None) -> None:
        where = one_line(str(file)) + (f" ({one_line(str(row), 60)})" if row is not None else "")
        super().__init__(f"{where}: {message}")
        self.file = str(file)
        self.row = row


class AudioFileError(DataFileError, InputError):
    """An audio file (a recording to speak with, audio to mux) that cannot be read or used.

    Both a :class:`DataFileError` (it names the file) and an :class:`InputError` (it is the
    user's content), so callers of either reader keep catching what they caught.
    """


class FaceError(TtvsError):
    """A photo or face model that cannot be used (no face found, corrupt, too large)."""


class EngineError(TtvsError):
    """A speech engine that is missing or failed (model package not installed, bad audio)."""


class OutputError(TtvsError):
    """An output path that cannot be written, or an unsupported output format."""
