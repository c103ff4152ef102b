"""The policy for every class of character (ttvs.text.chars), one test per repro of issue 9."""

from __future__ import annotations

import logging
import unicodedata

import pytest

import ttvs
from ttvs.errors import InputError
from ttvs.text import analyze, format_pinyin, normalize, parse_pinyin, per_char_pinyin
from ttvs.text.chars import ascii_digits, strip_invisible


def pinyin(text: str) -> str:
    return format_pinyin(analyze(text))


# --- digits of every script are numbers --------------------------------------------------------

#: the digit 3 of each script with a decimal digit block that a Chinese text may quote
THREES = {
    "ASCII": "3",
    "full-width": "３",
    "Arabic-Indic": "٣",
    "Extended Arabic-Indic": "۳",
    "Devanagari": "३",
    "Bengali": "৩",
    "Gurmukhi": "੩",
    "Gujarati": "૩",
    "Tamil": "௩",
    "Telugu": "౩",
    "Thai": "๓",
    "Lao": "໓",
    "Tibetan": "༣",
    "Myanmar": "၃",
    "Khmer": "៣",
    "Mongolian": "᠓",
    "N'Ko": "߃",
    "mathematical bold": "𝟑",
}


@pytest.mark.parametrize("script", sorted(THREES))
def test_digit_of_every_script_is_read_as_a_number(script: str) -> None:
    """Issue 9 repro: ``ttvs pinyin 我有٣个`` was ``internal error: ValueError``."""
    assert pinyin(f"我有{THREES[script]}个") == "wo3 you3 san1 ge4"


def test_every_unicode_decimal_digit_is_a_number() -> None:
    """All 650-odd Nd characters: none reaches cn2an as a non-ASCII digit."""
    nd = [chr(c) for c in range(0x110000) if unicodedata.category(chr(c)) == "Nd"]
    assert len(nd) > 600
    assert ascii_digits("".join(nd)) == "".join(str(unicodedata.decimal(c)) for c in nd)
    said = ["零零", "十一", "二十二", "三十三", "四十四", "五十五", "六十六", "七十七", "八十八"]
    for d in nd:
        assert normalize(f"{d}{d}个") == (said + ["九十九"])[unicodedata.decimal(d)] + "个"


@pytest.mark.parametrize(
    ("text", "read"),
    [
        ("١٢٣元", "一百二十三元"),  # multi-digit numbers keep their value
        ("٢٠٢٤年٣月٥日", "二零二四年三月五日"),  # the date rule sees them too
        ("๑๒:๓๐", "十二点三十分"),
        ("५०%", "百分之五十"),
        ("१३८००१३८०००", "幺三八零零幺三八零零零"),
        ("①苹果②梨", "一苹果二梨"),  # list markers one by one, not 十二
        ("⑩", "十"),
        ("⑴⑵", "一二"),
        ("⒈", "一"),
        ("➊❷", "一二"),
        ("Ⅻ", "十二"),
        ("〥个", "五个"),  # Suzhou numeral
        ("½杯", "二分之一杯"),
        ("⅓", "三分之一"),
        ("10²", "十的二次方"),  # a superscript after a number is an exponent
        ("5m²", "五平方米"),  # ... after a unit it is the unit's
        ("H₂O", "H二O"),
        ("一二三", "一二三"),  # hanzi numerals stay hanzi
    ],
)
def test_numeric_characters(text: str, read: str) -> None:
    assert normalize(text) == read


# --- invisible characters do not change the reading ---------------------------------------------

INVISIBLE = {
    "zero-width space": "\u200b",
    "zero-width non-joiner": "\u200c",
    "zero-width joiner": "\u200d",
    "word joiner": "\u2060",
    "soft hyphen": "\u00ad",
    "BOM": "\ufeff",
    "left-to-right mark": "\u200e",
    "right-to-left override": "\u202e",
    "isolate": "\u2066",
    "variation selector 16": "\ufe0f",
    "variation selector 1": "\ufe00",
    "ideographic variation selector": "\U000e0100",
    "tag": "\U000e0041",
    "combining grapheme joiner": "\u034f",
    "Hangul filler": "\u3164",
    "Mongolian vowel separator": "\u180e",
    "NUL": "\x00",
    "ESC": "\x1b",
    "DEL": "\x7f",
    "C1 control": "\x9b",
}


@pytest.mark.parametrize("name", sorted(INVISIBLE))
def test_invisible_characters_are_ignored(name: str, caplog: pytest.LogCaptureFixture) -> None:
    """Issue 9 repros: 银<ZWSP>行 read yin2 xing2; a soft hyphen or a variation selector turned
    你好 into ni3 hao4. Stripped before segmentation and polyphone choice, without a warning."""
    z = INVISIBLE[name]
    with caplog.at_level(logging.WARNING):
        assert pinyin(f"银{z}行") == "yin2 hang2"
        assert pinyin(f"你{z}好") == "ni3 hao3"
        assert pinyin(f"{z}你好{z}") == "ni3 hao3"
        assert per_char_pinyin(f"银{z}行") == ["yin2", "hang2"]
        assert format_pinyin(parse_pinyin(f"{z}ni3{z} hao3{z}")) == "ni3 hao3"
    assert caplog.records == []


def test_combining_marks_are_ignored_for_reading() -> None:
    assert pinyin("银\u0301行") == "yin2 hang2"
    assert per_char_pinyin("e\u0301好\u0301") == ["e\u0301", "hao3"]  # kept on a shown base
    assert format_pinyin(parse_pinyin("ni\u030c hao\u030c")) == "ni3 hao3"  # tone marks in pinyin


@pytest.mark.parametrize("end", ["\r\n", "\r", "\u2028", "\x85", "\x0c"])
def test_line_separators_end_a_line(end: str) -> None:
    assert pinyin(f"你好{end}世界") == "ni3 hao3 . shi4 jie4"
    assert strip_invisible(f"a{end}b") == "a\nb"


def test_only_invisible_characters_is_no_chinese() -> None:
    with pytest.raises(InputError, match="no Chinese"):
        analyze("\u200b\ufeff\u00ad")


# --- lone surrogates ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "call",
    [
        lambda t: ttvs.syllables(t),
        analyze,
        per_char_pinyin,
        normalize,
        lambda t: parse_pinyin("ni3 " + t),
    ],
)
def test_lone_surrogate_is_an_input_error(call) -> None:
    """Issue 9 repro: ``ttvs.syllables("\\ud800你好")`` was a UnicodeEncodeError."""
    with pytest.raises(InputError, match=r"lone surrogate U\+D800"):
        call("\ud800你好")


# --- other scripts, symbols, private use, unassigned: skipped with one warning -----------------


@pytest.mark.parametrize(
    "other",
    ["abc", "かな", "한국", "Привет", "😀", "\ue000", "\U000f0000", "\u0378", "\ufffd", "\uffff"],
)
def test_other_characters_are_skipped_with_a_warning(
    other: str, caplog: pytest.LogCaptureFixture
) -> None:
    with caplog.at_level(logging.WARNING):
        assert pinyin(f"你好{other}世界") == "ni3 hao3 shi4 jie4"
    assert len(caplog.records) == 1 and "skipped" in caplog.records[0].getMessage()
    with pytest.raises(InputError, match="no Chinese"):
        analyze(other)


def test_the_warning_quotes_the_skipped_words_as_typed(caplog: pytest.LogCaptureFixture) -> None:
    # it quoted the distinct letters run together: "such as 'iPhoner'" for iPhone ... Pro (QA)
    with caplog.at_level(logging.WARNING):
        assert pinyin("iPhone 15 Pro 很贵") == "shi2 wu3 hen3 gui4"
    (msg,) = [r.getMessage() for r in caplog.records]
    assert "skipped 9 non-Chinese character(s) such as 'iPhone', 'Pro':" in msg, msg


# --- the same through the CLI and the web (issue 9 repros) -------------------------------------


@pytest.mark.parametrize("text", ["我有٣个", "我有३个", "我有๓个", "我有৩个", "我有۳个"])
def test_cli_pinyin_reads_digits_of_other_scripts(text: str, capsys) -> None:
    from ttvs.cli import main

    assert main(["pinyin", text]) == 0
    assert capsys.readouterr().out == "wo3 you3 san1 ge4\n"


def test_cli_pinyin_ignores_invisible_characters(capsys) -> None:
    from ttvs.cli import main

    assert main(["pinyin", "银\u200b行 你\u00ad好 你好\ufe0f"]) == 0
    assert capsys.readouterr().out == "yin2 hang2 ni3 hao3 ni3 hao3\n"


def test_web_reads_digits_and_refuses_surrogates(tmp_path) -> None:
    """Over the web ``我有٣个`` was a 500 (and a cut ``/speak/stream``); a lone surrogate in the
    JSON (``"\\ud800"``) is the client's error."""
    from fastapi.testclient import TestClient

    from ttvs.web.server import create_app

    app = create_app(cache_dir=tmp_path / "cache")
    with TestClient(app, raise_server_exceptions=False) as client:
        try:
            r = client.post("/api/v1/speak", json={"text": "我有٣个", "engine": "silent"})
            assert r.status_code == 200, r.text
            assert [s["pinyin"] for s in r.json()["syllables"]] == ["wo3", "you3", "san1", "ge4"]
            r = client.post(
                "/api/v1/speak/stream", json={"text": "我有٣个。银\u200b行。", "engine": "silent"}
            )
            assert r.status_code == 200
            lines = [__import__("json").loads(x) for x in r.text.splitlines()]
            assert lines[-1].get("done") is True and len(lines) == 3
            body = '{"text": "\\ud800你好", "engine": "silent"}'
            for path in ("/api/v1/speak", "/api/v1/speak/stream"):
                r = client.post(path, content=body, headers={"content-type": "application/json"})
                assert 400 <= r.status_code < 500, (path, r.status_code, r.text)
        finally:
            app.state.service.close()
