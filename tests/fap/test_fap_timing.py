"""ttvs.fap.timing, the improved mode: visual lead, earlier rounding, frame-proof holds."""

from __future__ import annotations

import numpy as np
import pytest

from ttvs import timebase
from ttvs.errors import UsageError
from ttvs.fap import coarticulate, cover_frames, interpolate, timing_rules, visual_timing
from ttvs.types import Keyframe, Phone, Syllable, Timeline

RULES = timing_rules()


def _syl(p):
    ini = p[0] if p[0] in "bmfdl" else ""
    return Syllable(p, p, ini, p[len(ini) : -1], 1)


def timeline(spec, lead_pause=0.2):
    """``spec``: (pinyin, initial_s, final_s) per syllable, after a leading pause; then a pause."""
    phones, sylls, t = [Phone("pause", "sil", 0.0, lead_pause)], [], lead_pause
    for i, (py, di, df) in enumerate(spec):
        sylls.append(_syl(py))
        if di:
            phones.append(Phone("initial", py[0], t, t + di, i))
            t += di
        phones.append(Phone("final", sylls[-1].final, t, t + df, i))
        t += df
    phones.append(Phone("pause", "sil", t, t + 0.2))
    return Timeline(tuple(sylls), tuple(phones), t + 0.2, "test")


def keyframes(tl):
    """Paper-placed keyframes of a b/m/f + a timeline, targets 0 (closed) and 1 (open)."""
    out = [Keyframe(0.0, "REST", "rest", None, np.zeros(28))]
    for p in tl.phones:
        mid = p.start_s + 0.5 * (p.end_s - p.start_s)
        if p.kind == "initial":
            vid = {"b": "I_bpm", "m": "I_bpm", "f": "I_f", "d": "I_dtn", "l": "I_l"}[p.label]
            out.append(Keyframe(mid, vid, "initial", p.syllable, np.zeros(28)))
        elif p.kind == "final":
            vid = "F_u" if p.label == "u" else "F_a"
            out.append(Keyframe(p.start_s + 0.45 * (p.end_s - p.start_s), vid, "final",
                                p.syllable, np.ones(28)))  # fmt: skip
    out.append(Keyframe(tl.duration_s, "REST", "rest", None, np.zeros(28)))
    return out


def frames_in(a, b, fps):
    t = timebase.frame_times(timebase.n_frames(b + 1.0, fps), fps)
    return int(((t >= a) & (t <= b)).sum())


@pytest.mark.parametrize("fps", [12.5, 15, 25, 30, 60])
@pytest.mark.parametrize("frames", [1, 2])
def test_cover_frames_any_phase(fps, frames):
    rng = np.random.default_rng(int(fps * 10) + frames)
    for a in rng.uniform(0.1, 2.0, 200):
        for length in (0.0, 0.005, 0.03, 0.06, 0.2):
            a2, b2 = cover_frames(a, a + length, fps, frames)
            assert a2 <= a and b2 >= a + length
            assert frames_in(a2, b2, fps) >= frames
            # never wider than needed: at most `frames` frame periods beyond the interval
            assert (b2 - a2) - length <= frames / fps + 1e-5


def test_lead_moves_keyframes_but_not_the_boundary_rests():
    tl = timeline([("da1", 0.05, 0.2), ("la1", 0.05, 0.2)])
    kf = keyframes(tl)
    out = visual_timing(kf, tl, 25.0, lead_ms=60.0)
    assert len(out) == len(kf)
    assert out[0].t_s == 0.0 and out[-1].t_s == tl.duration_s
    for a, b in zip(kf[1:-1], out[1:-1], strict=True):
        assert b.t_s == pytest.approx(a.t_s - 0.060)
        assert b.faps is a.faps and (b.viseme, b.part, b.syllable) == (a.viseme, a.part, a.syllable)
    assert visual_timing(kf, tl, 25.0, lead_ms=0.0) == tuple(kf)  # nothing to hold: identity


def test_rounding_comes_earlier_than_the_global_lead():
    tl = timeline([("da1", 0.05, 0.2), ("u1", 0, 0.2)])  # zero-initial u: F_u starts the syllable
    kf = keyframes(tl)
    out = {k.viseme: k.t_s for k in visual_timing(kf, tl, 25.0, lead_ms=50.0)}
    orig = {k.viseme: k.t_s for k in kf}
    assert out["F_a"] == pytest.approx(orig["F_a"] - 0.050)
    assert out["F_u"] == pytest.approx(orig["F_u"] - 0.050 - RULES.rounding_s)


@pytest.mark.parametrize("fps", [12.5, 15, 25, 30])
@pytest.mark.parametrize("lead_ms", [0.0, 80.0])
def test_holds_close_the_lips_on_frames_whatever_the_phase(fps, lead_ms):
    """A 12.5 ms m (the neural voice's shortest) is still closed on 2 frames at any phase (1 at
    12.5/15 fps, where two frames are 67-80 ms apart)."""
    for shift in np.linspace(0.0, 1.0, 8, endpoint=False) / fps:
        tl = timeline([("ma1", 0.0125, 0.15), ("ba1", 0.025, 0.12), ("fa1", 0.0125, 0.2)],
                      lead_pause=0.3 + shift)  # fmt: skip
        kf = keyframes(tl)
        out = visual_timing(kf, tl, fps, lead_ms=lead_ms)
        t = np.array([k.t_s for k in out])
        assert np.all(np.diff(t) > 0)
        track = interpolate(out, tl.duration_s, fps, kind="quadratic")
        vals = track.values[:, 2]  # every target is 0 (closed) or 1 (open) in all 28 FAPs
        for vid, need in (("I_bpm", 2 if fps >= 20 else 1), ("I_f", 1)):
            for s in {k.syllable for k in out if k.viseme == vid}:
                a, b = (k.t_s for k in out if k.viseme == vid and k.syllable == s)
                assert b - a >= RULES.holds[vid].min_s - 1e-9
                ks = np.flatnonzero((timebase.frame_times(track.n_frames, fps) >= a)
                                    & (timebase.frame_times(track.n_frames, fps) <= b))  # fmt: skip
                assert len(ks) >= need, (vid, s, shift)
                assert np.all(vals[ks] == 0.0)  # exactly the target on those frames


def test_hold_releases_at_the_phone_end_minus_the_lead():
    tl = timeline([("ba1", 0.09, 0.2)])
    kf = keyframes(tl)
    out = [k for k in visual_timing(kf, tl, 100.0, lead_ms=40.0) if k.viseme == "I_bpm"]
    ini = tl.phones[1]
    assert out[1].t_s == pytest.approx(ini.end_s - 0.040)  # release: the burst, led
    assert out[0].t_s == pytest.approx(ini.start_s - 0.040)  # long enough: closure at its start


@pytest.mark.parametrize("vowel_s", [0.005, 0.02])
def test_squeezed_vowel_between_two_closures(vowel_s):
    """m a m with a 5-20 ms a: the lips stay shut over both m, the unreachable a is not shown."""
    tl = timeline([("ma1", 0.05, vowel_s), ("ma1", 0.05, 0.2)])
    kf = keyframes(tl)
    out = visual_timing(kf, tl, 25.0, lead_ms=0.0)
    t = np.array([k.t_s for k in out])
    assert np.all(np.diff(t) > 0)
    assert [k.viseme for k in out].count("F_a") == 1
    bpm = [k.t_s for k in out if k.viseme == "I_bpm"]
    track = interpolate(out, tl.duration_s, 100.0, kind="quadratic")
    ks = np.arange(int(np.ceil(bpm[0] * 100)), int(np.floor(bpm[-1] * 100)) + 1)
    assert np.all(track.values[ks, 2] == 0.0)  # the lips stay shut from the first m to the second


def test_improved_coarticulation_keeps_the_f_contact():
    prev = np.full(28, -300.0)
    kf = [Keyframe(0.1, "F_a", "final", 0, prev), Keyframe(0.2, "I_f", "initial", 1, np.zeros(28))]
    keep = {**RULES.keep(), "I_bpm": RULES.holds["I_bpm"].keep_faps}
    out = coarticulate(kf, 0.3, keep=keep)[1].faps
    from ttvs.types import VISEME_FAPS

    for j, f in enumerate(VISEME_FAPS):
        assert out[j] == (0.0 if f in (5, 10, 11, 52, 57, 58) else pytest.approx(-90.0)), f
    # the spec's (paper's) exemptions are unchanged by default
    assert coarticulate(kf, 0.3)[1].faps[VISEME_FAPS.index(5)] == pytest.approx(-90.0)


def test_long_sequences_and_bad_lead():
    spec = [("ba1", 0.03, 0.12), ("da1", 0.04, 0.1), ("fu1", 0.03, 0.12), ("la1", 0.04, 0.1)]
    tl = timeline(spec * 500)
    kf = keyframes(tl)
    out = visual_timing(kf, tl, 25.0)
    assert len(out) > len(kf)  # each b and f became a hold
    assert np.all(np.diff([k.t_s for k in out]) > 0)
    with pytest.raises(UsageError, match="lead_ms"):
        visual_timing(kf, tl, 25.0, lead_ms=-1.0)
