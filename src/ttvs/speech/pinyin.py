"""A small pinyin splitter for the speech stage (alignment files bring their own pinyin).

The text stage owns the full front end; the ``aligned`` engine still has to read pinyin written in
TextGrids and Crystal files, and may build syllables from them, so it needs the official scheme's
initial/final split without importing another stage.

>>> split("zhuang"), split("yuan"), split("wu"), split("liu"), split("shi"), split("lve")
(('zh', 'uang'), ('', 'van'), ('', 'u'), ('l', 'iou'), ('sh', '-i'), ('l', 've'))
>>> normalize("Lü4"), normalize("nue"), normalize("hao")
('lv4', 'nve', 'hao')
"""

from __future__ import annotations

from functools import cache

from ttvs import resources
from ttvs.errors import InputError
from ttvs.types import Break, Syllable

_TONES = "12345"


@cache
def initials() -> tuple[str, ...]:
    """The 21 initials, two-letter ones first (longest match)."""
    names = resources.load_toml("speech/durations.toml")["initial_manner"]
    return tuple(sorted(names, key=lambda s: (-len(s), s)))


def normalize(pinyin: str) -> str:
    """Lower case, ``ü``/``u:`` -> ``v``, and ``nue``/``lue`` -> ``nve``/``lve``."""
    p = pinyin.strip().lower().replace("ü", "v").replace("u:", "v")
    if p[:3] in ("nue", "lue"):
        p = p[0] + "v" + p[2:]
    return p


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
    ini = next((i for i in initials() if p.startswith(i)), "")
    rest = p[len(ini) :]
    if not rest:
        raise InputError(f"{toneless!r} is not a pinyin syllable")
    if ini == "":
        if rest.startswith("yu"):
            rest = "v" + rest[2:]
        elif rest.startswith("yi"):
            rest = "i" + rest[2:]
        elif rest.startswith("y"):
            rest = "i" + rest[1:]
        elif rest.startswith("wu"):
            rest = "u" + rest[2:]
        elif rest.startswith("w"):
            rest = "u" + rest[1:]
    elif ini in ("j", "q", "x") and rest.startswith("u"):
        rest = "v" + rest[1:]
    if ini in ("z", "c", "s", "zh", "ch", "sh", "r") and rest == "i":
        rest = "-i"
    rest = {"iu": "iou", "ui": "uei", "un": "uen", "vn": "vn", "ue": "ve"}.get(rest, rest)
    if ini in ("j", "q", "x", "l", "n") and rest == "ue":
        rest = "ve"
    if rest not in _FINALS:
        raise InputError(f"{toneless!r} is not a pinyin syllable")
    return ini, rest


_FINALS = frozenset(
    "a o e ai ei ao ou an en ang eng ong er -i i ia io ie iao iou ian in iang ing iong "
    "u ua uo uai uei uan uen uang ueng v ve van vn ê".split()
)


def syllable(pinyin: str, text: str | None = None, break_after: Break = Break.NONE) -> Syllable:
    """A :class:`Syllable` from pinyin with a tone digit (``"ni3"``).

    >>> syllable("lü4")
    Syllable(text='lv4', pinyin='lv4', initial='l', final='v', tone=4, break_after=<Break.NONE: 0>)
    """
    toneless, tone = split_tone(pinyin)
    ini, fin = split(toneless)
    py = f"{toneless}{tone}"
    return Syllable(text if text is not None else py, py, ini, fin, tone, break_after)
