"""Pinyin for the speech stage (alignment files bring their own pinyin).

The text stage owns the full front end; the ``aligned`` engine still has to read pinyin written in
TextGrids and Crystal files, and may build syllables from them. The scheme's tables and split are
the kernel's (:mod:`ttvs.kernel.pinyin`); this module adds tones and the leniency of alignment
files (syllabic nasals, ``ê``).

>>> split("zhuang"), split("yuan"), split("wu"), split("liu"), split("shi"), split("lve")
(('zh', 'uang'), ('', 'van'), ('', 'u'), ('l', 'iou'), ('sh', '-i'), ('l', 've'))
>>> normalize("Lü4"), normalize("nue"), normalize("hao")
('lv4', 'nve', 'hao')
"""

from __future__ import annotations

from ttvs.errors import InputError
from ttvs.kernel import pinyin as scheme
from ttvs.types import Break, Syllable

_TONES = "12345"

#: Finals accepted in alignment files: the scheme's, plus ``ê`` (欸).
_FINALS = scheme.FINALS | {"ê"}

normalize = scheme.normalize


def split_tone(pinyin: str) -> tuple[str, int]:
    """``"hao3"`` -> ``("hao", 3)``; no digit means the neutral tone 5."""
    p = normalize(pinyin)
    if p and p[-1] in _TONES:
        return p[:-1], int(p[-1])
    if p and p[-1].isdigit():
        raise InputError(f"pinyin {pinyin!r} has tone {p[-1]}; tones are 1-5")
    return p, 5


def split(toneless: str) -> tuple[str, str]:
    """Toneless pinyin -> ``(initial, final)`` in the official scheme's full forms.

    Raises
    ------
    InputError
        For a string that is not a Mandarin syllable.
    """
    p = normalize(toneless)
    if p in ("m", "n", "ng", "hm", "hng"):  # syllabic nasals (呣 嗯 哼): read like en / u
        return ("", "u") if p == "m" else ("", "en")
    ini, rest = scheme.split(p) if p else ("", "")
    if rest not in _FINALS:
        raise InputError(f"{toneless!r} is not a pinyin syllable")
    return ini, rest


def syllable(pinyin: str, text: str | None = None, break_after: Break = Break.NONE) -> Syllable:
    """A :class:`Syllable` from pinyin with a tone digit (``"ni3"``).

    >>> syllable("lü4")
    Syllable(text='lv4', pinyin='lv4', initial='l', final='v', tone=4, break_after=<Break.NONE: 0>)
    """
    toneless, tone = split_tone(pinyin)
    ini, fin = split(toneless)
    py = f"{toneless}{tone}"
    return Syllable(text if text is not None else py, py, ini, fin, tone, break_after)
