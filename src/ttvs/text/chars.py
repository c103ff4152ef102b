"""What the text front end does with each class of character before anything reads it.

The policy (README, "Limits"), applied by :func:`ttvs.text.normalize`, :func:`ttvs.text.analyze`,
:func:`ttvs.text.per_char_pinyin` and (the first two rows) :func:`ttvs.text.parse_pinyin`:

========================================  ==================================================
character class                           treatment
========================================  ==================================================
lone surrogates (U+D800-DFFF, Python      :class:`~ttvs.errors.InputError` naming the position:
API only: never valid decoded text)       the caller decoded something wrongly
invisible and format characters (Cf:      removed before segmentation and polyphone choice, so
ZWSP, ZWJ/ZWNJ, word joiner, soft         银<ZWSP>行 is 银行 (yin2 hang2); no warning
hyphen, BOM, bidi marks, tags), the
other default-ignorables (variation
selectors, CGJ, Hangul fillers) and
control characters that are not
whitespace (NUL, ESC, DEL, C1)
line separators (CR, VT, FF, NEL,         a line end (a sentence break), like LF
U+2028, file/group/record separators)
combining marks (Mn, Mc, Me)              ignored for reading (a hanzi with a mark is read as
                                          the hanzi); kept on their base in ``--per-char``
digits of any script (Nd: Arabic-Indic    read as numbers, like ASCII digits: 我有٣个 is
٣, Devanagari ३, Thai ๓, Bengali ৩,        我有三个 (:func:`ascii_digits`)
full-width, mathematical ...)
superscript digits after a number         an exponent: 10² is 十的二次方 (after a unit letter
                                          they stay part of the unit: m² is 平方米)
other numeric characters with a whole     one number each, read on its own: ①② are 一 二 (not
value (circled ①, parenthesized ⑴,        十二), Ⅻ is 十二, Suzhou 〥 is 五
full-stop ⒈, dingbat ➊, Roman Ⅻ,
Suzhou 〡, counting rods)
vulgar fractions                          as fractions: ½ is 二分之一
letters of other scripts, kana, Hangul,   skipped with one warning per call (they end a word);
emoji, symbols, private use,              text with no hanzi at all is refused (InputError)
unassigned code points
========================================  ==================================================
"""

from __future__ import annotations

import re
import unicodedata

from ttvs.errors import InputError

#: A hanzi: CJK unified ideographs (with extensions and compatibility forms) and 〇.
HANZI_RE = re.compile(r"[\u3007\u3400-\u4dbf\u4e00-\u9fff\uf900-\ufaff\U00020000-\U0003134f]")

_SURROGATE_RE = re.compile("[\ud800-\udfff]")

# Removed for reading: the format characters (Cf, Unicode 14 as in Python 3.11's unicodedata),
# the other Default_Ignorable_Code_Points (DerivedCoreProperties.txt: the combining grapheme
# joiner, Hangul fillers, Khmer inherent vowels, Mongolian free variation selectors, variation
# selectors VS1-256, reserved U+2065, U+FFF0-FFF8 and the rest of the tag plane) and the control
# characters that are not whitespace (tab and the line ends stay; the line ends become LF below).
_IGNORABLE_RE = re.compile(
    "["
    "\x00-\x08\x0e-\x1b\x7f-\x84\x86-\x9f"  # Cc
    "\u00ad\u0600-\u0605\u061c\u06dd\u070f\u0890\u0891\u08e2\u180e\u200b-\u200f"
    "\u202a-\u202e\u2060-\u2064\u2066-\u206f\ufeff\ufff9-\ufffb\U000110bd\U000110cd"
    "\U00013430-\U00013438\U0001bca0-\U0001bca3\U0001d173-\U0001d17a\U000e0001"
    "\U000e0020-\U000e007f"  # Cf
    "\u034f\u115f\u1160\u17b4\u17b5\u180b-\u180f\u2065\u3164\ufe00-\ufe0f\uffa0"
    "\ufff0-\ufff8\U000e0000-\U000e0fff"  # the other default-ignorables
    "]+"
)
_LINE_ENDS = str.maketrans(dict.fromkeys("\x0b\x0c\x1c\x1d\x1e\x1f\x85\u2028", "\n"))

_SUPERSCRIPTS = "⁰¹²³⁴⁵⁶⁷⁸⁹"


def check_unicode(text: str) -> None:
    """Raise :class:`InputError` if ``text`` holds a lone surrogate (not valid Unicode text).

    >>> check_unicode("你好")
    >>> check_unicode("\\ud800你好")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ttvs.errors.InputError: the text holds a lone surrogate U+D800 at character 0, ...
    """
    m = _SURROGATE_RE.search(text)
    if m is not None:
        raise InputError(
            f"the text holds a lone surrogate U+{ord(m.group(0)):04X} at character {m.start()}, "
            "which is not valid Unicode: decode the input with errors='replace' or fix its "
            "encoding"
        )


def strip_invisible(text: str) -> str:
    """``text`` without invisible, format and control characters; line separators as ``\\n``.

    Parameters
    ----------
    text : str
        Any text (lone surrogates should have been refused by :func:`check_unicode`).

    Returns
    -------
    str
        ``text`` with Cf characters (ZWSP, ZWJ, soft hyphen, BOM, bidi marks, tags ...), the
        other default-ignorable code points (variation selectors ...) and the non-whitespace
        control characters removed; CR LF, CR and the other line separators become ``\\n``.

    Examples
    --------
    >>> strip_invisible("银\\u200b行"), strip_invisible("你\\xad好\\ufe0f")
    ('银行', '你好')
    >>> strip_invisible("a\\r\\nb\\rc")
    'a\\nb\\nc'
    """
    if text.isascii() and text.isprintable():
        return text
    text = _IGNORABLE_RE.sub("", text)
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    return text.translate(_LINE_ENDS)


def is_mark(ch: str) -> bool:
    """Whether ``ch`` is a combining mark (Mn, Mc, Me)."""
    return unicodedata.category(ch)[0] == "M"


def drop_marks(text: str) -> str:
    """``text`` without combining marks (they are ignored for reading)."""
    if text.isascii():
        return text
    return "".join(ch for ch in text if not is_mark(ch))


def ascii_digits(text: str) -> str:
    """Decimal digits of every script (Unicode Nd) -> ASCII ``0-9``, so that they are numbers.

    >>> ascii_digits("我有٣个"), ascii_digits("१२३"), ascii_digits("๒๕๖๗年")
    ('我有3个', '123', '2567年')
    """
    if text.isascii():
        return text
    return "".join(
        str(d) if not ch.isascii() and (d := unicodedata.decimal(ch, None)) is not None else ch
        for ch in text
    )


def numeric_characters(text: str, read_integer) -> str:
    """Numeric characters that are not plain digits -> what a reader says (before NFKC).

    Parameters
    ----------
    text : str
        Raw text.
    read_integer : callable
        ``str -> str``, a non-negative integer string spelled out in hanzi
        (:func:`ttvs.text.normalize.integer`).

    Returns
    -------
    str
        Superscript digits after a digit as an exponent (``10²`` -> ``10的二次方``); every other
        numeric character with a whole value that is neither a decimal digit, a superscript or
        subscript, nor a hanzi (``①``, ``⑴``, ``⒈``, ``➊``, ``Ⅻ``, ``〡``) as its number in
        hanzi, one character at a time; the rest unchanged (NFKC and :func:`ascii_digits` do
        decimal digits, super- and subscripts elsewhere, and fractions such as ``½``).

    Examples
    --------
    >>> from ttvs.text.normalize import integer
    >>> numeric_characters("①苹果②梨 10²米 Ⅻ", integer)
    '一苹果二梨 10的二次方米 十二'
    """
    if text.isascii():
        return text
    text = re.sub(
        rf"(?<=\d)[{_SUPERSCRIPTS}]+",
        lambda m: "的" + read_integer(ascii_digits(unicodedata.normalize("NFKC", m.group(0))))
        + "次方",
        text,
    )  # fmt: skip
    out = []
    for ch in text:
        if ch.isascii() or not ch.isnumeric():
            out.append(ch)
            continue
        value = unicodedata.numeric(ch)
        nfkc = unicodedata.normalize("NFKC", ch)
        if (
            unicodedata.decimal(ch, None) is not None  # 3 of any script: ascii_digits
            or "⁄" in nfkc  # ½ -> 1⁄2: a fraction, read by the fraction rule
            or HANZI_RE.fullmatch(ch)  # 一 万 亿 参 are read as hanzi
            # ² ₂ not after a digit: NFKC makes a digit among digits (H₂O, m²)
            or unicodedata.decomposition(ch).startswith(("<super>", "<sub>"))
            or value != int(value)
            or value < 0
        ):
            out.append(ch)
        else:
            out.append(read_integer(str(int(value))))
    return "".join(out)
