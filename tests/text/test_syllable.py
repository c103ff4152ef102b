"""The initial/final split by the 1958 Scheme for the Chinese Phonetic Alphabet, table-driven.

Cases: the scheme's y/w spelling rules, the iu/ui/un abbreviations, ü after j q x y, the apical
-i of zhi chi shi ri zi ci si, er, and the zero initial.
"""

from __future__ import annotations

import pytest

from ttvs.errors import InputError
from ttvs.text import SYLLABLES, split_pinyin
from ttvs.text.syllable import INITIALS

CASES = [
    # y / w are spellings of the zero initial
    ("yi", "", "i"), ("ya", "", "ia"), ("ye", "", "ie"), ("yao", "", "iao"), ("you", "", "iou"),
    ("yan", "", "ian"), ("yin", "", "in"), ("yang", "", "iang"), ("ying", "", "ing"),
    ("yong", "", "iong"), ("wu", "", "u"), ("wa", "", "ua"), ("wo", "", "uo"), ("wai", "", "uai"),
    ("wei", "", "uei"), ("wan", "", "uan"), ("wen", "", "uen"), ("wang", "", "uang"),
    ("weng", "", "ueng"),
    # ü after y j q x, and after l n written v
    ("yu", "", "v"), ("yue", "", "ve"), ("yuan", "", "van"), ("yun", "", "vn"),
    ("ju", "j", "v"), ("que", "q", "ve"), ("xuan", "x", "van"), ("jun", "j", "vn"),
    ("lv", "l", "v"), ("nve", "n", "ve"), ("lu", "l", "u"), ("nu", "n", "u"),
    # iu ui un abbreviations
    ("liu", "l", "iou"), ("jiu", "j", "iou"), ("diu", "d", "iou"), ("gui", "g", "uei"),
    ("dui", "d", "uei"), ("shui", "sh", "uei"), ("lun", "l", "uen"), ("dun", "d", "uen"),
    ("chun", "ch", "uen"),
    # apical vowel
    ("zhi", "zh", "-i"), ("chi", "ch", "-i"), ("shi", "sh", "-i"), ("ri", "r", "-i"),
    ("zi", "z", "-i"), ("ci", "c", "-i"), ("si", "s", "-i"), ("ji", "j", "i"), ("li", "l", "i"),
    # er and the zero initial
    ("er", "", "er"), ("a", "", "a"), ("o", "", "o"), ("e", "", "e"), ("ai", "", "ai"),
    ("ei", "", "ei"), ("ao", "", "ao"), ("ou", "", "ou"), ("an", "", "an"), ("en", "", "en"),
    ("ang", "", "ang"), ("eng", "", "eng"),
    # ordinary ones
    ("zhuang", "zh", "uang"), ("xiong", "x", "iong"), ("gong", "g", "ong"), ("rong", "r", "ong"),
    ("ba", "b", "a"), ("feng", "f", "eng"), ("kuo", "k", "uo"), ("nian", "n", "ian"),
]  # fmt: skip

FINALS = {
    "a", "o", "e", "ai", "ei", "ao", "ou", "an", "en", "ang", "eng", "ong", "er", "-i",
    "i", "ia", "io", "ie", "iao", "iou", "ian", "in", "iang", "ing", "iong",
    "u", "ua", "uo", "uai", "uei", "uan", "uen", "uang", "ueng", "v", "ve", "van", "vn",
}  # fmt: skip


@pytest.mark.parametrize(("syllable", "initial", "final"), CASES)
def test_official_split(syllable: str, initial: str, final: str) -> None:
    assert syllable in SYLLABLES
    assert split_pinyin(syllable) == (initial, final)


def test_inventory_size_and_every_split() -> None:
    assert 400 <= len(SYLLABLES) <= 420
    for s in SYLLABLES:
        initial, final = split_pinyin(s)
        assert initial == "" or initial in INITIALS, s
        assert final in FINALS, s
        assert not initial.startswith(("y", "w")), s
    # the split is one-to-one: no two syllables share an initial + final
    pairs = {split_pinyin(s) for s in SYLLABLES}
    assert len(pairs) == len(SYLLABLES)
    assert len(INITIALS) == 21


def test_inventory_has_no_spelling_variants() -> None:
    for bad in ("lue", "nue", "jv", "yv", "ng", "be", "xa", "fi"):
        assert bad not in SYLLABLES


@pytest.mark.parametrize("bad", ["xa", "", "Ma", "ma3", "lue", "zhii"])
def test_invalid_syllable(bad: str) -> None:
    with pytest.raises(InputError, match="not a Mandarin pinyin syllable"):
        split_pinyin(bad)
