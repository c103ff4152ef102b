"""Toneless pinyin syllables and their initial/final split by the official scheme.

The split follows the Scheme for the Chinese Phonetic Alphabet (1958): ``y`` and ``w`` are
spellings of the zero initial (``yi`` -> ``i``, ``wu`` -> ``u``, ``ya`` -> ``ia``, ``wei`` ->
``uei``, ``yu`` -> ``v``, ``yong`` -> ``iong``, ``weng`` -> ``ueng``); the abbreviations ``iu``,
``ui``, ``un`` stand for ``iou``, ``uei``, ``uen``; ``u`` after ``j q x`` (and ``y``) is ``ü``;
the apical vowel of ``zhi chi shi ri zi ci si`` is the final ``"-i"``; ``er`` has the zero initial.

The finals produced are the 39 of the scheme (``ü`` as ``v``) minus ``ê``, plus ``io`` (only in
``yo``, the interjection 哟), i.e.::

    a o e ai ei ao ou an en ang eng ong er -i
    i ia io ie iao iou ian in iang ing iong
    u ua uo uai uei uan uen uang ueng
    v ve van vn

Examples
--------
>>> split_pinyin("liu")
('l', 'iou')
>>> split_pinyin("yuan")
('', 'van')
>>> split_pinyin("shi")
('sh', '-i')
"""

from __future__ import annotations

import re
from functools import cache

from ttvs.errors import DataFileError, InputError
from ttvs.resources import read_text

#: The 21 initials, two-letter ones first so that prefix matching is greedy.
INITIALS: tuple[str, ...] = (
    "zh", "ch", "sh",
    "b", "p", "m", "f", "d", "t", "n", "l", "g", "k", "h", "j", "q", "x", "r", "z", "c", "s",
)  # fmt: skip

_Y_FINALS = {"i": "i", "in": "in", "ing": "ing", "u": "v", "ue": "ve", "uan": "van", "un": "vn"}
_W_FINALS = {"u": "u", "ei": "uei", "en": "uen", "eng": "ueng"}
_ABBREV = {"iu": "iou", "ui": "uei", "un": "uen"}


def _lines(name: str) -> list[str]:
    return [ln.strip() for ln in read_text(name).splitlines() if ln.strip() and ln[0] != "#"]


@cache
def _syllables() -> frozenset[str]:
    out = frozenset(_lines("text/syllables.txt"))
    bad = [s for s in out if not re.fullmatch(r"[a-z]+", s)]
    if bad or len(out) < 400:
        raise DataFileError("ttvs/data/text/syllables.txt", f"bad or missing syllables {bad[:3]}")
    return out


@cache
def aliases() -> dict[str, str]:
    """Non-standard spellings (``lue``, ``yo``, ``ng``...) -> a syllable of :data:`SYLLABLES`."""
    out = {}
    for ln in _lines("text/pinyin_aliases.txt"):
        alias, _, target = ln.partition("\t")
        if target not in _syllables():
            raise DataFileError(
                "ttvs/data/text/pinyin_aliases.txt", f"{target!r} is no syllable", ln
            )
        out[alias] = target
    return out


#: Every valid toneless Mandarin syllable, ``ü`` as ``v`` (loaded from ``data/text/syllables.txt``).
SYLLABLES: frozenset[str] = _syllables()


def _split(s: str) -> tuple[str, str]:
    if s == "er":
        return "", "er"
    if s[0] == "y":
        rest = s[1:]
        if rest in _Y_FINALS:
            return "", _Y_FINALS[rest]
        if rest.startswith("u"):  # yue yuan yun are in the table above; nothing else left
            return "", "v" + rest[1:]
        if rest == "ou":
            return "", "iou"
        return "", "i" + rest  # ya yo ye yao yan yang yong
    if s[0] == "w":
        rest = s[1:]
        return "", _W_FINALS.get(rest, "u" + rest)  # wa wo wai wan wang
    initial = next((i for i in INITIALS if s.startswith(i)), "")
    final = s[len(initial) :]
    if not initial:
        return "", final  # a o e ai ei ao ou an en ang eng
    if initial in ("zh", "ch", "sh", "r", "z", "c", "s") and final == "i":
        return initial, "-i"
    if initial in ("j", "q", "x") and final.startswith("u"):
        final = "v" + final[1:]  # ju -> v, jue -> ve, juan -> van, jun -> vn
    return initial, _ABBREV.get(final, final)


def split_pinyin(toneless: str) -> tuple[str, str]:
    """Split a toneless syllable into (initial, final) by the official scheme.

    Parameters
    ----------
    toneless : str
        A syllable of :data:`SYLLABLES`, lower case, ``ü`` as ``v`` (``"lv"``, ``"jiong"``).

    Returns
    -------
    tuple of str
        ``(initial, final)``; initial ``""`` for the zero initial, final in its full form.

    Raises
    ------
    InputError
        If ``toneless`` is not a Mandarin syllable.

    Examples
    --------
    >>> split_pinyin("gui"), split_pinyin("wen"), split_pinyin("que"), split_pinyin("er")
    (('g', 'uei'), ('', 'uen'), ('q', 've'), ('', 'er'))
    """
    if toneless not in SYLLABLES:
        raise InputError(f"{toneless!r} is not a Mandarin pinyin syllable")
    return _split(toneless)
