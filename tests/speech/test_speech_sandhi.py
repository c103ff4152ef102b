"""Tone sandhi: applied to what the voice says, never to the timeline's dictionary pinyin."""

from __future__ import annotations

import pytest

from ttvs.speech import sandhi
from ttvs.speech.pinyin import syllable
from ttvs.types import Break


def spoken(sylls_fn, text_in: str) -> list[str]:
    sy = sylls_fn(text_in)
    return [f"{s.toneless}{t}" for s, t in zip(sy, sandhi.surface_tones(sy), strict=True)]


@pytest.mark.parametrize(
    ("text_in", "expected"),
    [
        ("你好", "ni2 hao3"),
        ("一个", "yi2 ge4"),
        ("一样", "yi2 yang4"),
        ("一天", "yi4 tian1"),
        ("一年", "yi4 nian2"),
        ("一起", "yi4 qi3"),
        ("第一", "di4 yi1"),
        ("统一", "tong3 yi1"),
        ("看一看", "kan4 yi5 kan4"),
        ("不是", "bu2 shi4"),
        ("不对", "bu2 dui4"),
        ("不好", "bu4 hao3"),
        ("不来", "bu4 lai2"),
        ("好不好", "hao3 bu5 hao3"),
        ("展览馆", "zhan2 lan2 guan3"),
    ],
)
def test_sandhi_on_real_text(sylls, text_in, expected):
    assert " ".join(spoken(sylls, text_in)) == expected


def test_phrase_boundary_blocks_3_3():
    a = [syllable("ni3", break_after=Break.PHRASE), syllable("hao3")]
    b = [syllable("ni3", break_after=Break.WORD), syllable("hao3")]
    assert sandhi.surface_tones(a) == [3, 3]
    assert sandhi.surface_tones(b) == [2, 3]


@pytest.mark.parametrize(
    ("breaks", "expected"),
    [
        ((Break.NONE, Break.NONE), [2, 2, 3]),  # one word: 3-3-3 -> 2 2 3
        ((Break.NONE, Break.WORD), [2, 2, 3]),  # 2+1 (展览|馆)
        ((Break.WORD, Break.NONE), [3, 2, 3]),  # 1+2 (小|老虎)
        ((Break.WORD, Break.WORD), [2, 2, 3]),  # 1+1+1 (我|很|好)
    ],
)
def test_three_tone3_chain(breaks, expected):
    sy = [syllable("xiao3", break_after=breaks[0]), syllable("lao3", break_after=breaks[1]),
          syllable("hu3")]  # fmt: skip
    assert sandhi.surface_tones(sy) == expected


def test_long_chain_keeps_last():
    sy = [syllable("wo3") for _ in range(5)]
    assert sandhi.surface_tones(sy) == [2, 2, 2, 2, 3]


def test_yi_in_numbers(sylls):
    assert [s.tone for s in sylls("十一")] and spoken(sylls, "十一")[-1] == "yi1"
    sy = [syllable("yi1", "一"), syllable("jiu3", "九"), syllable("si4", "四")]
    assert sandhi.surface_tones(sy) == [1, 3, 4]


def test_pinyin_mode_has_no_hanzi_rules():
    # no hanzi: 一 and 不 rules cannot apply; 3-3 still does
    sy = [syllable("yi1"), syllable("ge4"), syllable("ni3"), syllable("hao3")]
    assert sandhi.surface_tones(sy) == [1, 4, 2, 3]


def test_voice_gets_sandhi_timeline_keeps_dictionary_tone(sylls, fs2):
    sy = sylls("你好")
    toks = fs2.frontend.tokens(sy, sandhi.surface_tones(sy), 0)
    inv = {v: k for k, v in fs2.frontend.symbol_to_id.items()}
    assert [inv[t.id] for t in toks] == ["sil", "n", "i2", "#0", "h", "ao3", "sil", "eos"]
    from ttvs import speech

    sp = speech.synthesize(sy, engine="fastspeech2")
    assert [s.pinyin for s in sp.timeline.syllables] == ["ni3", "hao3"]


def test_lexical_neutral_tones_for_the_voice_only():
    from ttvs.speech.sandhi import neutral_tone_words, surface_tones
    from ttvs.text import analyze

    sylls = analyze("我的朋友很喜欢妈妈。")
    spoken = dict(zip((s.text for s in sylls), surface_tones(sylls), strict=False))
    assert [s.pinyin for s in sylls][2:4] == ["peng2", "you3"]  # the timeline keeps citation
    assert spoken["友"] == 5 and spoken["欢"] == 5
    assert surface_tones(sylls)[-2:] == [1, 5]  # 妈妈 ma1 ma5
    table = neutral_tone_words()
    assert len(table) > 80 and all(5 in t for t in table.values())


@pytest.mark.parametrize(
    "text, spoken",
    [
        ("统一思想", [3, 1, 1, 3]),  # 一 ending a word keeps tone 1
        ("唯一的办法", [2, 1, 5, 4, 3]),
        ("星期一上午", [1, 1, 1, 4, 3]),
        ("万一下雨", [4, 1, 4, 3]),
        ("一月份", [1, 4, 4]),  # the month
        ("一心一意", [4, 1, 2, 4]),
        ("一个人", [2, 4, 2]),
    ],
)
def test_yi_in_words_and_months(text, spoken):
    from ttvs.speech.sandhi import surface_tones
    from ttvs.text import analyze

    assert surface_tones(analyze(text)) == spoken


@pytest.mark.parametrize(
    ("text", "word", "spoken"),
    [
        ("我们晚饭吃包子。", "包子", [1, 5]),  # X子: the text stage gives the suffix zi5
        ("这个杯子是白的。", "杯子", [1, 5]),
        ("钥匙在里头。", "里头", [3, 5]),  # X头
        ("他练功夫。", "功夫", [1, 5]),  # listed
        ("我弟弟来了。", "弟弟", [4, 5]),
        ("我嫂嫂来了。", "嫂嫂", [3, 5]),  # the kinship class, not listed
        ("他是我的老朋友。", "老朋友", [3, 2, 5]),  # a longer word ending in a listed one
        ("时间差不多了。", "差不多", [4, 5, 1]),  # V不C
        ("对不起，我来晚了。", "对不起", [4, 5, 3]),
        ("我决不会走。", "决不会", [2, 2, 4]),  # an adverb before 不: bù, sandhi bú
        ("这是我们的事情。", "我们", [3, 5]),
    ],
)
def test_voice_neutral_tones_of_everyday_words(text, word, spoken):
    """Rule 0 and the text stage's neutral suffixes, as the voice gets them (surface tones)."""
    from ttvs.speech.sandhi import surface_tones
    from ttvs.text import analyze

    sylls = analyze(text)
    tones = surface_tones(sylls)
    chars = "".join(s.text for s in sylls)
    i = chars.index(word)
    assert tones[i : i + len(word)] == spoken, [s.pinyin for s in sylls]


def test_class_lines_of_the_neutral_table():
    from ttvs.speech.sandhi import _neutral_table

    table, classes = _neutral_table()
    assert {"kinship", "complement", "adverb"} <= set(classes)
    assert "嫂" in classes["kinship"] and "决" in classes["adverb"]
    assert "东西" not in table and "地方" not in table  # second full-tone meanings stay out
