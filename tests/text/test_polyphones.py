"""Polyphone accuracy on the CPP dev split (``../shared/data/cpp-dev``) must reach 98 %, and so
must the cross-validated estimate for unseen text (:mod:`ttvs.text.evaluate`)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ttvs.text import per_char_pinyin
from ttvs.text.chars import strip_invisible
from ttvs.text.g2p import own_phrases

MARK = "\u2581"


@pytest.mark.slow
def test_cpp_dev_accuracy(shared: Path) -> None:
    folder = shared / "data" / "cpp-dev"
    sents = (folder / "dev.sent").read_text(encoding="utf-8").splitlines()
    gold = [g.strip().replace("u:", "v") for g in (folder / "dev.lb").read_text().splitlines()]
    assert len(sents) == len(gold) == 9893
    ok = 0
    sents = [strip_invisible(s) for s in sents]  # per_char_pinyin gives invisible ones no token
    for b in range(0, len(sents), 1000):  # a line end is a context boundary: batch the model
        block = sents[b : b + 1000]
        tokens = per_char_pinyin("\n".join(s.replace(MARK, "") for s in block))
        start = 0
        for s, g in zip(block, gold[b : b + 1000], strict=False):
            i = len("".join(s[: s.index(MARK)].split()))
            ok += tokens[start + i] == g
            start += len("".join(s.replace(MARK, "").split()))
    accuracy = ok / len(gold)
    assert accuracy >= 0.98, f"{100 * accuracy:.2f} %"


def test_own_phrase_table_is_words_not_sentences() -> None:
    table = own_phrases()
    assert len(table) > 100
    assert max(len(w) for w in table) <= 5  # words and short names, no memorized sentences
    assert table["自传"] == ("zi4", "zhuan4")


def test_own_phrase_readings_are_dictionary_readings() -> None:
    """Every reading the table gives a polyphonic character is one of its CC-CEDICT readings
    (so no neutralized tone slips in), except 参差 cēncī, which CC-CEDICT's per-character list
    lacks."""
    from ttvs.text.bilstm import model

    m = model()
    odd = [
        (w, ch, r)
        for w, rs in own_phrases().items()
        for ch, r in zip(w, rs, strict=True)
        if m.readings(ch) and r not in m.readings(ch) and w != "参差"
    ]
    assert odd == []


@pytest.fixture(scope="module")
def cpp_evidence(shared: Path):
    from ttvs.text import evaluate

    texts, idx, gold = evaluate.load_cpp(shared / "data" / "cpp-dev")
    return evaluate.accuracy(texts, idx, gold), evaluate.gather(texts, idx, gold)


@pytest.mark.slow
def test_replayed_choice_is_the_real_one(cpp_evidence) -> None:
    """The cross-validation replays g2p's choice from gathered evidence: with every entry and
    rule it must give exactly the accuracy of the real front end (else the estimates lie)."""
    from ttvs.text import evaluate

    measured, ev = cpp_evidence
    replayed = sum(evaluate.decide(e) == e.gold for e in ev) / len(ev)
    assert replayed == measured
    assert measured >= 0.985, f"{100 * measured:.2f} %"


@pytest.mark.slow
def test_cross_validated_estimate_reaches_the_bar(cpp_evidence) -> None:
    """Own phrases and rules count on a fold only if they help on the other folds: measured
    2026-12-15 with CC-CEDICT word readings, 10-fold 98.12 %, 5-fold 98.08 %, leave-one-out
    98.12 % (dev 98.64 %; before CC-CEDICT: 98.06, 98.02, 98.06 %)."""
    from ttvs.text import evaluate

    _, ev = cpp_evidence
    g = evaluate.gains(ev)
    assert all(sum(v.values()) >= 0 for v in g[0].values())  # no own phrase does net harm
    assert all(sum(v.values()) >= 0 for v in g[1].values())  # nor a rule
    assert evaluate.kfold(ev, 10, g=g) >= 0.981
    assert evaluate.kfold(ev, 5, g=g) >= 0.980
    assert evaluate.leave_one_out(ev, g) >= 0.981


def _evidence(gold: str, own=(), rules=(), probs=None):
    from ttvs.text.evaluate import Evidence

    probs = probs or {"chuan2": 0.99, "zhuan4": 0.01}  # the model is sure of the wrong one
    return Evidence(gold, tuple(own), tuple(rules), None, None, probs)


@pytest.mark.parametrize("k", [None, 2, 5, 10])
def test_cross_validation_cannot_leak(k) -> None:
    """An own phrase or rule that fixes one sentence only earns nothing on it (it was written
    from that sentence); one that fixes two sentences counts on both. ``k`` None: leave-one-out."""
    from ttvs.text import evaluate

    def estimate(ev):
        if k is None:
            return evaluate.leave_one_out(ev)
        return evaluate.kfold(ev, k)

    easy = [_evidence("hang2", probs={"hang2": 0.9, "xing2": 0.1}) for _ in range(98)]
    phrase = _evidence("zhuan4", own=[("自传", 1)])  # 自传 zi4 zhuan4 is an own phrase
    rule = _evidence("zhuan4", rules=[(0, "zhuan4")])
    for special in ([phrase], [rule], [phrase, rule]):
        ev = easy + special
        assert all(evaluate.decide(e) == e.gold for e in ev)  # on the dev set itself: all right
        assert estimate(ev) == 98 / len(ev), special  # unseen: each single fix is wrong
    for special in ([phrase, phrase], [rule, rule]):
        assert estimate(easy + special) == 1.0  # each of the two earns its place on the other


def test_cedict_fills_the_gaps_of_pypinyins_phrases() -> None:
    """A polyphone whose jieba word pypinyin's phrase dictionary lacks takes the word's
    CC-CEDICT reading (泊头市 Bótóu, 翘曲 qiàoqū) instead of the model's guess (pō, qǔ), and
    pypinyin's own tables are left as they were (pypinyin-dict's load() is never called)."""
    from pypinyin.phrases_dict import phrases_dict

    from ttvs.text import g2p

    assert "泊头市" not in phrases_dict and "翘曲" not in phrases_dict
    assert per_char_pinyin("他是泊头市人。")[2] == "bo2"
    assert per_char_pinyin("这块木板受潮后翘曲了。")[8] == "qu1"
    assert g2p._cedict_reading("泊头市") == ("bo2", "tou2", "shi4")
    assert "泊头市" not in phrases_dict  # not loaded into pypinyin
