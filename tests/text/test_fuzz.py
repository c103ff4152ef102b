"""Fuzzing the text front end: any string gives syllables or one clear InputError/UsageError.

Bounded: a fixed number of examples per property and no deadline (no timing assertions;
``TTVS_FUZZ_EXAMPLES=5000`` with ``TTVS_FUZZ_RANDOM=1`` for a long hunt); the
examples mix arbitrary code points (surrogates included) with the character classes that broke
the front end before (digits of other scripts, invisible characters, numbers, units, polyphones).
"""

from __future__ import annotations

import logging
import os

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ttvs.errors import InputError, UsageError
from ttvs.text import analyze, format_pinyin, normalize, parse_pinyin, per_char_pinyin

_PICKED = (
    "0123456789٠١٢٣۴३๓৩０１²³¹₂①⑩⑴⒈➊Ⅻ〥½⅓.,:;-/%‰~～—年月日号点个元万kgmlh°C℃¥$+=后第密码 \n\t\r"
    "银行长重得地了还传你好我有们的一二两十百千万亿〇\u200b\u00ad\ufe0f\ufeff\u200d\u202e\u0301"
    "\x00\u2028\u2029abcnihaoxue\u00fc:é😀가かАא\ue000\ud800\udfff"
)
_CHARS = st.one_of(
    st.sampled_from(_PICKED),
    st.characters(),  # any code point except surrogates
    st.characters(min_codepoint=0x4E00, max_codepoint=0x9FFF),  # hanzi
)
_TEXT = st.text(_CHARS, max_size=40)
_FUZZ = settings(
    max_examples=int(os.environ.get("TTVS_FUZZ_EXAMPLES", "120")),
    deadline=None,
    database=None,
    derandomize=not os.environ.get("TTVS_FUZZ_RANDOM"),  # the same examples every run
    suppress_health_check=[HealthCheck.too_slow],
)


def _ok(call, text: str) -> None:
    try:
        call(text)
    except (InputError, UsageError) as exc:
        assert "\n" not in str(exc) and str(exc)  # one clear line


@_FUZZ
@given(_TEXT)
def test_analyze_any_text(text: str) -> None:
    logging.disable(logging.WARNING)
    try:
        _ok(analyze, text)
        _ok(normalize, text)
        _ok(per_char_pinyin, text)
    finally:
        logging.disable(logging.NOTSET)


_PINYIN = st.lists(
    st.one_of(st.sampled_from(["ni3", "hao3", "lv4", "lu:4", "nǐ", " ", ",", "。", "5"]), _CHARS),
    max_size=12,
).map("".join)


@_FUZZ
@given(_PINYIN)
def test_parse_pinyin_any_text(text: str) -> None:
    _ok(parse_pinyin, text)


_HANZI = st.text(
    st.sampled_from("银行长重得地了还传你好我有们的是在中国人学生。，"), min_size=1, max_size=12
)
_INVISIBLE = st.sampled_from(["\u200b", "\u200c", "\u200d", "\u00ad", "\ufeff", "\ufe0f", "\u2060"])


@_FUZZ
@given(_HANZI, st.lists(st.tuples(st.integers(0, 12), _INVISIBLE), max_size=4))
def test_invisible_characters_never_change_the_reading(text: str, inserts) -> None:
    if not any("\u4e00" <= c <= "\u9fff" for c in text):
        return
    noisy = text
    for pos, ch in sorted(inserts, reverse=True):
        noisy = noisy[:pos] + ch + noisy[pos:]
    assert format_pinyin(analyze(noisy)) == format_pinyin(analyze(text))
    assert per_char_pinyin(noisy) == per_char_pinyin(text)


_DIGIT_SCRIPTS = st.sampled_from([0x0660, 0x06F0, 0x0966, 0x09E6, 0x0E50, 0x0F20, 0xFF10, 0x1D7CE])


@_FUZZ
@given(
    st.text(st.sampled_from("0123456789.:-/%年月日个元点第kg"), min_size=1, max_size=14),
    _DIGIT_SCRIPTS,
)
def test_digits_of_any_script_read_like_ascii(text: str, zero: int) -> None:
    other = "".join(chr(zero + int(c)) if c.isdigit() else c for c in text)
    assert normalize(other) == normalize(text)
