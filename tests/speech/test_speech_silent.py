"""The silent engine's rule-based duration model."""

from __future__ import annotations

import pytest
from speech_helpers import PARAGRAPH, assert_timeline_ok

from ttvs import resources, speech
from ttvs.speech.pinyin import syllable
from ttvs.types import Break, SpeechOptions


def durations(sp, kind):
    return [p.end_s - p.start_s for p in sp.timeline.phones if p.kind == kind]


def one(pinyin, brk=Break.WORD, rate=1.0):
    """Phones of ``ba1 <pinyin> ba1`` (the middle syllable inside a phrase)."""
    sy = [syllable("ba1", break_after=Break.WORD), syllable(pinyin, break_after=brk),
          syllable("ba1")]  # fmt: skip
    sp = speech.synthesize(sy, engine="silent", options=SpeechOptions(rate=rate))
    return {p.kind: p.end_s - p.start_s for p in sp.timeline.phones if p.syllable == 1}


def test_paragraph_timeline(sylls):
    sp = speech.synthesize(sylls(PARAGRAPH), engine="silent")
    assert sp.audio is None and sp.sample_rate is None
    assert sp.timeline.engine == "silent"
    assert_timeline_ok(sp)
    n = len(sp.timeline.syllables)
    assert 0.15 * n < sp.timeline.duration_s < 0.5 * n  # 2-7 syllables per second


def test_initials_by_manner():
    stop, asp, fric = one("ba1")["initial"], one("pa1")["initial"], one("sa1")["initial"]
    aff, asp_aff = one("za1")["initial"], one("ca1")["initial"]
    assert stop < aff < asp_aff and stop < fric and stop < asp
    assert one("da1")["initial"] == one("ga1")["initial"] == stop


def test_finals_by_tone_and_position():
    by_tone = {t: one(f"ma{t}")["final"] for t in range(1, 6)}
    assert max(by_tone, key=by_tone.get) == 3
    assert min(by_tone, key=by_tone.get) == 5
    assert (
        one("ma1", Break.PHRASE)["final"]
        > one("ma1", Break.WORD)["final"]
        > one("ma1", Break.NONE)["final"]
    )


def test_pauses_by_break_strength():
    def pause_after_first(brk):
        sy = [syllable("ma1", break_after=brk), syllable("ma1")]
        sp = speech.synthesize(sy, engine="silent")
        return sum(
            p.end_s - p.start_s
            for p in sp.timeline.phones
            if p.kind == "pause" and p.start_s > 0 and p.end_s < sp.timeline.duration_s
        )

    got = [pause_after_first(b) for b in (Break.WORD, Break.PHRASE, Break.SENTENCE,
                                          Break.PARAGRAPH)]  # fmt: skip
    assert got[0] == 0.0
    assert 0 < got[1] < got[2] < got[3]


@pytest.mark.parametrize("rate", [0.5, 2.0, 3.0])
def test_rate_scales_every_duration(sylls, rate):
    sy = sylls(PARAGRAPH)
    base = speech.synthesize(sy, engine="silent")
    fast = speech.synthesize(sy, engine="silent", options=SpeechOptions(rate=rate))
    assert fast.timeline.duration_s == pytest.approx(base.timeline.duration_s / rate, abs=1e-4)
    for a, b in zip(base.timeline.phones, fast.timeline.phones, strict=True):
        assert (a.kind, a.label) == (b.kind, b.label)
        assert b.end_s - b.start_s == pytest.approx((a.end_s - a.start_s) / rate, abs=2e-6)


def test_long_input_is_linear(sylls):
    sy = sylls(PARAGRAPH) * 700  # about 20,000 syllables
    sp = speech.synthesize(sy, engine="silent")
    assert len(sp.timeline.syllables) == len(sy)
    assert sum(p.kind == "final" for p in sp.timeline.phones) == len(sy)


def test_table_has_every_initial_and_tone():
    data = resources.load_toml("speech/durations.toml")
    assert len(data["initial_manner"]) == 21
    assert set(data["initial_manner"].values()) == set(data["initial_s"])
    assert sorted(data["final_s"]) == ["1", "2", "3", "4", "5"]
    assert all(0.02 < v < 0.4 for v in data["initial_s"].values())
