"""Text normalization: numbers, dates, times, phone digits, units and symbols -> hanzi."""

from __future__ import annotations

import pytest

from ttvs.text import analyze, normalize

CASES = [
    ("2024年3月5日", "二零二四年三月五日"),
    ("2024-03-05", "二零二四年三月五日"),
    ("2024/3/5", "二零二四年三月五日"),
    ("1990年代", "一九九零年代"),
    ("3.14", "三点一四"),
    ("0.5", "零点五"),
    ("50%", "百分之五十"),
    ("３.５％", "百分之三点五"),  # full-width
    ("5‰", "千分之五"),
    ("12:30", "十二点三十分"),
    ("08:05:09", "八点零五分零九秒"),
    ("9:00", "九点整"),
    ("13800138000", "幺三八零零幺三八零零零"),
    ("010-12345678", "零幺零幺二三四五六七八"),
    ("5kg", "五公斤"),
    ("3km", "三公里"),
    ("3 km", "三公里"),
    ("25℃", "二十五摄氏度"),
    ("-5°C", "负五摄氏度"),
    ("120km/h", "一百二十公里每小时"),
    ("50m²", "五十平方米"),
    ("¥20", "二十元"),
    ("$3.5", "三点五美元"),
    ("3-5天", "三到五天"),
    ("1+1=2", "一加一等于二"),
    ("123", "一百二十三"),
    ("10", "十"),
    ("1,000,000", "一百万"),
    ("2个人", "两个人"),
    ("第2名", "第二名"),
    ("007", "零零七"),
    ("-12", "负十二"),
    ("H2O", "H二O"),  # letters stay (analyze skips them)
    ("2019-2020赛季", "二零一九到二零二零赛季"),
    ("1990-2000年", "一九九零到二零零零年"),
    ("1000-2000人", "一千到两千人"),
    ("2:1获胜", "二比一获胜"),
    ("138-0013-8000", "幺三八零零幺三八零零零"),
    ("20000", "两万"),
    ("12000", "一万二千"),
]


@pytest.mark.parametrize(("raw", "spoken"), CASES)
def test_normalize(raw: str, spoken: str) -> None:
    assert normalize(raw) == spoken


def test_analyze_reads_normalized_hanzi() -> None:
    syl = analyze("2024年3月5日12:30")
    assert "".join(s.text for s in syl) == "二零二四年三月五日十二点三十分"
    assert [s.pinyin for s in syl[:4]] == ["er4", "ling2", "er4", "si4"]
    phone = analyze("拨打13800138000")
    assert [s.pinyin for s in phone[2:5]] == ["yao1", "san1", "ba1"]


def test_units_only_after_numbers() -> None:
    # "m" alone is a letter, not a unit; "5m" is five metres
    assert normalize("5m") == "五米"
    assert normalize("m") == "m"
    assert normalize("5min") == "五分钟"


@pytest.mark.parametrize(
    "raw, spoken",
    [
        ("气温-5度", "气温负五度"),  # a minus right after a hanzi is a sign
        ("温度从-5到5度", "温度从负五到五度"),
        ("3-5%", "百分之三到百分之五"),  # a percent range, not 三负百分之五
        ("涨了3%-5%", "涨了百分之三到百分之五"),
        ("比去年-3%", "比去年负百分之三"),
        ("1/2", "二分之一"),
        ("3/4的人", "四分之三的人"),
        ("第1-2名", "第一到二名"),  # ordinal: 二, not 两
        ("1-2个", "一到两个"),
    ],
)
def test_signs_ranges_and_fractions(raw, spoken):
    assert normalize(raw) == spoken


def test_impossible_dates_are_not_dates():
    assert "月" not in normalize("2024-13-45")


@pytest.mark.parametrize(
    "raw, spoken",
    [
        ("¥99.5元", "九十九点五元"),  # the unit is not said twice
        ("100元/斤", "一百元每斤"),
        ("密码123456", "密码幺二三四五六"),  # codes digit by digit
        ("房间302", "房间三零二"),
        ("95后", "九五后"),  # a generation, not 九十五后
        ("3天后", "三天后"),
        ("他/她", "他/她"),
    ],
)
def test_codes_generations_and_prices(raw, spoken):
    assert normalize(raw) == spoken
