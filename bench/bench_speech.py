"""Real-time factor (processing seconds / audio seconds) of every speech engine.

Runs each engine on a fixed 200-character paragraph. ``fastspeech2`` is measured cold (a new
engine with an empty model cache, so the one-time Flex patch, the interpreter set-up and the
first XNNPACK invoke are included) and warm (the same engine again). Goals on the 2-core
reference machine: fastspeech2 warm <= 0.3, espeak <= 0.05.

``--calibrate`` also prints the fastspeech2 voice's mean initial durations by manner and final
durations by tone: the figures behind ``src/ttvs/data/speech/durations.toml``.

    .venv/bin/python bench/bench_speech.py [--calibrate]
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from ttvs import resources, speech, text
from ttvs.speech.fastspeech2 import FastSpeech2Engine
from ttvs.types import Break, SpeechOptions

PARAGRAPH = (
    "春天来了，公园里的花都开了。早上七点，很多老人在湖边打太极拳，孩子们在草地上放风筝。"
    "我和妹妹一起去图书馆借书，她想看关于恐龙的故事，我想找一本讲中国历史的小说。"
    "中午我们在学校旁边的小饭馆吃了牛肉面，味道不错，价格也不贵。"
    "下午下了一场小雨，空气变得特别清新。晚上回到家，妈妈已经做好了饭，"
    "爸爸正在看新闻。我们一边吃饭一边聊天，说说今天遇到的有趣的事情。"
    "睡觉以前，我把明天上学要带的书和练习本都准备好了。"
)

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "crystal-ttvs"


def rtf(fn, runs: int = 1) -> tuple[float, float]:
    """(median processing s, audio s) of ``fn()`` -> Speech."""
    times, dur = [], 0.0
    for _ in range(runs):
        t0 = time.perf_counter()
        sp = fn()
        times.append(time.perf_counter() - t0)
        dur = sp.timeline.duration_s
    return statistics.median(times), dur


def calibrate(n_sentences: int = 150) -> None:
    """Mean fastspeech2 durations over Wikipedia sentences (../shared/data/cpp-dev/dev.sent)."""
    src = SHARED.parent / "cpp-dev" / "dev.sent"
    lines = src.read_text(encoding="utf-8").splitlines()[:n_sentences]
    manner = resources.load_toml("speech/durations.toml")["initial_manner"]
    by_manner, by_tone, before = defaultdict(list), defaultdict(list), defaultdict(list)
    pauses = defaultdict(list)
    for line in lines:
        try:
            sy = text.analyze(line.replace("\u2581", ""))
        except Exception:  # noqa: BLE001 - a sentence the front end refuses is skipped
            continue
        tl = speech.synthesize(sy, engine="fastspeech2").timeline
        ph = tl.phones
        for k, p in enumerate(ph):
            if p.syllable is None:
                continue
            s = tl.syllables[p.syllable]
            d = p.end_s - p.start_s
            if p.kind == "initial":
                by_manner[manner[s.initial]].append(d)
                continue
            last = p.syllable == len(tl.syllables) - 1
            brk = Break.SENTENCE if last else s.break_after
            (by_tone[s.tone] if brk == Break.NONE else before[(brk, s.tone)]).append(d)
            if brk == Break.PHRASE and k + 1 < len(ph) and ph[k + 1].kind == "pause":
                pauses["phrase"].append(ph[k + 1].end_s - ph[k + 1].start_s)
        pauses["leading"].append(ph[0].end_s - ph[0].start_s)
        pauses["trailing"].append(ph[-1].end_s - ph[-1].start_s)
    print(f"fastspeech2 durations over {len(lines)} sentences of {src.name} (mean s, count):")
    for k, v in sorted(by_manner.items()):
        print(f"  initial {k:20s} {statistics.mean(v):.3f}  {len(v)}")
    for k, v in sorted(by_tone.items()):
        print(f"  final tone {k} inside a word {statistics.mean(v):.3f}  {len(v)}")
    for brk in (Break.WORD, Break.PHRASE, Break.SENTENCE):
        ratios = [
            statistics.mean(v) / statistics.mean(by_tone[t])
            for (b, t), v in before.items()
            if b == brk and len(v) >= 3 and by_tone[t]
        ]
        if ratios:
            print(
                f"  final lengthening before {brk.name.lower():8s} x{statistics.mean(ratios):.2f}"
            )
    for k, v in pauses.items():
        print(f"  pause {k:10s} {statistics.mean(v):.3f}  {len(v)}")


def main() -> None:
    n_chars = sum(1 for c in PARAGRAPH if "\u4e00" <= c <= "\u9fff")
    t0 = time.perf_counter()
    sylls = text.analyze(PARAGRAPH)
    t_text = time.perf_counter() - t0
    print(f"paragraph: {len(PARAGRAPH)} characters ({n_chars} hanzi), {len(sylls)} syllables; "
          f"text front end {t_text:.2f} s (not counted below)")  # fmt: skip
    rows = []
    with tempfile.TemporaryDirectory() as cache:
        t0 = time.perf_counter()
        eng = FastSpeech2Engine(cache_dir=Path(cache))  # empty cache: the patch runs
        t_load = time.perf_counter() - t0
        t_first, dur = rtf(lambda: eng.synthesize(sylls))
        rows.append(("fastspeech2 cold (patch + load + first call)", t_load + t_first, dur))
        t0 = time.perf_counter()
        FastSpeech2Engine(cache_dir=Path(cache))  # cached patch
        t_cached = time.perf_counter() - t0
    print(f"fastspeech2 load: {t_load:.2f} s with the patch, {t_cached:.2f} s from the cache")
    rows.append(("fastspeech2 warm", *rtf(lambda: eng.synthesize(sylls), runs=3)))
    rows.append(("espeak", *rtf(lambda: speech.synthesize(sylls, engine="espeak"), runs=3)))
    rows.append(("silent", *rtf(lambda: speech.synthesize(sylls, engine="silent"), runs=3)))
    if SHARED.is_dir():
        opts = SpeechOptions(
            audio_path=str(SHARED / "demoPutonghua.wav"),
            alignment_path=str(SHARED / "demoPutonghua.txt"),
        )
        run = lambda: speech.synthesize((), engine="aligned", options=opts)  # noqa: E731
        rows.append(("aligned (Crystal demo)", *rtf(run, runs=3)))
    print(f"{'engine':46s} {'proc s':>8s} {'audio s':>8s} {'RTF':>8s}")
    for name, proc, audio in rows:
        print(f"{name:46s} {proc:8.3f} {audio:8.2f} {proc / audio:8.4f}")
    if "--calibrate" in sys.argv:
        calibrate()


if __name__ == "__main__":
    main()
