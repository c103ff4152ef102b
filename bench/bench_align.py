"""Automatic alignment of a recording to its text: boundary accuracy and real-time factor.

Recordings with known syllable times:

* the Crystal TTVS speaker's utterance (``../shared/data/crystal-ttvs``, its own syllable file;
  those times agree with the audio to within about 0.1 s), clean and at 20 and 10 dB SNR;
* eSpeak NG and the neural voice at other rates and pitches (their exact timelines), also with
  0.8 s of leading silence and white noise at 10 dB SNR, and resampled to 8 and 48 kHz.

Prints, per case, the median and 90th-percentile absolute syllable-boundary error (starts and
ends) and the alignment real-time factor (alignment seconds / recording seconds, warm), then
the totals, and the mismatch ratios of wrong texts and music. Aims: median <= 40 ms (20 ms the
aim), p90 <= 100 ms, real-time factor <= 0.2 on 2 cores.

    .venv/bin/python bench/bench_align.py
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ttvs import pipeline, speech
from ttvs.errors import InputError
from ttvs.kernel.audio import resample
from ttvs.speech import aligned, autoalign
from ttvs.types import SpeechOptions

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "crystal-ttvs"
TEXTS = [
    "今天天气很好，我们一起去公园散步吧。",
    "请把那本红色的书放在桌子上。",
    "北京是中国的首都，也是一座历史悠久的城市。",
]
VOICES = [
    ("espeak", 1.0, 1.0),
    ("espeak", 0.7, 1.3),
    ("espeak", 1.3, 0.8),
    ("fastspeech2", 0.6, 1.2),
    ("fastspeech2", 1.4, 0.8),
]


def noisy(audio: np.ndarray, snr_db: float, seed: int = 0) -> np.ndarray:
    power = np.mean(audio[np.abs(audio) > 0.01] ** 2)
    noise = np.random.default_rng(seed).normal(0, np.sqrt(power / 10 ** (snr_db / 10)), len(audio))
    return np.clip(audio + noise, -1, 1).astype(np.float32)


#: CPU seconds (all threads of this process) per recording second: what the wall-clock
#: real-time factor is on an otherwise idle machine, when the machine is shared.
cpu_rtfs: list[float] = []


def run(name, audio, rate, sylls, want, errors, rtfs) -> None:
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        res = autoalign.align(audio, rate, sylls)
    except InputError as exc:
        print(f"  {name:34s} refused: {exc}")
        return
    dt = time.perf_counter() - t0
    cpu_rtfs.append((time.process_time() - c0) / (len(audio) / rate))
    e = np.abs(np.asarray(res.timeline.syllable_spans()) - want).ravel()
    errors.append(e)
    rtfs.append(dt / (len(audio) / rate))
    med, p90 = 1000 * np.median(e), 1000 * np.percentile(e, 90)
    print(f"  {name:34s} median {med:4.0f} ms   p90 {p90:4.0f} ms   ratio {res.ratio:.2f}   "
          f"rtf {rtfs[-1]:.3f}")  # fmt: skip


def main() -> None:
    errors: list[np.ndarray] = []
    rtfs: list[float] = []
    # warm-up: models loaded, numba compiled
    warm = speech.synthesize(pipeline.syllables("你好"), engine="fastspeech2")
    autoalign.align(warm.audio, warm.sample_rate, pipeline.syllables("你好"))
    human: list[np.ndarray] = []
    if SHARED.is_dir():
        audio, rate = aligned.read_audio(SHARED / "demoPutonghua.wav")
        ref = aligned.read_alignment(SHARED / "demoPutonghua.txt")
        sylls = pipeline.syllables(pinyin=" ".join(a.pinyin for a in ref))
        want = np.array([[a.start_s, a.end_s] for a in ref])
        print("Crystal TTVS speaker (real recording, 16 kHz):")
        for snr in (None, 20.0, 10.0):
            a = audio if snr is None else noisy(audio, snr)
            run("clean" if snr is None else f"{snr:g} dB SNR", a, rate, sylls, want, human, rtfs)
        errors += human
    print("synthetic voices with their exact timing:")
    for text in TEXTS:
        sylls = pipeline.syllables(text)
        for engine, rate, pitch in VOICES:
            sp = speech.synthesize(
                sylls, engine=engine, options=SpeechOptions(rate=rate, pitch=pitch)
            )
            want = np.asarray(sp.timeline.syllable_spans())
            a, r = sp.audio, sp.sample_rate
            tag = f"{engine} x{rate:g} pitch {pitch:g} ({len(sylls)} syl)"
            run(tag, a, r, sylls, want, errors, rtfs)
            if rate != 1.0:
                continue
            pad = np.zeros(int(0.8 * r), np.float32)
            run(tag + " +sil 10dB", noisy(np.r_[pad, a], 10.0), r, sylls, want + 0.8, errors, rtfs)
            run(tag + " 8 kHz", resample(a, r, 8000), 8000, sylls, want, errors, rtfs)
            run(tag + " 48 kHz", resample(a, r, 48000), 48000, sylls, want, errors, rtfs)
    e = np.concatenate(errors)
    print(
        f"all: {len(e)} boundaries, median {1000 * np.median(e):.0f} ms, "
        f"p90 {1000 * np.percentile(e, 90):.0f} ms (aims: <= 40, <= 100)"
    )
    if human:
        h = np.concatenate(human)
        print(
            f"real speaker: median {1000 * np.median(h):.0f} ms, "
            f"p90 {1000 * np.percentile(h, 90):.0f} ms"
        )
    print(f"real-time factor: median {np.median(rtfs):.3f}, max {max(rtfs):.3f} (aim <= 0.2); "
          f"CPU time per recording second: median {np.median(cpu_rtfs):.3f}, "
          f"max {max(cpu_rtfs):.3f}")  # fmt: skip

    print("mismatch ratios (refused above 0.92 in clean audio):")
    keep = autoalign.MISMATCH_RATIO, autoalign.MISMATCH_RATIO_NOISY
    autoalign.MISMATCH_RATIO = autoalign.MISMATCH_RATIO_NOISY = 9.0
    try:
        for k, text in enumerate(TEXTS):
            other = TEXTS[(k + 1) % len(TEXTS)]
            sp = speech.synthesize(pipeline.syllables(text), engine="fastspeech2")
            right = autoalign.align(sp.audio, sp.sample_rate, pipeline.syllables(text)).ratio
            wrong = autoalign.align(sp.audio, sp.sample_rate, pipeline.syllables(other)).ratio
            print(f"  neural voice: right text {right:.2f}, another text {wrong:.2f}")
        r = 16000
        t = np.arange(4 * r) / r
        music = sum(0.2 * np.sin(2 * np.pi * f * t) for f in (220, 277, 330, 440))
        music = (music * (0.5 + 0.5 * np.sign(np.sin(2 * np.pi * 2 * t)))).astype(np.float32)
        print(f"  music: {autoalign.align(music, r, pipeline.syllables(TEXTS[1])).ratio:.2f}")
    finally:
        autoalign.MISMATCH_RATIO, autoalign.MISMATCH_RATIO_NOISY = keep


if __name__ == "__main__":
    main()
