"""Helpers shared by the speech tests (imported as a plain module: tests/ has no packages)."""

from __future__ import annotations

import numpy as np

from ttvs.types import Speech

#: A short paragraph with a comma, a sentence end, a zero-initial syllable and sandhi cases.
PARAGRAPH = "你好，欢迎使用语音可视化系统。今天天气很好，我们一起去公园散步吧！"


def span_rms(sp: Speech, phone) -> float:
    """RMS of the audio under one phone."""
    i0 = round(phone.start_s * sp.sample_rate)
    i1 = round(phone.end_s * sp.sample_rate)
    seg = sp.audio[i0:i1].astype(np.float64)
    return float(np.sqrt(np.mean(seg**2))) if len(seg) else 0.0


def assert_timeline_ok(sp: Speech, *, edges: bool = True) -> None:
    """Contiguous from 0, monotonic, every syllable covered, ends at the audio's end.

    ``edges``: also require leading and trailing pauses (an alignment may start at 0).
    """
    tl = sp.timeline
    assert tl.phones[0].start_s == 0.0
    for a, b in zip(tl.phones, tl.phones[1:], strict=False):
        assert a.end_s == b.start_s
        assert a.end_s >= a.start_s
    assert tl.phones[-1].end_s == tl.duration_s
    for i, s in enumerate(tl.syllables):
        kinds = [p.kind for p in tl.phones if p.syllable == i]
        assert kinds == (["initial", "final"] if s.initial else ["final"]), (i, s, kinds)
        fin = next(p for p in tl.phones if p.syllable == i and p.kind == "final")
        assert fin.label == s.final and fin.end_s > fin.start_s
        if s.initial:
            ini = next(p for p in tl.phones if p.syllable == i and p.kind == "initial")
            assert ini.label == s.initial and ini.end_s > ini.start_s
    for p in tl.phones:
        assert (p.syllable is None) == (p.kind == "pause")
        if p.kind == "pause":
            assert p.label == "sil"
    # no two pauses in a row
    kinds = [p.kind for p in tl.phones]
    assert all(not (a == b == "pause") for a, b in zip(kinds, kinds[1:], strict=False))
    if edges:
        assert tl.phones[0].kind == "pause" and tl.phones[-1].kind == "pause"
    if sp.audio is not None:
        assert sp.audio.dtype == np.float32 and sp.audio.ndim == 1
        assert tl.duration_s == len(sp.audio) / sp.sample_rate
        assert float(np.abs(sp.audio).max()) <= 1.0
