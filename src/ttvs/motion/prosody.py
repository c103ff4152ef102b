"""Syllable prominence from what ttvs knows: timing, tones, position and (when present) the audio.

Features per syllable (each z-scored over the utterance, robustly: median and standard deviation):

- duration of the syllable (initial + final): Mandarin marks stress and focus by lengthening;
- RMS energy (dB) of the final, from the audio;
- F0 peak (semitones) of the final, from the audio: a normalized autocorrelation pitch tracker
  (40 ms windows, 10 ms hop, 70-400 Hz, voiced when the normalized peak exceeds 0.45).

Prominence = weighted sum of the z-scores + a lexical-tone term (tone 5 is unstressed) + word- and
phrase-final terms (``[prominence]`` in ``data/motion.toml``). Accents are the local winners above
a threshold, at least ``min_accent_gap_s`` apart (strongest first).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ttvs import timebase
from ttvs.types import Break, Timeline

_F0_RANGE_HZ = (70.0, 400.0)
_WIN_S, _HOP_S = 0.04, 0.01
_VOICED = 0.45


@dataclass(frozen=True, eq=False)
class Prosody:
    """Per-syllable prosodic features of a timeline.

    Attributes
    ----------
    start_s, end_s, nucleus_s : ndarray, float64, shape (n,)
        Syllable span and the start of its final (the vowel nucleus).
    prominence : ndarray, float64, shape (n,)
        Combined prominence (z units).
    accents : ndarray, intp, shape (m,)
        Indices of the accented syllables, in time order.
    """

    start_s: np.ndarray
    end_s: np.ndarray
    nucleus_s: np.ndarray
    prominence: np.ndarray
    accents: np.ndarray


def _z(x: np.ndarray) -> np.ndarray:
    """Robust z-score; NaNs (missing features) become 0."""
    x = np.asarray(x, dtype=np.float64)
    ok = np.isfinite(x)
    if ok.sum() < 2:
        return np.zeros_like(x)
    sd = float(np.std(x[ok]))
    out = (x - float(np.median(x[ok]))) / (sd if sd > 1e-9 else 1.0)
    return np.where(ok, out, 0.0)


def _energy_db(seg: np.ndarray) -> float:
    if seg.size == 0:
        return np.nan
    return 10.0 * np.log10(float(np.mean(seg.astype(np.float64) ** 2)) + 1e-10)


def _f0_peak_st(seg: np.ndarray, sr: int) -> float:
    """Highest voiced F0 of a segment in semitones re 100 Hz; NaN when nothing is voiced."""
    win = int(round(_WIN_S * sr))
    hop = max(1, int(round(_HOP_S * sr)))
    if seg.size < win or win < 8:
        return np.nan
    n_frames = 1 + (seg.size - win) // hop
    idx = np.arange(win)[None, :] + hop * np.arange(n_frames)[:, None]
    frames = seg[idx].astype(np.float64)
    frames -= frames.mean(axis=1, keepdims=True)
    nfft = 1 << int(np.ceil(np.log2(2 * win)))
    spec = np.fft.rfft(frames * np.hanning(win), nfft, axis=1)
    ac = np.fft.irfft(np.abs(spec) ** 2, nfft, axis=1)[:, :win]
    lo = int(sr / _F0_RANGE_HZ[1])
    hi = min(win - 1, int(sr / _F0_RANGE_HZ[0]))
    if hi <= lo:
        return np.nan
    norm = ac[:, lo:hi] / np.maximum(ac[:, :1], 1e-12)
    lag = np.argmax(norm, axis=1)
    peak = norm[np.arange(n_frames), lag]
    voiced = peak > _VOICED
    if not voiced.any():
        return np.nan
    f0 = sr / (lo + lag[voiced])
    return float(12.0 * np.log2(np.max(f0) / 100.0))


def analyze(
    timeline: Timeline,
    cfg: dict,
    *,
    audio: np.ndarray | None = None,
    sample_rate: int | None = None,
) -> Prosody:
    """Prominence and accents of every syllable of ``timeline`` (``cfg``: ``[prominence]``)."""
    sylls = timeline.syllables
    n = len(sylls)
    spans = timeline.syllable_spans() if n else np.zeros((0, 2))
    start, end = spans[:, 0].copy(), spans[:, 1].copy()
    nucleus = start.copy()
    for p in timeline.phones:
        if p.kind == "final" and p.syllable is not None:
            nucleus[p.syllable] = p.start_s
    have = np.isfinite(start)
    start, end, nucleus = (np.where(have, a, 0.0) for a in (start, end, nucleus))
    dur = np.where(have, end - start, np.nan)
    energy = np.full(n, np.nan)
    pitch = np.full(n, np.nan)
    if audio is not None and sample_rate and n:
        x = np.asarray(audio, dtype=np.float32).reshape(-1)
        for i in np.flatnonzero(have):
            a = timebase.seconds_to_samples(nucleus[i], sample_rate)
            b = timebase.seconds_to_samples(end[i], sample_rate)
            seg = x[max(0, a) : max(0, min(b, x.size))]
            energy[i] = _energy_db(seg)
            pitch[i] = _f0_peak_st(seg, sample_rate)
    tone_w = {int(k): float(v) for k, v in cfg["tone"].items()}
    tone = np.array([tone_w.get(s.tone, 0.0) for s in sylls], dtype=np.float64)
    brk = np.array([int(s.break_after) for s in sylls], dtype=np.intp)
    prev_none = np.concatenate([[False], brk[:-1] == Break.NONE]) if n else np.zeros(0, bool)
    word_final = (brk >= Break.WORD) & prev_none
    phrase_final = brk >= Break.PHRASE
    prom = (
        cfg["duration"] * _z(dur)
        + cfg["energy"] * _z(energy)
        + cfg["pitch"] * _z(pitch)
        + tone
        + cfg["word_final"] * word_final
        + cfg["phrase_final"] * phrase_final
    )
    prom = np.where(have, prom, -np.inf)
    # Greedy: strongest first, nothing within the minimum gap of an accent already chosen.
    gap = float(cfg["min_accent_gap_s"])
    tones = np.array([s.tone for s in sylls], dtype=np.intp)
    cand = np.flatnonzero((prom > cfg["accent_threshold"]) & (tones != 5))
    chosen: list[int] = []
    for i in cand[np.argsort(-prom[cand], kind="stable")]:
        if all(abs(nucleus[i] - nucleus[j]) >= gap for j in chosen):
            chosen.append(int(i))
    accents = np.array(sorted(chosen), dtype=np.intp)
    return Prosody(start, end, nucleus, np.where(have, prom, 0.0), accents)
