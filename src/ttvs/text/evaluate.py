"""Polyphone accuracy on the CPP dev split, and cross-validated estimates for unseen text.

The own phrase table and the context rules (``data/text``) were partly written by error analysis
on the CPP dev split, so the dev accuracy overstates what unseen text gets. Here each dev
sentence's evidence is gathered once (the own phrases and rules covering the marked character,
the phrase-dictionary hint, the per-character default, the BiLSTM probabilities), so that the
choice of :mod:`ttvs.text.g2p` can be replayed with any subset of entries and rules:

- *k-fold*: the sentences are split into k folds; for each fold, an own phrase or rule is used
  only if it improves the sentences of the *other* folds (it earns its place on data it was not
  derived from), and the BiLSTM threshold :data:`~ttvs.text.g2p.MODEL_OVERRULES` is fitted on
  the other folds; the figure is the accuracy on the held-out folds;
- *leave-one-out*: the same with one sentence held out at a time.

Used by ``bench/bench_g2p.py`` and ``tests/text/test_polyphones.py``; needs the CPP dev files
(``dev.sent``, one sentence a line with the polyphone between ``▁`` marks; ``dev.lb``, its
reading).
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ttvs.text import bilstm, g2p
from ttvs.text.chars import strip_invisible
from ttvs.text.frontend import _pieces

MARK = "\u2581"
#: thresholds tried when :data:`~ttvs.text.g2p.MODEL_OVERRULES` is fitted on training folds
THRESHOLDS = (0.9, 0.95, 0.98, 0.99, 0.995, 0.999, 0.9999)


@dataclass(frozen=True)
class Evidence:
    """What :mod:`ttvs.text.g2p` knows about one marked character (see the module docstring)."""

    gold: str
    own: tuple[tuple[str, int], ...]  # own phrases that may read it: (word, offset)
    rules: tuple[tuple[int, str], ...]  # context rules matching it: (index, reading)
    hint: str | None  # the phrase-dictionary reading
    default: str | None  # the per-character default of polyphone_rules.txt
    probs: dict[str, float]  # the BiLSTM's probability of each reading
    firm: tuple[str, ...] = ()  # g2p.firm_readings: the only readings the BiLSTM may pick
    agreed: bool = False  # the hint's word is read alike by both dictionaries (g2p.choose)
    erhua: bool = False  # the rhotic suffix 儿 (g2p step 4): er5 whatever the rest says


def load_cpp(folder: Path) -> tuple[list[str], list[int], list[str]]:
    """Sentences without marks, the marked character's index among visible non-space characters
    (as :func:`ttvs.text.per_char_pinyin` counts its tokens), and the gold readings."""
    sents = [strip_invisible(s) for s in (folder / "dev.sent").read_text("utf-8").splitlines()]
    gold = (folder / "dev.lb").read_text(encoding="utf-8").splitlines()
    texts, idx = [], []
    for s in sents:
        i = s.index(MARK)
        texts.append(s.replace(MARK, ""))
        idx.append(len("".join(s[:i].split())))
    # CPP spells the rhotic suffix as CC-CEDICT does (r5): the reading the front end writes er5
    gold = [g.strip().replace("u:", "v") for g in gold]
    return texts, idx, ["er5" if g == "r5" else g for g in gold]


def accuracy(
    texts: Sequence[str], idx: Sequence[int], gold: Sequence[str], show_errors: bool = False
) -> float:
    """Share of marked characters that :func:`ttvs.text.per_char_pinyin` reads as the gold."""
    from ttvs.text import per_char_pinyin

    # one call per block of sentences, one a line: a line end is a context boundary, so this
    # is the same as one call per sentence, but the BiLSTM runs in batches
    tokens: list[str] = []
    for b in range(0, len(texts), 1000):  # blocks under MAX_TEXT_CHARS
        tokens += per_char_pinyin("\n".join(texts[b : b + 1000]))
    ok = start = 0
    for t, i, g in zip(texts, idx, gold, strict=True):
        got = tokens[start + i]
        start += len("".join(t.split()))
        ok += got == g
        if show_errors and got != g:
            print(f"  {g:8s} got {got:8s} {t}")
    return ok / len(gold)


def _target(text: str, k: int) -> tuple[str, int]:
    """The piece (model context) holding the ``k``-th non-space character, and its position."""
    pos = [p for p, ch in enumerate(text) if not ch.isspace()][k]
    start = 0
    for piece in _pieces(text):
        if pos < start + len(piece):
            return piece, pos - start
        start += len(piece)
    raise ValueError(f"character {k} not found")  # pragma: no cover - load_cpp guarantees it


def gather(texts: Sequence[str], idx: Sequence[int], gold: Sequence[str]) -> list[Evidence]:
    """The :class:`Evidence` of every marked character (about 40 s for the 9,893 of CPP dev)."""
    m = bilstm.model()
    jb = g2p._jieba()
    defaults = g2p.polyphone_rules()[1]
    out: list[dict] = []
    jobs: list[tuple[int, str, int]] = []
    for n, (t, k, g) in enumerate(zip(texts, idx, gold, strict=True)):
        piece, i = _target(t, k)
        text = g2p.to_simplified(piece)
        ch = text[i]
        words = list(jb.cut(text))
        span: list[tuple[int, int, bool]] = []
        for w in words:
            s0 = len(span)
            span += [(s0, s0 + len(w), len(w) > 1 and bool(jb.dt.FREQ.get(w)))] * len(w)
        ws, we, _ = span[i]
        own = tuple(
            (w, o)
            for w, o in g2p._covering(text, i, g2p.own_phrases(), g2p._own_max_len())
            if not g2p._cuts_word(span, i - o, i - o + len(w))
            and not g2p._inside_phrase(text, span, i - o, i - o + len(w))
        )
        ruled = tuple(g2p.rule_matches(text, i, span))
        e = {"gold": g, "own": own, "rules": ruled, "hint": None, "default": None, "probs": {}}
        e["erhua"] = i - ws in g2p.erhua_positions(text[ws:we])
        if ch in m.candidates and ch not in g2p._CITATION:
            e["hint"] = g2p._phrase_hint(text, i, text[ws:we], i - ws, span)
            e["firm"] = g2p.firm_readings(text[ws:we], i - ws) if e["hint"] is not None else ()
            e["agreed"] = e["hint"] is not None and g2p.dictionaries_agree(text[ws:we])
            e["default"] = defaults.get(ch)
            c0, c1 = g2p._window(i // g2p._WINDOW, len(text))
            jobs.append((n, text[c0:c1], i - c0))
        else:  # not polyphonic for the model: no choice to replay (none in CPP dev)
            e["probs"] = {g2p.char_reading(ch) or "": 1.0}
        out.append(e)
    jobs.sort(key=lambda j: len(j[1]))
    for b in range(0, len(jobs), 64):
        batch = jobs[b : b + 64]
        pred = m.predict([j[1] for j in batch], [[j[2]] for j in batch])
        for (n, _, _), ps in zip(batch, pred, strict=True):
            out[n]["probs"] = ps[0]
    return [Evidence(**e) for e in out]


def decide(
    e: Evidence,
    own: Iterable[str] | None = None,
    rules: Iterable[int] | None = None,
    threshold: float = g2p.MODEL_OVERRULES,
) -> str:
    """The reading :mod:`ttvs.text.g2p` gives with only the ``own`` phrases and ``rules``
    (None: all of them) and the BiLSTM threshold ``threshold``."""
    if e.erhua:
        return "er5"
    table = g2p.own_phrases()
    hits = [(w, o) for w, o in e.own if own is None or w in own]
    if hits:
        w, o = max(hits, key=lambda h: len(h[0]))  # longest entry wins; ties: leftmost
        return table[w][o]
    for ri, r in e.rules:
        if rules is None or ri in rules:
            return r
    if e.hint is None and e.default is not None:
        return e.default
    best = g2p.choose(e.probs, e.hint, e.firm, e.agreed, threshold)
    return g2p._digit_reading(best) or best


def gains(ev: Sequence[Evidence]) -> tuple[dict[str, dict[int, int]], dict[int, dict[int, int]]]:
    """For each own phrase and rule that fires on a sentence: sentence -> +1 if removing it
    makes that sentence wrong, -1 if it makes it right, 0 else."""
    full = [decide(e) == e.gold for e in ev]
    all_own, all_rules = set(g2p.own_phrases()), set(range(len(g2p.polyphone_rules()[0])))
    by_own: dict[str, dict[int, int]] = {}
    by_rule: dict[int, dict[int, int]] = {}
    for n, e in enumerate(ev):
        for w in {w for w, _ in e.own}:
            without = decide(e, own=all_own - {w}) == e.gold
            by_own.setdefault(w, {})[n] = int(full[n]) - int(without)
        for ri in {ri for ri, _ in e.rules}:
            without = decide(e, rules=all_rules - {ri}) == e.gold
            by_rule.setdefault(ri, {})[n] = int(full[n]) - int(without)
    return by_own, by_rule


def kfold(
    ev: Sequence[Evidence], k: int, seed: int = 0, fit_threshold: bool = True, g=None
) -> float:
    """Held-out accuracy with entries, rules and threshold chosen on the other folds
    (``g``: :func:`gains` of ``ev``, if already computed)."""
    by_own, by_rule = g or gains(ev)
    order = list(range(len(ev)))
    random.Random(seed).shuffle(order)
    fold = {n: j % k for j, n in enumerate(order)}
    ok = 0
    for f in range(k):
        train = [n for n in range(len(ev)) if fold[n] != f]

        def helps(g: dict[int, int], f: int = f) -> bool:
            return sum(v for n, v in g.items() if fold[n] != f) > 0

        own = {w for w, g in by_own.items() if helps(g)}
        rules = {r for r, g in by_rule.items() if helps(g)}
        threshold = g2p.MODEL_OVERRULES
        if fit_threshold:
            threshold = max(
                THRESHOLDS,
                key=lambda t: (
                    sum(decide(ev[n], own, rules, t) == ev[n].gold for n in train),
                    -abs(t - g2p.MODEL_OVERRULES),  # ties: the shipped value
                ),
            )
        ok += sum(decide(ev[n], own, rules, threshold) == ev[n].gold for n in order if fold[n] == f)
    return ok / len(ev)


def leave_one_out(ev: Sequence[Evidence], g=None) -> float:
    """Accuracy when each sentence is read with only the entries and rules that improve the
    other sentences (the threshold as shipped; ``g`` as for :func:`kfold`)."""
    by_own, by_rule = g or gains(ev)
    ok = 0
    for n, e in enumerate(ev):
        own = {w for w, _ in e.own if sum(v for m, v in by_own[w].items() if m != n) > 0}
        rules = {r for r, _ in e.rules if sum(v for m, v in by_rule[r].items() if m != n) > 0}
        ok += decide(e, own, rules) == e.gold
    return ok / len(ev)


@dataclass(frozen=True)
class EverydayItem:
    """One hand-checked position of the everyday test set (``tests/text/everyday``)."""

    sid: str  # the sentence's id in the HSK data (hsk<level>-<number>)
    index: int  # the character's index among the sentence's hanzi
    char: str
    gold: tuple[str, ...]  # the right readings (one of them is enough)
    split: str  # "dev" (used in error analysis) or "held" (kept out of it)
    stratum: str  # "disagree" (ttvs and pypinyin differed) or "sample" (random, they agreed)
    sentence: str


def load_everyday(path: Path) -> list[EverydayItem]:
    """The rows of an everyday test-set file (tab-separated, ``#`` comments)."""
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        sid, index, char, gold, split, stratum, sentence = line.split("\t")
        out.append(EverydayItem(sid, int(index), char, tuple(gold.split("|")), split, stratum,
                                sentence))  # fmt: skip
    return out


def everyday_readings(items: Sequence[EverydayItem]) -> list[str]:
    """ttvs's reading (:func:`ttvs.text.per_char_pinyin`) of each item's character."""
    from ttvs.text import per_char_pinyin

    out = []
    for it in items:
        pos = [k for k, c in enumerate(it.sentence) if "\u4e00" <= c <= "\u9fff"][it.index]
        if it.sentence[pos] != it.char:
            raise ValueError(f"{it.sid}: character {it.index} is not {it.char}")
        out.append(per_char_pinyin(it.sentence)[len("".join(it.sentence[:pos].split()))])
    return out
