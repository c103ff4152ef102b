"""Everyday Mandarin: polyphones of HSK 3.0 learners' sentences (``everyday/README.md``).

Floors measured when the set was made (main before: 86.9 % of the 426 positions, 88.4 % of the
95 held out; after the everyday defaults, rules and the BiLSTM's limits: 99.5 % and 98.9 %).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ttvs.text import evaluate

SET = Path(__file__).resolve().parent / "everyday" / "hsk_polyphones.tsv"


@pytest.fixture(scope="module")
def scored() -> list[tuple[evaluate.EverydayItem, str]]:
    items = evaluate.load_everyday(SET)
    return list(zip(items, evaluate.everyday_readings(items), strict=True))


def _check(scored, floor: float, **where: str) -> None:
    rows = [(it, got) for it, got in scored if all(getattr(it, k) == v for k, v in where.items())]
    wrong = [f"{it.sid} {it.char} gold {'|'.join(it.gold)} got {got}: {it.sentence}"
             for it, got in rows if got not in it.gold]  # fmt: skip
    accuracy = 1 - len(wrong) / len(rows)
    assert accuracy >= floor, f"{100 * accuracy:.1f} % of {len(rows)}:\n" + "\n".join(wrong)


def test_everyday_set_is_what_the_readme_says(scored) -> None:
    assert len(scored) == 426
    assert sum(it.stratum == "disagree" for it, _ in scored) == 126
    assert sum(it.split == "held" for it, _ in scored) == 95
    assert all(it.sid.startswith("hsk") and it.gold for it, _ in scored)


def test_everyday_accuracy(scored) -> None:
    _check(scored, 0.99)


def test_everyday_held_out_accuracy(scored) -> None:
    _check(scored, 0.975, split="held")


def test_everyday_random_sample_accuracy(scored) -> None:
    """The random stratum (where ttvs and pypinyin agreed before): nothing broke there."""
    _check(scored, 0.99, stratum="sample")


def test_everyday_readings_in_context() -> None:
    """The classes of everyday errors, each in a sentence of its own (not from the set)."""
    from ttvs.text import per_char_pinyin

    def at(text: str, ch: str, n: int = 0) -> str:
        chars = [c for c in text if not c.isspace()]
        return per_char_pinyin(text)[[i for i, c in enumerate(chars) if c == ch][n]]

    assert at("你为什么没去？", "没") == "mei2"  # default méi; 淹没 mò stays
    assert at("洪水淹没了村庄。", "没") == "mo4"
    assert at("我们都喜欢。", "都") == "dou1" and at("首都很大。", "都") == "du1"
    assert at("妈妈为我买了书。", "为") == "wei4"  # free 为 + pronoun
    assert at("他成为了老师。", "为") == "wei2"  # 成为 is a word
    assert at("这道题太难了。", "难") == "nan2"
    assert at("今天很暖和。", "和") == "huo5"  # a neutral hint the model cannot output
    assert at("我的家长来了。", "长") == "zhang3"  # a firm word: the model may not overrule it
    assert at("桌上有一个杯子。", "子") == "zi5"  # a neutral-tone hint
    assert at("他慢慢地走。", "地") == "de5"
