"""Text -> syllables: normalization, punctuation -> breaks, hanzi -> pinyin, initial/final split.

Policy for what is not Chinese (after normalization): Latin letters, kana, Hangul, emoji and any
other character that is neither a hanzi nor punctuation are **skipped with one logging warning**
per call (they still end a word); a hanzi without any known reading is skipped the same way.
Nothing is spelled out, nothing raises, unless no Chinese syllable is left at all. Invisible
characters, digits of other scripts and the other character classes: :mod:`ttvs.text.chars`.
"""

from __future__ import annotations

import logging
import re
import unicodedata
from collections.abc import Iterable, Sequence

from ttvs.errors import InputError
from ttvs.text.chars import HANZI_RE, check_unicode, drop_marks, is_mark, strip_invisible
from ttvs.text.g2p import sentences_pinyin_words
from ttvs.text.normalize import normalize
from ttvs.text.syllable import split_pinyin
from ttvs.types import Break, Syllable

log = logging.getLogger(__name__)

#: Longest accepted input, in characters (after it, InputError). Everything is linear in it.
MAX_TEXT_CHARS = 100_000

# Punctuation after NFKC (full-width ，；：！？（） have become , ; : ! ? ( ); 。、 are unchanged).
_SENTENCE_MARKS = set("。.!?｡‼⁇⁈⁉")
_PHRASE_MARKS = set(",、;:—–―()[]【】〔〕{}〖〗⋯~～")
_WORD_MARKS = set("“”‘’\"'《》〈〉「」『』·・/\\|_-*")
_SPLIT_RE = re.compile(
    r"[^。.!?｡\n;\u2029]*(?:[。.!?｡\n;\u2029]+|$)"
)  # sentences, the model's context
_PARAGRAPH_RE = re.compile(r"\n[^\S\n]*\n")


def _check_length(text: str) -> None:
    if len(text) > MAX_TEXT_CHARS:
        raise InputError(
            f"text has {len(text)} characters, over the limit of {MAX_TEXT_CHARS}: split it"
        )


def _pieces(text: str) -> list[str]:
    """``text`` cut after sentence-final marks and newlines (concatenation gives ``text`` back).

    Trailing whitespace becomes a piece of its own, so that a sentence gives the polyphone model
    the same context whether it stands alone or is one line of many.
    """
    out = []
    for m in _SPLIT_RE.finditer(text):
        piece = m.group(0)
        body = piece.rstrip()
        if body:
            out.append(body)
        if len(body) < len(piece):
            out.append(piece[len(body) :])
    return out


def _mark_strength(ch: str) -> Break | None:
    """The break a punctuation mark (or space) makes; None for anything else."""
    if len(ch) == 1 and not ch.isascii():
        ch = unicodedata.normalize("NFKC", ch)[:1] or ch  # full-width ！ -> !
    if ch in _SENTENCE_MARKS or ch == "\n":
        return Break.SENTENCE
    if ch in _PHRASE_MARKS:
        return Break.PHRASE
    if ch in _WORD_MARKS or ch.isspace():
        return Break.WORD
    return None


def _readings(text: str) -> Iterable[tuple[str, str | None, bool]]:
    """``(char, reading or None, word ends here)`` for every character of ``text``."""
    pieces = _pieces(text)
    for piece, (readings, ends) in zip(pieces, sentences_pinyin_words(pieces), strict=False):
        yield from zip(piece, readings, ends, strict=False)


def _syllable(text: str, pinyin: str, brk: Break) -> Syllable:
    initial, final = split_pinyin(pinyin[:-1])
    return Syllable(text, pinyin, initial, final, int(pinyin[-1]), brk)


def analyze(text: str) -> tuple[Syllable, ...]:
    """Chinese text -> syllables with pinyin, initial, final, tone and the break after each.

    Parameters
    ----------
    text : str
        Chinese text, at most :data:`MAX_TEXT_CHARS` characters. Numbers, dates, times, units and
        symbols are spelled out first (:func:`ttvs.text.normalize.normalize`).

    Returns
    -------
    tuple of Syllable
        One per read hanzi, in order. ``break_after``: ``WORD`` at jieba word ends (and before
        skipped characters), ``PHRASE`` before comma-like marks, ``SENTENCE`` before 。？！ and a
        line end, ``PARAGRAPH`` before a blank line; the strongest mark after a syllable wins.

    Raises
    ------
    InputError
        Empty or whitespace-only text, text over the length limit, text with no Chinese, or
        a lone surrogate (:mod:`ttvs.text.chars`).

    Examples
    --------
    >>> for s in analyze("你好，世界。"):
    ...     print(s.text, s.pinyin, s.initial, s.final, s.tone, s.break_after.name)
    你 ni3 n i 3 NONE
    好 hao3 h ao 3 PHRASE
    世 shi4 sh -i 4 NONE
    界 jie4 j ie 4 SENTENCE
    """
    if not text or text.isspace():
        raise InputError("the text is empty: give some Chinese text")
    _check_length(text)
    norm = normalize(text)
    if not HANZI_RE.search(norm):
        raise InputError(
            f"no Chinese characters in {_preview(text)}: give Chinese text or use pinyin"
        )
    # blank lines become one marker character so that the walk below sees them
    norm = _PARAGRAPH_RE.sub("\u2029", norm)
    out: list[Syllable] = []
    strength: Break | None = None  # the pending break after out[-1]
    skipped: list[str] = []
    runs: list[str] = []  # the skipped characters as the runs the user typed ("iPhone", "Pro")
    last_skipped = False
    no_reading: list[str] = []

    def flush(brk: Break) -> None:
        nonlocal strength
        strength = brk if strength is None else max(strength, brk)

    pending: tuple[str, str, bool] | None = None
    for ch, reading, word_end in _readings(norm):
        was_skipped, last_skipped = last_skipped, False
        if HANZI_RE.fullmatch(ch) and reading is not None:
            if pending is not None:
                out.append(_syllable(pending[0], pending[1], strength or Break.NONE))
            pending, strength = (ch, reading, word_end), (Break.WORD if word_end else None)
            continue
        if ch == "\u2029":
            brk: Break | None = Break.PARAGRAPH
        else:
            brk = _mark_strength(ch)
        if brk is None:
            if HANZI_RE.fullmatch(ch):
                no_reading.append(ch)
            else:
                skipped.append(ch)
                if was_skipped:
                    runs[-1] += ch
                else:
                    runs.append(ch)
                last_skipped = True
            brk = Break.WORD
        if pending is not None:
            flush(brk)
    if pending is not None:
        out.append(_syllable(pending[0], pending[1], strength or Break.WORD))
    if skipped:
        log.warning(
            "skipped %d non-Chinese character(s) such as %s: Latin letters and other scripts "
            "are not read",
            len(skipped), ", ".join(repr(r[:20]) for r in list(dict.fromkeys(runs))[:3]),
        )  # fmt: skip
    if no_reading:
        log.warning(
            "skipped %d hanzi without a known reading: %r", len(no_reading), no_reading[:10]
        )
    if not out:
        raise InputError(f"no readable Chinese syllable in {_preview(text)}")
    return tuple(out)


def _preview(text: str) -> str:
    t = " ".join(text.split())
    return repr(t if len(t) <= 40 else t[:37] + "...")


def per_char_pinyin(text: str) -> list[str]:
    """One token per visible character, without normalization (``ttvs pinyin --per-char``).

    Parameters
    ----------
    text : str
        Any text, at most :data:`MAX_TEXT_CHARS` characters.

    Returns
    -------
    list of str
        For each character that is neither whitespace nor invisible (format and control
        characters are removed first, see :mod:`ttvs.text.chars`), in order: its pinyin with a
        tone digit 1-5 (``ü`` as ``v``; dictionary tones, before tone sandhi; polyphones
        resolved in context exactly as :func:`analyze` does) if it is a hanzi with a known
        reading, else the character itself with the combining marks that follow it.

    Raises
    ------
    InputError
        Text over the length limit or with a lone surrogate.

    Examples
    --------
    >>> per_char_pinyin("银行 行长2人")
    ['yin2', 'hang2', 'hang2', 'zhang3', '2', 'ren2']
    >>> per_char_pinyin("银\u200b行")
    ['yin2', 'hang2']
    """
    _check_length(text)
    check_unicode(text)
    text = strip_invisible(text)
    bases = drop_marks(text)  # what is read: a mark does not change its hanzi's reading
    readings = _readings(bases)
    out: list[str] = []
    prev = "space"  # what the last base character was: "space", "read" or "shown"
    for ch in text:
        if is_mark(ch):
            if prev == "shown":
                out[-1] += ch  # é typed as e + U+0301 stays one token
            elif prev == "space":
                out.append(ch)  # a mark without a base is shown as itself
                prev = "shown"
            continue  # a mark on a read hanzi is ignored
        _, r, _ = next(readings)
        if ch.isspace():
            prev = "space"
            continue
        out.append(r if r is not None else ch)
        prev = "shown" if r is None else "read"
    return out


def tone_marks(pinyin: str) -> str:
    """``"lv4"`` -> ``"lǜ"``: tone digits as diacritics (neutral tone: none), ü restored.

    >>> [tone_marks(p) for p in ("ni3", "lv4", "de5", "liu2", "nv3")]
    ['nǐ', 'lǜ', 'de', 'liú', 'nǚ']
    """
    from pypinyin.contrib.tone_convert import to_tone

    return to_tone(pinyin)


def format_pinyin(syllables: Sequence[Syllable], *, marks: bool = False) -> str:
    """Syllables as one line: pinyin separated by spaces, ``,`` after phrase breaks, ``.`` after
    sentence and paragraph breaks; ``marks``: tone marks (nǐ hǎo) instead of digits.

    Examples
    --------
    >>> format_pinyin(analyze("你好，世界。"))
    'ni3 hao3 , shi4 jie4 .'
    >>> format_pinyin(analyze("绿色的"), marks=True)
    'lǜ sè de'
    """
    parts = []
    for s in syllables:
        parts.append(tone_marks(s.pinyin) if marks else s.pinyin)
        if s.break_after >= Break.SENTENCE:
            parts.append(".")
        elif s.break_after == Break.PHRASE:
            parts.append(",")
    return " ".join(parts)
