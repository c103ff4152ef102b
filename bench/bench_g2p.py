"""Polyphone accuracy on the CPP dev split, cross-validated estimates, and the front end's speed.

Usage: ``python bench/bench_g2p.py [--shared ../shared] [--errors]``

Prints the character accuracy of the marked polyphone (``ttvs.text.per_char_pinyin`` on the
whole sentence, the same resolution :func:`ttvs.text.analyze` uses); the estimates for unseen
text of :mod:`ttvs.text.evaluate` (10-fold over 3 shuffles, 5-fold, leave-one-out: own phrases
and rules count on a fold only if they help on the other folds, the BiLSTM threshold fitted on
them); and the seconds per 1,000 characters of :func:`ttvs.text.analyze` on a 20,000-character
text built from the dev sentences (warm: models loaded first), plus its time for 5,000
characters to show linearity.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def main() -> None:
    here = Path(__file__).resolve().parent
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shared", type=Path, default=here.parent.parent / "shared")
    ap.add_argument("--errors", action="store_true", help="print every wrong polyphone")
    args = ap.parse_args()
    from ttvs.text import analyze, evaluate, g2p

    texts, idx, gold = evaluate.load_cpp(args.shared / "data" / "cpp-dev")

    t0 = time.perf_counter()
    analyze("预热模型：银行行长。")  # load jieba, pypinyin phrases and the BiLSTM once
    print(f"model load (cold start): {time.perf_counter() - t0:.2f} s")

    t0 = time.perf_counter()
    acc = evaluate.accuracy(texts, idx, gold, args.errors)
    dt = time.perf_counter() - t0
    print(f"CPP dev polyphone accuracy: {100 * acc:.2f} % ({len(gold)} sentences, {dt:.1f} s)")
    print("  baselines on this split: pypinyin 87.5 %, g2pM 97.4 %")

    t0 = time.perf_counter()
    ev = evaluate.gather(texts, idx, gold)
    replay = sum(evaluate.decide(e) == e.gold for e in ev) / len(ev)
    none = sum(evaluate.decide(e, own=(), rules=()) == e.gold for e in ev) / len(ev)
    by_own, by_rule = evaluate.gains(ev)
    helpful = sum(sum(g.values()) > 0 for g in by_own.values())
    multi = sum(sum(g.values()) > 1 for g in by_own.values())
    print(
        f"  replayed from the gathered evidence: {100 * replay:.2f} % "
        f"({time.perf_counter() - t0:.0f} s)"
    )
    print(
        f"  without own phrases and rules: {100 * none:.2f} %; own phrases that change a dev "
        f"reading for the better: {helpful} of {len(g2p.own_phrases())}, {multi} of them on more "
        f"than one sentence; rules: {sum(sum(g.values()) > 0 for g in by_rule.values())} of "
        f"{len(g2p.polyphone_rules()[0])}"
    )
    ten = [evaluate.kfold(ev, 10, seed, g=(by_own, by_rule)) for seed in range(3)]
    five = evaluate.kfold(ev, 5, g=(by_own, by_rule))
    loo = evaluate.leave_one_out(ev, (by_own, by_rule))
    print(
        f"  estimate for unseen text (entries and rules earn their place on other folds): "
        f"10-fold {100 * sum(ten) / 3:.2f} % "
        f"(shuffles {', '.join(f'{100 * x:.2f}' for x in ten)}), "
        f"5-fold {100 * five:.2f} %, leave-one-out {100 * loo:.2f} %"
    )

    corpus = "".join(texts)
    for n in (5_000, 20_000):
        text = corpus[:n]
        t0 = time.perf_counter()
        syl = analyze(text)
        dt = time.perf_counter() - t0
        print(f"analyze {n} chars -> {len(syl)} syllables: {dt:.2f} s, "
              f"{1000 * dt / n:.3f} s per 1,000 chars")  # fmt: skip


if __name__ == "__main__":
    main()
