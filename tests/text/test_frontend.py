"""analyze, per_char_pinyin, format_pinyin: breaks, polyphones in context, bad and long input."""

from __future__ import annotations

import logging
import re

import pytest

from ttvs.errors import InputError
from ttvs.text import MAX_TEXT_CHARS, analyze, format_pinyin, per_char_pinyin, split_pinyin
from ttvs.types import Break


def breaks(text: str) -> list[tuple[str, Break]]:
    return [(s.text, s.break_after) for s in analyze(text)]


def test_syllable_fields() -> None:
    syl = analyze("绿色的学校")
    assert [(s.text, s.pinyin, s.initial, s.final, s.tone) for s in syl] == [
        ("绿", "lv4", "l", "v", 4),
        ("色", "se4", "s", "e", 4),
        ("的", "de5", "d", "e", 5),
        ("学", "xue2", "x", "ve", 2),
        ("校", "xiao4", "x", "iao", 4),
    ]
    for s in syl:
        assert (s.initial, s.final) == split_pinyin(s.toneless)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("你好，世界。", [Break.NONE, Break.PHRASE, Break.NONE, Break.SENTENCE]),
        ("你好,世界.", [Break.NONE, Break.PHRASE, Break.NONE, Break.SENTENCE]),
        ("你好！世界？", [Break.NONE, Break.SENTENCE, Break.NONE, Break.SENTENCE]),
        ("你好、世界；", [Break.NONE, Break.PHRASE, Break.NONE, Break.PHRASE]),
        ("你好：世界…", [Break.NONE, Break.PHRASE, Break.NONE, Break.SENTENCE]),
        ("你好。\n\n世界", [Break.NONE, Break.PARAGRAPH, Break.NONE, Break.WORD]),
        ("你好\n世界", [Break.NONE, Break.SENTENCE, Break.NONE, Break.WORD]),
        ("你好，。世界", [Break.NONE, Break.SENTENCE, Break.NONE, Break.WORD]),  # strongest wins
        ("“你好”世界", [Break.NONE, Break.WORD, Break.NONE, Break.WORD]),
    ],
)
def test_punctuation_breaks(text: str, expected: list[Break]) -> None:
    assert [b for _, b in breaks(text)] == expected


def test_word_breaks_from_jieba() -> None:
    got = breaks("我们是中国人")
    assert got == [
        ("我", Break.NONE), ("们", Break.WORD), ("是", Break.WORD),
        ("中", Break.NONE), ("国", Break.WORD), ("人", Break.WORD),
    ]  # fmt: skip


def test_format_pinyin() -> None:
    assert format_pinyin(analyze("你好，世界。")) == "ni3 hao3 , shi4 jie4 ."
    assert format_pinyin(analyze("第一段\n\n第二段")) == "di4 yi1 duan4 . di4 er4 duan4"


@pytest.mark.parametrize(
    ("text", "pinyin"),
    [
        ("银行行长", "yin2 hang2 hang2 zhang3"),  # toolchain.md: g2pM alone gets 行长 wrong
        ("长城", "chang2 cheng2"),  # ... and 长城
        ("他长大了", "ta1 zhang3 da4 le5"),
        ("重新开始", "chong2 xin1 kai1 shi3"),
        ("很重要", "hen3 zhong4 yao4"),
        ("我觉得很好", "wo3 jue2 de5 hen3 hao3"),
        ("他得了第一名", "ta1 de2 le5 di4 yi1 ming2"),
        ("一个不是", "yi1 ge4 bu4 shi4"),  # dictionary tones: no 一/不 sandhi
        ("音乐让人快乐", "yin1 yue4 rang4 ren2 kuai4 le4"),
    ],
)
def test_polyphones_in_context(text: str, pinyin: str) -> None:
    assert " ".join(s.pinyin for s in analyze(text)) == pinyin
    assert " ".join(per_char_pinyin(text)) == pinyin


@pytest.mark.parametrize(
    "text", ["银行 行长", "他说：“ABC 123！”", "  ", "中文 English\t混合\n", "🙂表情", "〇"]
)
def test_per_char_one_token_per_non_space_char(text: str) -> None:
    tokens = per_char_pinyin(text)
    assert len(tokens) == len("".join(text.split()))
    assert all(t and not re.search(r"\s", t) for t in tokens)
    for ch, tok in zip("".join(text.split()), tokens, strict=False):
        assert tok == ch or re.fullmatch(r"[a-z]+[1-5]", tok)


def test_per_char_no_normalization() -> None:
    assert per_char_pinyin("3个") == ["3", "ge4"]
    assert per_char_pinyin("女") == ["nv3"]


@pytest.mark.parametrize("bad", ["", "   ", "\n\t", "hello world", "!!!", "ＡＢＣ"])
def test_bad_text(bad: str) -> None:
    with pytest.raises(InputError) as err:
        analyze(bad)
    assert "\n" not in str(err.value)


def test_too_long() -> None:
    assert MAX_TEXT_CHARS >= 50_000
    with pytest.raises(InputError, match="limit"):
        analyze("好" * (MAX_TEXT_CHARS + 1))
    with pytest.raises(InputError, match="limit"):
        per_char_pinyin("好" * (MAX_TEXT_CHARS + 1))


def test_latin_skipped_with_warning(caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.WARNING, logger="ttvs.text"):
        syl = analyze("我用Python写代码")
    assert "".join(s.text for s in syl) == "我用写代码"
    assert syl[1].break_after >= Break.WORD  # the skipped word still ends a word
    assert "Python" in caplog.text


@pytest.mark.slow
def test_long_text_20000_chars() -> None:
    line = "今天天气很好，我们去公园散步。银行行长说：“利率将下调0.5%。”\n"
    n = 20_000 // len(line)
    syl = analyze(line * n)
    one = analyze(line)
    assert len(syl) == n * len(one) > 14_000
    assert syl[-len(one) :] == one


@pytest.mark.parametrize(
    ("text", "char", "reading"),
    [
        ("《史记·李斯列传》", "传", "zhuan4"),  # context rule: book titles
        ("这条河很长", "长", "chang2"),  # context rule: degree adverb + 长
        ("尽得其真传", "尽", "jin4"),  # default reading without a phrase
        ("尽管如此", "尽", "jin3"),  # ... the phrase dictionary still wins
        ("把盐撒在地上", "撒", "sa3"),
        ("不要撒谎", "撒", "sa1"),
        ("预见性地警告", "地", "de5"),
        ("刨子", "刨", "bao4"),
        ("挥棒来强调节拍", "调", "diao4"),  # own phrase 调节 may not cut the word 强调
        ("空调坏了", "调", "tiao2"),  # own phrase table
        ("把羽毛弄干", "弄", "nong4"),  # the verb 弄 before a result complement
        ("弄不清楚", "弄", "nong4"),
        ("住在弄堂里", "弄", "long4"),  # ... the noun "lane" keeps lòng
        ("好可爱哦！", "哦", "o5"),  # the clause-final particle is toneless
        ("吟哦。", "哦", "e2"),
        ("利润率下降", "率", "lv4"),  # 率 as the suffix "rate"
        ("校长率团出访", "率", "shuai4"),  # ... 率 before the group it leads
        ("利率部分上调", "率", "lv4"),
        ("他为人敦朴", "朴", "pu3"),  # pypinyin's phrases read X朴 as the surname piáo
        ("他去了都柏林", "都", "du1"),  # ... and Dublin as dōu
    ],
)
def test_polyphone_rules(text: str, char: str, reading: str) -> None:
    tokens = per_char_pinyin(text)
    assert tokens[text.index(char)] == reading


@pytest.mark.parametrize(
    "text, expected",
    [
        ("这个箱子很重", "zhe4 ge5 xiang1 zi5 hen3 zhong4"),
        ("他长高了", "ta1 zhang3 gao1 le5"),
        ("我得走了", "wo3 dei3 zou3 le5"),
        ("你得好好学习", "ni3 dei3 hao3 hao3 xue2 xi2"),
        ("他写得好", "ta1 xie3 de5 hao3"),
        ("你跑得真快", "ni3 pao3 de5 zhen1 kuai4"),
        ("一行字", "yi1 hang2 zi4"),
        ("一行人", "yi1 xing2 ren2"),
        ("获得好评", "huo4 de2 hao3 ping2"),
        ("不要重复", "bu4 yao4 chong2 fu4"),
    ],
)
def test_everyday_polyphones(text, expected):
    assert " ".join(per_char_pinyin(text)) == expected


def test_traditional_characters_read_like_simplified():
    trad = analyze("銀行行長在長城上。頭髮很長。")
    simp = analyze("银行行长在长城上。头发很长。")
    assert [s.pinyin for s in trad] == [s.pinyin for s in simp]
    assert trad[0].text == "銀"  # the syllables keep the characters as written


@pytest.mark.parametrize(
    ("sentence", "expected"),
    [
        ("你去哪儿", "ni3 qu4 na3 er5"),  # 儿化: toneless suffix
        ("差一点儿", "cha4 yi1 dian3 er5"),  # through CC-CEDICT's 一点儿
        ("今儿个", "jin1 er5 ge4"),  # inside a word
        ("小孩儿喜欢玩儿", "xiao3 hai2 er5 xi3 huan1 wan2 er5"),
        ("我的女儿", "wo3 de5 nv3 er2"),  # a full syllable
        ("婴儿", "ying1 er2"),
        ("儿子", "er2 zi5"),
    ],
)
def test_rhotic_suffix_is_told_from_a_full_er(sentence, expected):
    assert " ".join(s.pinyin for s in analyze(sentence)) == expected
