"""Toneless pinyin syllables and their initial/final split by the official scheme.

The scheme's tables and split are the kernel's (:mod:`ttvs.kernel.pinyin`, shared with the speech
and viseme stages); this module owns the syllable inventory and validates against it. The split
follows the Scheme for the Chinese Phonetic Alphabet (1958): ``y`` and ``w`` are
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
from ttvs.kernel import pinyin as scheme
from ttvs.kernel.pinyin import INITIALS  # noqa: F401  (re-exported: the 21 initials)
from ttvs.resources import read_text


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
    return scheme.split(toneless)
