"""The motion stage: head, brows, gaze, blinks and expressions (issue 14), measured on tracks."""

from __future__ import annotations

import numpy as np
import pytest

from ttvs import face, motion, pipeline
from ttvs.errors import UsageError
from ttvs.types import VISEME_COLUMNS

PARAGRAPH = (
    "今天天气很好，我们去公园散步吧。你觉得怎么样？我觉得这个主意非常好！"
    "明天下午三点，我们在学校门口见面，然后一起坐车去博物馆，看看新开的展览。"
)
DEG = motion.AU_PER_DEG


@pytest.fixture(scope="module")
def speech():
    return pipeline.speak(PARAGRAPH, engine="silent")


def _anim(sp, **kw):
    return pipeline.animate(sp, pipeline.AnimationParams(**kw))


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_head_angles_in_human_ranges(speech, seed):
    v = _anim(speech, seed=seed).track.values
    pitch, yaw, roll = (v[:, c] / DEG for c in (47, 48, 49))
    # Graf et al. 2002: head pitch varies by a few degrees over a paragraph.
    assert 0.3 <= pitch.std() <= 3.0
    assert yaw.std() > 0.3 and roll.std() > 0.1
    assert np.abs(v[:, 47:50]).max() / DEG < 10.0
    assert np.ptp(pitch) > 2.0  # a face that moves, not a tremor


def test_nods_sit_on_prominent_syllables(speech):
    anim = _anim(speech)
    cfg = motion.config()
    pros = motion.analyze(speech.timeline, cfg["prominence"])
    nods = [g for g in anim.gestures if g.kind == "nod"]
    assert len(nods) >= 5
    for g in nods:
        assert g.syllable in pros.accents
        assert pros.prominence[g.syllable] > cfg["prominence"]["accent_threshold"]
        peak = 0.5 * (g.start_s + g.end_s)
        # Window: the nod peaks 0-150 ms after the accented nucleus starts (Graf et al. 2002 find
        # the head-movement peak within about 100 ms of the accent; one 25 fps frame is 40 ms).
        assert 0.0 <= peak - pros.nucleus_s[g.syllable] <= 0.15
    # Measured on the track: the head is lower (pitch +) at nod peaks than at other syllables.
    v = anim.track.values[:, 47] / DEG
    fps = anim.track.fps
    at = lambda ts: v[np.clip(np.round(np.asarray(ts) * fps).astype(int), 0, len(v) - 1)]  # noqa: E731
    peaks = [0.5 * (g.start_s + g.end_s) for g in nods]
    others = [pros.nucleus_s[i] for i in range(len(pros.nucleus_s)) if i not in pros.accents]
    assert at(peaks).mean() - at(others).mean() > 0.8


def test_still_is_todays_output(speech):
    still = _anim(speech, still=True, seed=3)
    v = still.track.values
    assert not v[:, 47:50].any() and not v[:, 22:26].any() and not v[:, 30:42].any()
    assert not still.track.mask[47:50].any()
    assert still.gestures == ()
    # paper mode (still too): exactly the paper's viseme track plus today's blinks
    from ttvs import fap, viseme

    paper = _anim(speech, paper=True, seed=3)
    assert paper.params.still and paper.gestures == ()
    kfs = fap.coarticulate(viseme.keyframes(speech.timeline, viseme.load_visemes()), 0.3)
    base = fap.interpolate(kfs, speech.timeline.duration_s, 25.0, kind="quadratic")
    np.testing.assert_array_equal(paper.track.values, fap.add_blinks(base, seed=3).values)
    # still alone keeps the default mode's viseme timing (lead, holds) and moves nothing else
    visemes = np.asarray(pipeline.VISEME_FAPS) - 1
    moving = _anim(speech, seed=3).track.values
    np.testing.assert_array_equal(v[:, visemes], moving[:, visemes])
    # and still + expression: no expression either; paper mode: no motion at all
    assert not _anim(speech, still=True, expression="joy").track.values[:, 40].any()
    assert not paper.track.mask[47:50].any() and not paper.track.values[:, 30:42].any()
    with pytest.raises(UsageError):
        _anim(speech, paper=True, expression="joy")


def test_motion_keeps_viseme_faps(speech):
    moving = _anim(speech, expression="joy").track.values
    still = _anim(speech, still=True).track.values
    protected = np.array(motion.PROTECTED_FAPS) - 1
    np.testing.assert_array_equal(moving[:, protected], still[:, protected])


EXPECT = {  # FAP -> sign it must take under the expression
    "joy": {12: 1, 13: 1, 59: 1, 60: 1, 41: 1, 42: 1},
    "sadness": {31: 1, 32: 1, 12: -1, 13: -1, 59: -1, 60: -1},
    "anger": {31: -1, 32: -1, 33: -1, 37: 1, 38: 1},
    "fear": {31: 1, 32: 1, 19: -1, 20: -1, 6: 1, 7: 1},
    "disgust": {61: 1, 62: 1, 31: -1, 12: -1, 41: 1},
    "surprise": {31: 1, 32: 1, 33: 1, 35: 1, 36: 1, 19: -1, 20: -1},
}


@pytest.mark.parametrize("name", sorted(EXPECT))
def test_each_expression_moves_its_faps(speech, name):
    neutral = _anim(speech, expression="neutral", blink=False).track.values
    full = _anim(speech, expression=name, blink=False).track.values
    half = _anim(speech, expression=f"{name}:0.5", blink=False).track.values
    for fap_no, sign in EXPECT[name].items():
        d = (full - neutral)[:, fap_no - 1]
        assert (sign * d > 40).all(), (name, fap_no)
        np.testing.assert_allclose((half - neutral)[:, fap_no - 1], 0.5 * d, atol=1e-9)


def _lip_gap(deformer, values):
    """Inner-lip opening at the midline (px): 2.3 y - 2.2 y."""
    fp = deformer.face.feature_points
    v = deformer(values)
    return v[:, fp["2.3"], 1] - v[:, fp["2.2"], 1]


def test_closures_hold_and_vowels_open_under_joy(speech):
    d = face.deformer(face.load_face())
    neutral = _anim(speech, still=True, blink=False)
    joy = _anim(speech, expression="joy:1.5", blink=False)
    fps = neutral.track.fps
    closures = [k.t_s for k in neutral.keyframes if k.viseme == "I_bpm"]
    opens = [k.t_s for k in neutral.keyframes if k.viseme == "F_a"]
    assert closures and opens
    f_c = np.round(np.array(closures) * fps).astype(int)
    f_a = np.round(np.array(opens) * fps).astype(int)
    g0 = _lip_gap(d, neutral.track.values)
    g1 = _lip_gap(d, joy.track.values)
    assert np.abs(g1[f_c] - g0[f_c]).max() < 0.05  # b/p/m: exactly as closed as without joy
    assert (g1[f_a] >= 0.99 * g0[f_a]).all() and g0[f_a].min() > 5  # a: as open
    # and the corners do rise (image y smaller) by a visible amount
    fp = d.face.feature_points
    corner = d(joy.track.values)[:, fp["2.4"], 1] - d(neutral.track.values)[:, fp["2.4"], 1]
    assert np.median(corner) < -1.5


def test_deterministic_by_seed_and_text(speech):
    a = _anim(speech, seed=5).track.values
    b = _anim(speech, seed=5).track.values
    c = _anim(speech, seed=6).track.values
    np.testing.assert_array_equal(a, b)
    assert np.abs(a[:, 47] - c[:, 47]).max() > 100
    other = pipeline.speak("我们明天早上八点在火车站见面，不要迟到。", engine="silent")
    o = _anim(other, seed=5).track.values
    n = min(len(o), len(a))
    r = np.corrcoef(a[:n, 48], o[:n, 48])[0, 1]
    assert abs(r) < 0.9  # not the same loop under another text


def test_questions_raise_brows_and_tilt(speech):
    anim = _anim(speech)
    assert speech.marks.question_ends
    tilts = [g for g in anim.gestures if g.kind == "head_tilt"]
    assert [g.syllable for g in tilts] == list(speech.marks.question_ends)
    g = tilts[0]
    k = int(round(0.5 * (g.start_s + g.end_s) * anim.track.fps))
    assert abs(anim.track.values[k, 49]) / DEG > 1.0
    assert anim.track.values[k, 30] > 100


def test_blinks_cluster_at_pauses(speech):
    anim = _anim(speech)
    blinks = [g.start_s for g in anim.gestures if g.kind == "blink"]
    pauses = [
        p for p in speech.timeline.phones if p.kind == "pause" and p.end_s - p.start_s >= 0.15
    ]
    near = sum(any(p.start_s <= b <= p.end_s + 0.1 for p in pauses) for b in blinks)
    assert len(blinks) >= 3 and near >= len(blinks) / 2
    lids = anim.track.values[:, 18] + anim.track.values[:, 20]
    assert lids.max() <= 1024.0 + 1e-9 and lids.max() > 780


def test_markup_is_never_spoken():
    plain = pipeline.speak("你好，再见。", engine="silent")
    marked = pipeline.speak("[joy]你好，[/joy][surprise:0.5]再见。", engine="silent")
    assert [s.pinyin for s in marked.timeline.syllables] == [
        s.pinyin for s in plain.timeline.syllables
    ]
    spans = marked.marks.expressions
    assert [(s.expression, s.intensity, s.first_syllable, s.last_syllable) for s in spans] == [
        ("joy", 1.0, 0, 1),
        ("surprise", 0.5, 2, 3),
    ]
    # digits expand to more syllables than characters: offsets still land on the right syllable
    sp = pipeline.speak("我有35个[joy]苹果[/joy]", engine="silent")
    (span,) = sp.marks.expressions
    marked = sp.timeline.syllables[span.first_syllable : span.last_syllable + 1]
    assert [s.text for s in marked] == ["苹", "果"]
    anim = _anim(sp)
    kinds = [g.label for g in anim.gestures if g.kind == "expression"]
    assert kinds == ["joy:1"]


@pytest.mark.parametrize("bad", ["[joyy]你好", "[joy:3]你好"])
def test_bad_markup_is_a_usage_error(bad):
    with pytest.raises(UsageError):
        pipeline.speak(bad, engine="silent")


def test_bad_tag_is_quoted_as_written():
    # "[/sad]" used to be reported as "[sad]", a tag the user never typed (QA)
    with pytest.raises(UsageError, match=r"tag \[/sad\] in the text"):
        motion.strip_markup("[joy]你好[/sad]")


def test_expression_spec():
    assert motion.parse_expression("surprise:0.25") == ("surprise", 0.25)
    with pytest.raises(UsageError):
        pipeline.AnimationParams(expression="happy").validate()


def test_expression_vectors_spare_the_visemes():
    for name in motion.EXPRESSIONS:
        vec = motion.expression_vector(name)
        assert not vec[VISEME_COLUMNS][np.isin(VISEME_COLUMNS + 1, motion.PROTECTED_FAPS)].any()


def test_audio_features_drive_the_accents():
    sp = pipeline.speak(PARAGRAPH)  # the default neural voice: energy and pitch from the audio
    if sp.audio is None:
        pytest.skip("no audio from the default engine")
    cfg = motion.config()["prominence"]
    with_audio = motion.analyze(sp.timeline, cfg, audio=sp.audio, sample_rate=sp.sample_rate)
    without = motion.analyze(sp.timeline, cfg)
    assert not np.allclose(with_audio.prominence, without.prominence)
    v = _anim(sp).track.values[:, 47] / DEG
    assert 0.3 <= v.std() <= 3.0 and np.abs(v).max() < 10


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``(start, stop)`` of every run of True in ``mask``."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def test_saccades_follow_the_main_sequence(speech):
    # at 200 fps (5 ms frames) the saccades are measured on the track: every jump of the gaze is
    # fast (a faded jump at the utterance's start used to be a 0.4 s drift) and lasts
    # 21 + 2.2 ms/deg x amplitude (Carpenter 1988; Baloh et al. 1975)
    fps = 200.0
    anim = _anim(speech, fps=fps, blink=False)
    yaw, pitch = anim.track.values[:, 23] / DEG, anim.track.values[:, 25] / DEG
    speed = np.hypot(np.diff(yaw), np.diff(pitch)) * fps  # deg/s, between frames k and k + 1
    runs = _runs(speed > 30.0)
    shifts = [g for g in anim.gestures if g.kind == "gaze_shift"]
    assert len(runs) == len(shifts) >= 10
    for a, b in runs:
        # the whole jump: from 4 frames (20 ms, a small share of any drift) before to after
        lo, hi = max(a - 4, 0), min(b + 4, yaw.size - 1)
        amp = float(np.hypot(yaw[hi] - yaw[lo], pitch[hi] - pitch[lo]))
        # a smoothstep of duration D over amplitude A peaks at 1.5 A / D (deg/s)
        duration = 1.5 * amp / speed[a:b].max()
        assert duration == pytest.approx((21.0 + 2.2 * amp) / 1000.0, rel=0.1)
        assert speed[a:b].max() > 50.0  # deg/s: a saccade, not a drift (drift: < 3 deg/s)
    drift = speed[speed < 30.0]
    assert np.percentile(drift, 99) < 3.0


def test_the_gaze_is_not_a_regular_rhythm(speech):
    # fixations between saccades vary (coefficient of variation well above a metronome's 0)
    for seed in (0, 1, 2):
        anim = _anim(speech, seed=seed, blink=False)
        onsets = np.array(sorted(g.start_s for g in anim.gestures if g.kind == "gaze_shift"))
        gaps = np.diff(onsets)
        assert gaps.size >= 8 and gaps.std() / gaps.mean() > 0.4
        labels = {g.label for g in anim.gestures if g.kind == "gaze_shift"}
        assert labels == {"away", "back", "scan"}


def test_blink_rate_is_a_speakers(speech):
    # Bentivoglio et al. 1997: 26 blinks/min in conversation (17 at rest); measured over seeds
    rates, gaps = [], []
    for seed in range(12):
        anim = _anim(speech, seed=seed)
        starts = [g.start_s for g in anim.gestures if g.kind == "blink"]
        rates.append(len(starts) / anim.track.duration_s * 60.0)
        gaps += np.diff(starts).tolist()
    assert 20.0 <= np.mean(rates) <= 34.0, np.mean(rates)
    assert min(gaps) >= motion.config()["blinks"]["min_gap_s"] - 1e-9


def test_large_gaze_shifts_sometimes_come_with_a_blink(speech):
    # Evinger et al. 1994: the larger the gaze shift, the likelier a blink with it, starting with it
    with_blink = {"big": [], "small": []}
    for seed in range(16):
        anim = _anim(speech, seed=seed)
        blinks = np.array([g.start_s for g in anim.gestures if g.kind == "blink"])
        for g in anim.gestures:
            if g.kind != "gaze_shift":
                continue
            amp = abs(g.amount)
            kind = "big" if amp >= 6.0 else "small" if amp < 2.5 else None
            if kind:
                with_blink[kind].append(bool(np.any(np.abs(blinks - g.start_s) < 0.03)))
    big, small = (np.mean(with_blink[k]) for k in ("big", "small"))
    # measured: 27 % of the 6-8 deg look-aways and returns start with a blink (before: 29 % had
    # one 70 ms after the saccade's onset, none with it), no 1-2.5 deg scan does
    assert len(with_blink["big"]) >= 30 and 0.15 <= big <= 0.8, big
    assert small < 0.05
