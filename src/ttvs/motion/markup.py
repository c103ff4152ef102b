"""Expression names, the ``--expression NAME[:INTENSITY]`` spec and the inline text markup.

Markup (documented in the README): ``[joy]`` or ``[joy:0.6]`` starts an expression, ``[/joy]`` or
``[/]`` ends it; an expression without a closing tag lasts until the next tag or the end of the
text. Tags are removed before the text front end sees the text, so they are never spoken. Any
other ``[word]`` of ASCII letters is refused (a mistyped tag would otherwise be read out or
silently dropped); brackets around anything else are left to the text front end.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ttvs.errors import UsageError

#: The six MPEG-4 expressions (FAP 2's expression_select 1-6) and neutral (0).
EXPRESSIONS: tuple[str, ...] = ("joy", "sadness", "anger", "fear", "disgust", "surprise", "neutral")
MAX_INTENSITY = 2.0

_TAG = re.compile(r"\[(/?)([A-Za-z]*)(?::([^\]]*))?\]")
#: Sentence-final marks (ASCII after NFKC, and the full-width forms before it).
_SENTENCE_END = re.compile(r"[。.!?！？｡‼⁇⁈⁉\n]+")
_CJK = re.compile(r"[\u3400-\u9fff\uf900-\ufaff]")


@dataclass(frozen=True, slots=True)
class Mark:
    """An expression over ``clean_text[start:end]`` (character offsets in the stripped text)."""

    expression: str
    intensity: float
    start: int
    end: int


def parse_expression(spec: str) -> tuple[str, float]:
    """``"joy"`` -> ``("joy", 1.0)``; ``"surprise:0.5"`` -> ``("surprise", 0.5)``.

    Raises :class:`UsageError` for an unknown name or an intensity outside ``[0, 2]``.

    >>> parse_expression("Anger:0.7")
    ('anger', 0.7)
    """
    name, _, level = str(spec).strip().partition(":")
    name = name.strip().lower()
    if name not in EXPRESSIONS:
        raise UsageError(f"unknown expression {name!r}; choose one of: " + ", ".join(EXPRESSIONS))
    if not level.strip():
        return name, 1.0
    try:
        value = float(level)
    except ValueError:
        raise UsageError(f"expression intensity {level!r} is not a number") from None
    if not (0.0 <= value <= MAX_INTENSITY):
        raise UsageError(f"expression intensity {value:g} must be between 0 and {MAX_INTENSITY:g}")
    return name, value


def strip_markup(text: str) -> tuple[str, tuple[Mark, ...]]:
    """Remove the expression tags; return the clean text and the marked spans in it.

    >>> strip_markup("[joy]你好[/joy]，再见")
    ('你好，再见', (Mark(expression='joy', intensity=1.0, start=0, end=2),))
    >>> strip_markup("你好[sadness:0.5]再见")[1][0].start
    2
    """
    out: list[str] = []
    marks: list[Mark] = []
    open_: tuple[str, float, int] | None = None
    pos = 0  # length of the clean text so far
    last = 0
    for m in _TAG.finditer(text):
        closing, name, level = m.group(1), m.group(2).lower(), m.group(3)
        if not closing and not name:
            continue  # "[]" or "[:x]": not a tag, leave it to the text front end
        if name and name not in EXPRESSIONS:
            raise UsageError(
                f"unknown expression tag {m.group(0)} in the text; tags are "
                + ", ".join(f"[{e}]" for e in EXPRESSIONS)
                + " (end a span with [/] or [/name])"
            )
        chunk = text[last : m.start()]
        out.append(chunk)
        pos += len(chunk)
        last = m.end()
        if open_ is not None and (closing or name):
            if pos > open_[2]:
                marks.append(Mark(open_[0], open_[1], open_[2], pos))
            open_ = None
        if not closing:
            expr, intensity = parse_expression(name + (f":{level}" if level is not None else ""))
            open_ = (expr, intensity, pos)
    chunk = text[last:]
    out.append(chunk)
    pos += len(chunk)
    if open_ is not None and pos > open_[2]:
        marks.append(Mark(open_[0], open_[1], open_[2], pos))
    return "".join(out), tuple(marks)


def sentence_kinds(text: str) -> list[str]:
    """``question``, ``exclamation`` or ``statement`` for each sentence with Chinese in it.

    A sentence is a question when it ends in ``?``/``？`` or with the particle 吗 (not 呢,
    which also ends statements: 我在吃饭呢).

    >>> sentence_kinds("你好！你是谁？我很好。好吗")
    ['exclamation', 'question', 'statement', 'question']
    """
    kinds = []
    last = 0
    parts: list[tuple[str, str]] = []
    for m in _SENTENCE_END.finditer(text):
        parts.append((text[last : m.start()], m.group()))
        last = m.end()
    parts.append((text[last:], ""))
    for body, end in parts:
        if not _CJK.search(body):
            continue
        tail = re.sub(r"[^\u3400-\u9fff]", "", body)[-1:]
        if "?" in end or "？" in end or tail == "吗":
            kinds.append("question")
        elif "!" in end or "！" in end:
            kinds.append("exclamation")
        else:
            kinds.append("statement")
    return kinds
