"""Text normalization: numbers, dates, times, units and symbols -> speakable hanzi.

First the characters are prepared (:mod:`ttvs.text.chars`, the policy for every character
class): invisible and format characters are removed, numeric characters such as ``①`` and ``Ⅻ``
are spelled out, the text is NFKC-normalized (full-width digits, letters and signs become
half-width; full-width punctuation that NFKC maps, such as ``，`` -> ``,``, keeps its meaning),
digits of every script become ASCII digits (``٣`` -> ``3``) and combining marks are dropped.
Then the rules run in this order:

1. dates ``2024年3月5日``, ``2024-03-05``, ``2024/3/5`` (years digit by digit: 二零二四年);
2. year ranges ``2019-2020赛季`` (二零一九到二零二零); times ``12:30`` and ``12:30:15``
   (十二点三十分十五秒; ``:05`` -> 零五分); other ``a:b`` are scores (``2:1`` -> 二比一);
3. percentages and per-mille ``50%`` ``3.5‰`` (百分之五十, 千分之三点五), their ranges
   ``3%-5%`` / ``3-5%`` (百分之三到百分之五), and fractions ``1/2`` (二分之一);
4. codes after 密码, 编号, 房间, ... and generations ``95后`` digit by digit; phone-like digit
   strings -- 7 or more digits, ``010-12345678``, ``138-0013-8000`` -- read
   digit by digit with 幺 for 1 (``13800138000`` -> 幺三八...);
5. ranges ``3-5`` / ``3~5`` (三到五) and signs ``-5`` (负五);
6. numbers with units or currency signs from ``data/text/units.csv`` (``5kg`` -> 五公斤,
   ``¥20`` -> 二十元); the other numbers: integers by cn2an (一百二十三), ``2`` before a measure
   word as 两, decimals 三点一四, integers with a leading 0 or over 16 digits digit by digit;
7. the symbols of ``units.csv`` marked ``any`` (``+`` 加, ``=`` 等于, ...).

Latin letters and other scripts are left in place; :func:`ttvs.text.analyze` skips them with a
warning (policy documented there).

Examples
--------
>>> normalize("2024年3月5日 12:30，气温25℃，降水概率50%")
'二零二四年三月五日 十二点三十分,气温二十五摄氏度,降水概率百分之五十'
"""

from __future__ import annotations

import logging
import re
import unicodedata
from functools import cache

from ttvs.errors import DataFileError
from ttvs.resources import read_csv
from ttvs.text.chars import (
    ascii_digits,
    check_unicode,
    drop_marks,
    numeric_characters,
    strip_invisible,
)

log = logging.getLogger(__name__)

_DIGITS = "零一二三四五六七八九"
_PHONE_DIGITS = "零幺二三四五六七八九"
#: measure words after which a lone 2 is read 两 (两个, 两天), not 二
_LIANG_BEFORE = set("个位只条本次天年名种件张台辆场项把块斤头匹封枚座架层届页句")


def digits(s: str, *, phone: bool = False) -> str:
    """Read a digit string digit by digit (``phone``: 1 as 幺).

    >>> digits("2024"), digits("110", phone=True)
    ('二零二四', '幺幺零')
    """
    table = _PHONE_DIGITS if phone else _DIGITS
    return "".join(table[int(c)] for c in s if c.isdigit())


def integer(s: str) -> str:
    """Read a non-negative integer string as a number (一百二十三); long ones digit by digit.

    >>> integer("10"), integer("1024"), integer("100000000"), integer("007"), integer("2000")
    ('十', '一千零二十四', '一亿', '零零七', '两千')
    """
    s = s.replace(",", "")
    if len(s) > 1 and s[0] == "0" or len(s) > 16:
        return digits(s)
    import cn2an  # lazy: 0.1 s to import

    out = cn2an.an2cn(s, "low")
    # a leading 2 of thousands and up is spoken 两: 两千, 两万, 两亿 (not in 十二万)
    return "两" + out[1:] if out[:2] in ("二千", "二万", "二亿") else out


def number(s: str) -> str:
    """Read an unsigned integer or decimal (``3.14`` -> 三点一四).

    >>> number("3.14"), number("0.5"), number("1,000")
    ('三点一四', '零点五', '一千')
    """
    whole, _, frac = s.partition(".")
    out = integer(whole) if whole else "零"
    return out + ("点" + digits(frac) if frac else "")


@cache
def _units() -> tuple[dict[str, str], dict[str, str], dict[str, str]]:
    after, before, anywhere = {}, {}, {}
    for row in read_csv("text/units.csv"):
        table = {"after": after, "before": before, "any": anywhere}.get(row["where"])
        if table is None or not row["symbol"] or not row["reading"]:
            raise DataFileError("ttvs/data/text/units.csv", "bad row", row["symbol"])
        table[unicodedata.normalize("NFKC", row["symbol"])] = row["reading"]
    return after, before, anywhere


def _alternation(keys) -> str:
    return "|".join(re.escape(k) for k in sorted(keys, key=len, reverse=True))


@cache
def _patterns() -> dict[str, re.Pattern]:
    after, before, anywhere = _units()
    num = r"\d+(?:,\d{3})*(?:\.\d+)?"
    return {
        "date": re.compile(
            r"(\d{4})\s*(?:年|[-/.])\s*(\d{1,2})\s*(?:月|[-/.])\s*(\d{1,2})(?=\s*[日号])"
            r"|(\d{4})[-/.](\d{1,2})[-/.](\d{1,2})(?!\d)"
        ),
        "year_range": re.compile(
            r"(?<![\d.])(\d{4})\s*[-–—~～至到]\s*(\d{4})(?=\s*(?:年|赛季|学年|财年|年度))"
        ),
        "year": re.compile(r"(?<![\d.])(\d{2,4})(?=\s*年)"),
        "ratio": re.compile(r"(?<![\d:.])(\d+):(\d+)(?![\d:])"),
        "time": re.compile(r"(?<![\d:])(\d{1,2}):(\d{2})(?::(\d{2}))?(?![\d:])"),
        "percent_range": re.compile(
            rf"(?<![\d.])({num})\s*([%‰]?)\s*[-~～—至到]\s*({num})\s*([%‰])"
        ),
        # a minus is a sign only where no number or percent ends just before it (3%-5%)
        "percent": re.compile(rf"(?:(?<![\d%‰.])(-))?({num})\s*([%‰])"),
        "fraction": re.compile(r"(?<![\d/.])(\d{1,6})/(\d{1,6})(?![\d/.])"),
        # numbers that are codes, read digit by digit: 密码123456, 房间302, 95后 (a generation)
        "code": re.compile(
            r"(密码|验证码|编号|号码|账号|卡号|房间号?|车次|航班号?|邮编|学号|工号|型号)"
            r"(\s*[:是为]?\s*)(\d{2,})"
        ),
        "generation": re.compile(r"(?<![\d.])(\d{2})(?=后(?!\d))"),
        "per": re.compile(r"(?<=[元块角])/(?=[\u4e00-\u9fff])"),
        "phone": re.compile(r"(?<![\d.])(?:\d{7,}|\d{3,4}-\d{7,8}|\d{3}-\d{3,4}-\d{4})(?![\d.])"),
        "range": re.compile(rf"(?<![\d.])({num})\s*[-~～—]\s*({num})(?![\d.])"),
        "currency": re.compile(rf"({_alternation(before)})\s*({num})"),
        "unit": re.compile(rf"({num})\s*({_alternation(after)})(?![A-Za-z])"),
        # a hanzi may stand right before the sign (气温-5度): only ASCII letters/digits may not
        "signed": re.compile(rf"(?<![0-9A-Za-z.])-({num})"),
        "number": re.compile(num),
        "symbol": re.compile(_alternation(anywhere)),
    }


def _date(m: re.Match) -> str:
    y, mo, d = (m.group(1), m.group(2), m.group(3)) if m.group(1) else m.group(4, 5, 6)
    if not (1 <= int(mo) <= 12 and 1 <= int(d) <= 31):
        return m.group(0)  # not a date (2024-13-45): the number rules read it
    tail = "" if m.group(1) else "日"
    return f"{digits(y)}年{integer(mo.lstrip('0') or '0')}月{integer(d.lstrip('0') or '0')}" + tail


def _time(m: re.Match) -> str:
    h, mi, s = m.group(1), m.group(2), m.group(3)
    if int(h) > 24 or int(mi) > 59 or (s and int(s) > 59):
        return m.group(0).replace(":", "比")  # a score such as 3:30 of a match? read 比

    def two(x: str) -> str:
        return ("零" + digits(x[1])) if x[0] == "0" and x != "00" else integer(x.lstrip("0") or "0")

    out = f"{integer(h.lstrip('0') or '0')}点"
    out += "整" if mi == "00" and not s else f"{two(mi)}分"
    return out + (f"{two(s)}秒" if s else "")


def _currency(m: re.Match) -> str:
    """``¥20`` -> 二十元; the unit is not said twice when the text writes it too (``¥20元``)."""
    unit = _units()[1][m.group(1)]
    said = m.string.startswith(unit, m.end())
    return number(m.group(2)) + ("" if said else unit)


def _percent(value: str, sign: str) -> str:
    return ("百分之" if sign != "‰" else "千分之") + number(value)


def normalize(text: str) -> str:
    """Spell out numbers, dates, times, units and symbols (see the module docstring).

    Parameters
    ----------
    text : str
        Raw input text.

    Returns
    -------
    str
        NFKC-normalized text with every rule applied; punctuation, letters and other scripts
        are kept; invisible characters and combining marks are removed.

    Raises
    ------
    InputError
        ``text`` holds a lone surrogate (see :func:`ttvs.text.chars.check_unicode`).

    Examples
    --------
    >>> normalize("电话13800138000，体重5kg，跑了3km，价格¥20，约3-5天，-5℃")
    '电话幺三八零零幺三八零零零,体重五公斤,跑了三公里,价格二十元,约三到五天,负五摄氏度'
    >>> normalize("2个苹果，3.14，第2名")
    '两个苹果,三点一四,第二名'
    >>> normalize("我有٣个，银\u200b行，½，①②")
    '我有三个,银行,二分之一,一二'
    """
    p = _patterns()
    after, before, anywhere = _units()
    check_unicode(text)
    t = numeric_characters(strip_invisible(text), integer)
    t = unicodedata.normalize("NFKC", t)
    t = drop_marks(ascii_digits(t.replace("\u2044", "/").replace("\u2215", "/")))  # ½ -> 1⁄2
    t = p["date"].sub(_date, t)
    t = p["year_range"].sub(lambda m: f"{digits(m.group(1))}到{digits(m.group(2))}", t)
    t = p["year"].sub(lambda m: digits(m.group(1)), t)
    t = p["time"].sub(_time, t)
    t = p["ratio"].sub(lambda m: f"{m.group(1)}比{m.group(2)}", t)  # a score: 2:1 -> 二比一
    t = p["percent_range"].sub(
        lambda m: (
            _percent(m.group(1), m.group(2) or m.group(4)) + "到" + _percent(m.group(3), m.group(4))
        ),
        t,
    )
    t = p["percent"].sub(
        lambda m: (
            ("负" if m.group(1) else "")
            + ("百分之" if m.group(3) == "%" else "千分之")
            + number(m.group(2))
        ),
        t,
    )
    t = p["code"].sub(lambda m: m.group(1) + m.group(2) + digits(m.group(3), phone=True), t)
    t = p["generation"].sub(lambda m: digits(m.group(1)), t)
    t = p["phone"].sub(lambda m: digits(m.group(0), phone=True), t)
    t = p["fraction"].sub(lambda m: f"{number(m.group(2))}分之{number(m.group(1))}", t)
    t = p["currency"].sub(_currency, t)
    t = p["range"].sub(lambda m: f"{m.group(1)}到{m.group(2)}", t)
    t = p["signed"].sub(lambda m: "负" + m.group(1), t)
    t = p["unit"].sub(lambda m: number(m.group(1)) + after[m.group(2)], t)
    t = p["per"].sub("每", t)  # 100元/斤 -> 一百元每斤

    def plain(m: re.Match) -> str:
        s = m.group(0)
        nxt = t[m.end() : m.end() + 1]
        before = t[max(0, m.start() - 8) : m.start()]
        ordinal = before.endswith("第") or re.search(r"第[^\s,，。；;]*到$", before)
        if s == "2" and nxt in _LIANG_BEFORE and not ordinal:
            return "两"
        return number(s)

    t = p["number"].sub(plain, t)
    t = p["symbol"].sub(lambda m: anywhere[m.group(0)], t)
    return t
