"""The exception hierarchy of ttvs.

Every error a user can cause is a :class:`TtvsError`; the CLI prints its message as one line on
stderr and exits with :attr:`TtvsError.exit_code` (2 for usage errors, 1 for the rest). Anything
else escaping is a bug.
"""

from __future__ import annotations

import re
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


def flag_of(field: str) -> str:
    """The command-line option of a parameter: ``beta0_if`` -> ``--beta0-if``.

    >>> flag_of("lead_ms")
    '--lead-ms'
    """
    return "--" + field.replace("_", "-")


class OptionError(UsageError):
    """A bad option value whose message names options the way the caller spelled them.

    The message is a template with ``{field}`` placeholders: ``str(exc)`` fills them with the
    field names of Python and the web API's JSON (``paper``, ``lead_ms``); the CLI prints
    :meth:`as_flags`, the options the user typed (``--paper``, ``--lead-ms``).

    >>> e = OptionError("{paper} has no visual lead; drop {lead_ms} 40")
    >>> str(e), e.as_flags()
    ('paper has no visual lead; drop lead_ms 40', '--paper has no visual lead; drop --lead-ms 40')
    """

    def __init__(self, template: str) -> None:
        self.template = template
        super().__init__(self._spelled(lambda f: f))

    def _spelled(self, name) -> str:
        fields = re.findall(r"\{(\w+)\}", self.template)
        try:
            text = self.template.format(**{f: name(f) for f in fields})
        except (KeyError, ValueError, IndexError):  # a stray brace: the template as it is
            text = self.template
        return one_line(text, 300)

    def as_flags(self) -> str:
        """The message with every field written as its command-line option."""
        return self._spelled(flag_of)


class RangeError(OptionError):
    """An option value outside its range (``lead_ms=-5 is out of range: use 0-250``).

    Parameters
    ----------
    field : str
        The parameter's name (``fps``, ``beta0_if``, ``size``).
    value : object
        The value given.
    allowed : str
        What to use instead (``1-240``, ``0-0.5, 0.5 excluded``).

    >>> RangeError("lead_ms", -5.0, "0-250").as_flags()
    '--lead-ms=-5 is out of range: use 0-250'
    """

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field, self.value, self.allowed = field, value, allowed
        v = value
        shown = f"{v:g}" if isinstance(v, int | float) and not isinstance(v, bool) else repr(v)
        text = f"={shown} is out of range: use {allowed}".replace("{", "{{").replace("}", "}}")
        super().__init__("{" + field + "}" + text)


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
