"""Polyphone accuracy on the CPP dev split, and the speed of the text front end.

Usage: ``python bench/bench_g2p.py [--shared ../shared] [--errors]``

Prints the character accuracy of the marked polyphone (``ttvs.text.per_char_pinyin`` on the
whole sentence, the same resolution :func:`ttvs.text.analyze` uses), and the seconds per 1,000
characters of :func:`ttvs.text.analyze` on a 20,000-character text built from the dev sentences
(warm: models loaded first), plus its time for 5,000 characters to show linearity.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

MARK = "\u2581"


def load_cpp(folder: Path) -> tuple[list[str], list[int], list[str]]:
    """Sentences without the marks, the marked character's index among non-space chars, gold."""
    from ttvs.text.chars import strip_invisible

    # per_char_pinyin gives invisible characters (one ZWSP in dev) no token
    sents = [strip_invisible(s) for s in (folder / "dev.sent").read_text("utf-8").splitlines()]
    gold = (folder / "dev.lb").read_text(encoding="utf-8").splitlines()
    texts, idx = [], []
    for s in sents:
        i = s.index(MARK)
        texts.append(s.replace(MARK, ""))
        idx.append(len("".join(s[:i].split())))  # per_char_pinyin drops whitespace
    return texts, idx, [g.strip().replace("u:", "v") for g in gold]


def accuracy(texts, idx, gold, show_errors=False) -> float:
    from ttvs.text import per_char_pinyin

    # one call over all sentences, one a line: a line end is a context boundary, so this is the
    # same as one call per sentence, but the BiLSTM runs in batches
    tokens: list[str] = []
    for b in range(0, len(texts), 1000):  # blocks under MAX_TEXT_CHARS
        tokens += per_char_pinyin("\n".join(texts[b : b + 1000]))
    ok = start = 0
    for t, i, g in zip(texts, idx, gold, strict=False):
        got = tokens[start + i]
        start += len("".join(t.split()))
        ok += got == g
        if show_errors and got != g:
            print(f"  {g:8s} got {got:8s} {t}")
    return ok / len(gold)


def leave_one_out_estimate(texts, idx, gold) -> float:
    """Dev accuracy without the own-phrase entries that cover the target of one dev sentence only.

    Entries were partly chosen by error analysis on this split; one that helps a single sentence
    would not have been written without it, so this approximates the accuracy on unseen text.
    """
    from ttvs.text import g2p

    table = dict(g2p.own_phrases())
    longest = max(map(len, table))
    covers: dict[str, set[int]] = {}
    for n, (t, i) in enumerate(zip(texts, idx, strict=True)):
        t = "".join(t.split())  # idx counts non-space characters
        for size in range(2, longest + 1):
            for s in range(max(0, i - size + 1), i + 1):
                if t[s : s + size] in table:
                    covers.setdefault(t[s : s + size], set()).add(n)
    pruned = {w: r for w, r in table.items() if len(covers.get(w, ())) != 1}
    original = g2p.own_phrases
    g2p.own_phrases = lambda: pruned
    g2p._own_max_len.cache_clear()
    try:
        return accuracy(texts, idx, gold)
    finally:
        g2p.own_phrases = original
        g2p._own_max_len.cache_clear()


def main() -> None:
    here = Path(__file__).resolve().parent
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shared", type=Path, default=here.parent.parent / "shared")
    ap.add_argument("--errors", action="store_true", help="print every wrong polyphone")
    args = ap.parse_args()
    texts, idx, gold = load_cpp(args.shared / "data" / "cpp-dev")

    from ttvs.text import analyze

    t0 = time.perf_counter()
    analyze("预热模型：银行行长。")  # load jieba, pypinyin phrases and the BiLSTM once
    print(f"model load (cold start): {time.perf_counter() - t0:.2f} s")

    t0 = time.perf_counter()
    acc = accuracy(texts, idx, gold, args.errors)
    dt = time.perf_counter() - t0
    print(f"CPP dev polyphone accuracy: {100 * acc:.2f} % ({len(gold)} sentences, {dt:.1f} s)")
    print("  baselines on this split: pypinyin 87.5 %, g2pM 97.4 %")
    loo = leave_one_out_estimate(texts, idx, gold)
    print(
        f"  leave-one-out estimate (own phrase entries that fix a single dev sentence removed): "
        f"{100 * loo:.2f} %"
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
