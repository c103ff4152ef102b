"""Tone sandhi for the voice only: the tones a speaker actually produces.

The timeline keeps the dictionary tones (``Syllable.pinyin``); engines that synthesize audio
feed these surface tones to the voice.

Rules (Standard Mandarin, as taught, e.g. Duanmu, *The Phonology of Standard Chinese*, ch. 11):

0. **Lexical neutral tones** (轻声): a word of ``data/speech/neutral_tone.txt`` (妈妈, 朋友,
   喜欢, 时候, ...) is spoken with the tones listed there (ma1 ma5), before the rules below; so
   is a longer word that ends in one (its head: 老朋友, 小时候, 女朋友). Two classes follow
   from the file's class lines: a reduplicated kinship term ending a word (嫂嫂, 小弟弟: the
   second syllable neutral), and the 不 of a potential complement V不C (差不多, 对不起, 来不及,
   舍不得; not after an adverb: 决不会, 前不久). The text stage already gives the neutral
   suffixes (杯子 zi5, 里头 tou5, 我们, 什么) where the phrase dictionaries mark them.
1. **3-3.** Inside a phrase (no boundary of strength ``PHRASE`` or more), a tone 3 before another
   tone 3 becomes tone 2. Words are done first: inside a word every tone 3 followed by a tone 3
   becomes 2 (展览 zhan2 lan3, a 3-3-3 word -> 2 2 3). Then across word boundaries, left to
   right: a tone 3 at the end of a word becomes 2 when the next syllable *still* has tone 3 after
   its own word's sandhi. So 展览 | 馆 -> 2 2 3, 小 | 老虎 -> 3 2 3 (老 already turned 2), and
   我 | 很 | 好 -> 2 2 3.
2. **一** (yi1): tone 1 when it is read as a number -- at the end of a phrase, after 第, next to
   another digit (十一, 一九四九), at the end of a word (统一, 唯一, 万一, 星期一), or in the month
   一月; tone 5 between a reduplicated verb (看一看); otherwise tone 2
   before a tone 4 or 5 (一样, 一个) and tone 4 before tones 1, 2, 3 (一天, 一年, 一起).
3. **不** (bu4): tone 5 between a repeated syllable (好不好, 是不是); tone 2 before a tone 4
   (不是, 不对); otherwise tone 4.

Rules 2 and 3 look at the hanzi (``Syllable.text``); in pinyin mode (no hanzi) only rule 1 runs.
A neutral tone (5) that the text stage or rule 0 gave 一 or 不 is kept. The following syllable's
tone for rules 2 and 3 is its dictionary tone: pypinyin's phrase dictionary already writes 一个
as yi2 ge4.

>>> from ttvs.speech.pinyin import syllable
>>> def tones(pinyins, texts=None, words=None):
...     sy = [syllable(p, t) for p, t in zip(pinyins.split(), (texts or pinyins).split())]
...     for i in words or ():
...         sy[i] = syllable(sy[i].pinyin, sy[i].text, Break.WORD)
...     return surface_tones(sy)
>>> tones("ni3 hao3")
[2, 3]
>>> tones("zhan3 lan3 guan3", words=[1])
[2, 2, 3]
>>> tones("xiao3 lao3 hu3", words=[0])
[3, 2, 3]
>>> tones("yi1 ge4", "一 个"), tones("yi1 tian1", "一 天"), tones("di4 yi1", "第 一")
([2, 4], [4, 1], [4, 1])
>>> tones("hao3 bu4 hao3", "好 不 好"), tones("bu4 shi4", "不 是"), tones("bu4 hao3", "不 好")
([3, 5, 3], [2, 4], [4, 3])
>>> tones("tong3 yi1 si1 xiang3", "统 一 思 想", words=[1, 3])
[3, 1, 1, 3]
>>> tones("peng2 you3", "朋 友"), tones("lao3 lao3", "姥 姥"), tones("xiao3 jie3", "小 姐")
([2, 5], [3, 5], [2, 3])
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

from ttvs import resources
from ttvs.errors import DataFileError
from ttvs.types import Break, Syllable

#: Hanzi digits: 一 next to one of these is read as a number (tone 1).
_DIGITS = frozenset("零〇一二三四五六七八九十两")


@cache
def _neutral_table() -> tuple[dict[str, tuple[int, ...]], dict[str, frozenset[str]]]:
    """``data/speech/neutral_tone.txt``: (word -> spoken tones, class name -> characters)."""
    name = "speech/neutral_tone.txt"
    table: dict[str, tuple[int, ...]] = {}
    classes: dict[str, frozenset[str]] = {}
    for n, line in enumerate(resources.read_text(name).splitlines(), 1):
        if not line.strip() or line.startswith("#"):
            continue
        word, _, spec = line.partition("\t")
        if word.startswith("@"):  # a class line: @name<TAB>characters
            if not spec.strip() or word[1:] in classes:
                raise DataFileError(f"ttvs/data/{name}", f"bad or repeated class {line!r}", n)
            classes[word[1:]] = frozenset(spec.strip())
            continue
        try:
            tones = tuple(int(t) for t in spec.split())
        except ValueError:
            tones = ()
        if len(tones) != len(word) or not all(1 <= t <= 5 for t in tones) or word in table:
            raise DataFileError(f"ttvs/data/{name}", f"bad or repeated entry {line!r}", n)
        table[word] = tones
    missing = {"kinship", "complement", "adverb"} - set(classes)
    if missing:
        raise DataFileError(f"ttvs/data/{name}", f"missing class lines: {sorted(missing)}", 0)
    return table, classes


def neutral_tone_words() -> dict[str, tuple[int, ...]]:
    """``data/speech/neutral_tone.txt``: word -> the tones the voice speaks it with."""
    return _neutral_table()[0]


def _word_neutral(word: str) -> list[tuple[int, int]]:
    """Rule 0 for one word (a run of syllables up to a boundary): ``(index, tone)`` to set."""
    table, classes = _neutral_table()
    if word in table:
        return list(enumerate(table[word]))
    for k in range(1, len(word) - 1):  # the longest listed word that ends it: 老朋友, 小时候
        if word[k:] in table:
            return [(k + j, t) for j, t in enumerate(table[word[k:]])]
    n = len(word)
    if n >= 2 and word[-1] == word[-2] and word[-1] in classes["kinship"]:
        return [(n - 1, 5)]  # 嫂嫂, 小弟弟
    if (
        n == 3
        and word[1] == "不"
        and word[2] in classes["complement"]
        and word[0] not in classes["adverb"]
    ):
        return [(1, 5)]  # 来不及, 对不起 (not 决不会)
    return []


def _lexical_neutral(syllables: Sequence[Syllable], tones: list[int]) -> None:
    """Rule 0, in place: the neutral tones of every word (run up to a boundary)."""
    start = 0
    for i, s in enumerate(syllables):
        if s.break_after != Break.NONE or i == len(syllables) - 1:
            word = "".join(x.text for x in syllables[start : i + 1])
            if len(word) == i + 1 - start:  # one hanzi per syllable (not pinyin mode)
                for k, t in _word_neutral(word):
                    tones[start + k] = t
            start = i + 1


def surface_tones(syllables: Sequence[Syllable]) -> list[int]:
    """The tone each syllable is spoken with (1-5), after the rules in the module docstring.

    Parameters
    ----------
    syllables : sequence of Syllable
        With dictionary tones and boundary strengths.

    Returns
    -------
    list of int
        One tone per syllable.
    """
    tones = [s.tone for s in syllables]
    n = len(tones)
    _lexical_neutral(syllables, tones)
    # Rules 2 and 3 first: they change 一/不, which never carry tone 3, so the order is free.
    for i, s in enumerate(syllables):
        if s.text not in ("一", "不") or tones[i] == 5:  # the text's or rule 0's neutral tone
            continue
        prev = syllables[i - 1] if i > 0 and syllables[i - 1].break_after < Break.PHRASE else None
        nxt = syllables[i + 1] if i + 1 < n and s.break_after < Break.PHRASE else None
        if prev is not None and nxt is not None and prev.text == nxt.text:
            tones[i] = 5  # 看一看, 好不好
        elif s.text == "一":
            in_word = prev is not None and prev.break_after == Break.NONE
            if nxt is None or (prev is not None and prev.text in _DIGITS | {"第"}):
                tones[i] = 1
            elif in_word and s.break_after >= Break.WORD:
                tones[i] = 1  # the end of a word: 统一, 唯一, 万一, 星期一
            elif nxt.text == "月" and s.break_after == Break.NONE:
                tones[i] = 1  # the month: 一月, 一月份 (one month is 一个月)
            elif nxt.text in _DIGITS:
                tones[i] = 1
            else:
                tones[i] = 4 if nxt.tone in (1, 2, 3) else 2  # 2 before tone 4 (and 5: 一个)
        else:
            tones[i] = 2 if nxt is not None and nxt.tone == 4 else 4
    # Rule 1, words first ...
    for i in range(n - 1):
        if tones[i] == 3 and tones[i + 1] == 3 and syllables[i].break_after == Break.NONE:
            tones[i] = 2
    # ... then across word boundaries inside a phrase, left to right.
    for i in range(n - 1):
        if tones[i] == 3 and tones[i + 1] == 3 and syllables[i].break_after == Break.WORD:
            tones[i] = 2
    return tones
