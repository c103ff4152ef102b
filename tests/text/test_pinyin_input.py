"""Pinyin input mode."""

from __future__ import annotations

import pytest

from ttvs.errors import InputError
from ttvs.text import format_pinyin, parse_pinyin
from ttvs.types import Break


def pys(text: str) -> list[str]:
    return [s.pinyin for s in parse_pinyin(text)]


def test_basic() -> None:
    syl = parse_pinyin("ni3 hao3")
    assert [(s.text, s.pinyin, s.initial, s.final, s.tone) for s in syl] == [
        ("ni3", "ni3", "n", "i", 3),
        ("hao3", "hao3", "h", "ao", 3),
    ]


@pytest.mark.parametrize("spelling", ["lü4", "lv4", "lu:4", "LV4", "Lü4", "lǜ"])
def test_u_umlaut_spellings(spelling: str) -> None:
    (s,) = parse_pinyin(spelling)
    assert (s.pinyin, s.initial, s.final, s.tone, s.text) == ("lv4", "l", "v", 4, spelling)


def test_neutral_tone_and_case() -> None:
    assert pys("ma MA5 de5 De") == ["ma5", "ma5", "de5", "de5"]
    assert pys("NI3HAO3") == ["ni3", "hao3"]  # run together
    assert pys("nu:e4 nue4 nve4") == ["nve4"] * 3
    assert pys("ju4 jv4 yuan2") == ["ju4", "ju4", "yuan2"]
    assert [s.final for s in parse_pinyin("yuan2 shi4 er2")] == ["van", "-i", "er"]


def test_punctuation_makes_pauses() -> None:
    syl = parse_pinyin("ni3 hao3, shi4 jie4. zai4\n\njian4")
    assert [s.break_after for s in syl] == [
        Break.WORD, Break.PHRASE, Break.WORD, Break.SENTENCE, Break.PARAGRAPH, Break.WORD,
    ]  # fmt: skip
    assert format_pinyin(syl) == "ni3 hao3 , shi4 jie4 . zai4 . jian4"
    assert [s.break_after for s in parse_pinyin("ni3hao3！")] == [Break.NONE, Break.SENTENCE]
    assert [s.break_after for s in parse_pinyin("ni3，hao3")] == [Break.PHRASE, Break.WORD]


@pytest.mark.parametrize(
    ("bad", "token"),
    [("xa3", "xa3"), ("ni3 xa3", "xa3"), ("ma7", "ma7"), ("ma0", "ma0"), ("ma33", "ma33"),
     ("ni3 你", "你"), ("hello", "hello"), ("ni3 5", "5")],
)  # fmt: skip
def test_errors_name_the_token(bad: str, token: str) -> None:
    with pytest.raises(InputError) as err:
        parse_pinyin(bad)
    assert repr(token) in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("bad", ["", "  ", ",.!"])
def test_empty(bad: str) -> None:
    with pytest.raises(InputError):
        parse_pinyin(bad)


def test_run_together_pinyin_gets_a_hint():
    with pytest.raises(InputError, match=r"ni\? hao3"):
        parse_pinyin("nihao3")
