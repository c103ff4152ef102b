"""Closures, contacts and the visual lead, measured on the deformed default face (issue 8, items
1, 2 and 9).

- Closure: the inner-lip opening (``ttvs.render.mouth.opening_area`` between the
  ``find_inner_lips`` chains of the deformed default face) at most 2 % of F_a's.
- Labiodental contact: the central lower inner lip (within the central incisors, 0.15 MW0 of the
  midline) at or above the upper teeth's edge line of ``render/mouth.py`` (``UPPER_TEETH_EDGE``
  MNS0 below the neutral upper inner lip).
- Lead: the lag of the best Pearson cross-correlation between the opening area and the audio's
  dB envelope (25 ms RMS windows), both at 100 frames/s; positive = the mouth leads the sound.

The texts here were not used to choose the default lead (held out).
"""

from __future__ import annotations

import numpy as np
import pytest

import ttvs
from ttvs import face as face_mod
from ttvs import fap, timebase, viseme
from ttvs.errors import UsageError
from ttvs.pipeline import AnimationParams, animate, track_keyframes, viseme_table
from ttvs.render import mouth
from ttvs.types import VISEME_COLUMNS, Phone, Speech, Timeline

BILABIAL_TEXT = "爸爸不怕麻烦，帮妈妈搬白布包。宝宝抱着苹果跑步，门边摆满木盆和面包。"
LABIODENTAL_TEXT = "父亲分发饭菜，丰富方便。飞机翻过风景，夫妇反复放风筝。"
PARAGRAPHS = (
    "火车站离这里不远，你先往前走，到第二个路口向右转，再走五分钟就能看见了。",
    "周末我和朋友去爬山，山上的空气特别新鲜。我们带了面包、水果和茶，在山顶休息了一个小时。",
)
CLOSED = 0.02  #: opening / F_a's opening at or below which the lips are closed


class Geometry:
    """The default face's mouth, measured per frame of a FAP track."""

    def __init__(self) -> None:
        self.face = face_mod.default_face()
        self.deform = face_mod.deformer(self.face)
        self.lips = mouth.find_inner_lips(self.face)
        fa = np.zeros(68)
        fa[VISEME_COLUMNS] = viseme_table()["F_a"]
        self.area_fa = self.areas(fa[None])[0]
        mns, mw = self.face.fapu["MNS0"], self.face.fapu["MW0"]
        up = self.face.vertices[self.lips.upper]
        self.up_x, self.up_y = up[:, 0], up[:, 1] + mouth.UPPER_TEETH_EDGE * mns
        self.mid_x = 0.5 * (up[0, 0] + up[-1, 0])
        self.half_incisors = 0.15 * mw

    def areas(self, values: np.ndarray) -> np.ndarray:
        v = self.deform(values)
        return np.array([mouth.opening_area(f[self.lips.upper], f[self.lips.lower]) for f in v])

    def opening(self, values: np.ndarray) -> np.ndarray:
        """Opening / F_a's opening per frame."""
        return self.areas(values) / self.area_fa

    def contact_margin_px(self, values: np.ndarray) -> np.ndarray:
        """Lowest central lower inner lip point minus the teeth edge there (<= 0: contact)."""
        lo = self.deform(values)[:, self.lips.lower]
        central = np.abs(self.face.vertices[self.lips.lower, 0] - self.mid_x) <= self.half_incisors
        pts = lo[:, central]
        edge = np.interp(pts[..., 0], self.up_x, self.up_y)
        return (pts[..., 1] - edge).max(axis=1)


@pytest.fixture(scope="module")
def geo() -> Geometry:
    return Geometry()


@pytest.fixture(scope="module")
def bilabial_speech() -> Speech:
    return ttvs.speak(BILABIAL_TEXT, engine="fastspeech2")


@pytest.fixture(scope="module")
def labiodental_speech() -> Speech:
    return ttvs.speak(LABIODENTAL_TEXT, engine="fastspeech2")


def shifted(sp: Speech, delay_s: float) -> Speech:
    """The same utterance ``delay_s`` later (a longer leading pause): another frame phase."""
    ph = sp.timeline.phones
    assert ph[0].kind == "pause"
    out = [Phone(ph[0].kind, ph[0].label, 0.0, ph[0].end_s + delay_s, None)]
    d = delay_s
    out += [Phone(p.kind, p.label, p.start_s + d, p.end_s + d, p.syllable) for p in ph[1:]]
    tl = sp.timeline
    return Speech(Timeline(tl.syllables, tuple(out), tl.duration_s + delay_s, tl.engine))


def windows(sp: Speech, labels: str, lead_s: float, fps: float):
    """Per initial in ``labels``: its phone and the frames its closure/contact may lie on.

    The acoustic closure, led like the track and at least the hold's ``min_ms`` long before the
    release (``[min(start, end - min) - lead, end - lead]``), one frame wider on each side (the
    most a hold is widened to reach frames); frames inside a neighbouring b/p/m/f's own interval
    (and not inside this one's) are left out: a neighbour's closure never counts for it.

    Returns
    -------
    list of (Phone, callable t -> bool mask)
    """
    rules = fap.timing_rules()
    ph = [p for p in sp.timeline.phones if p.kind == "initial" and p.label in "bpmf"]

    def nominal(p):
        vid = "I_f" if p.label == "f" else "I_bpm"
        e = p.end_s - lead_s
        return min(p.start_s - lead_s, e - rules.holds[vid].min_s), e

    spans = [nominal(p) for p in ph]
    out = []
    for i, p in enumerate(ph):
        if p.label not in labels:
            continue
        a, b = spans[i]
        near = [spans[j] for j in (i - 1, i + 1) if 0 <= j < len(ph)]

        def mask(t, a=a, b=b, near=near):
            own = (t >= a) & (t <= b)
            m = (t >= a - 1.0 / fps) & (t <= b + 1.0 / fps)
            for c, d in near:
                m &= own | ~((t >= c) & (t <= d))
            return m

        out.append((p, mask))
    return out


def longest_run(mask: np.ndarray) -> int:
    best = run = 0
    for m in mask:
        run = run + 1 if m else 0
        best = max(best, run)
    return best


def closure_runs(geo: Geometry, sp: Speech, fps: float, params: dict) -> list[int]:
    """For every b/p/m: the longest run of consecutive closed frames in its window."""
    p = AnimationParams(fps=fps, blink=False, **params)
    anim = animate(sp, p)
    closed = geo.opening(anim.track.values) <= CLOSED
    t = timebase.frame_times(anim.track.n_frames, fps)
    return [longest_run(closed[m(t)]) for _, m in windows(sp, "bpm", p.lead_ms / 1000.0, fps)]


PHASES = (0.0, 0.25, 0.5, 0.75)


@pytest.mark.slow
@pytest.mark.parametrize(("fps", "frames"), [(25.0, 2), (30.0, 2), (12.5, 1), (15.0, 1)])
def test_every_bpm_closes_on_frames_at_any_phase(geo, bilabial_speech, fps, frames):
    """Two closed frames at 25/30 fps; at 12.5/15 fps (80/67 ms a frame) never lost (>= 1)."""
    runs, paper = [], []
    for phase in PHASES:
        sp = shifted(bilabial_speech, phase / fps)
        runs += closure_runs(geo, sp, fps, {})
        paper += closure_runs(geo, sp, fps, {"paper": True})
    n_bpm = sum(s.initial in ("b", "p", "m") for s in bilabial_speech.timeline.syllables)
    assert n_bpm == 26 and len(runs) == len(PHASES) * n_bpm  # every b/p/m has its own phone
    assert min(runs) >= frames, runs
    # measured before this change (and still in paper mode): about 1 in 5 has two closed frames
    assert np.mean(np.array(paper) >= 2) < 0.5


@pytest.mark.slow
@pytest.mark.parametrize("fps", [25.0, 30.0, 12.5, 15.0])
def test_every_f_reaches_the_upper_teeth(geo, labiodental_speech, fps):
    n = 0
    for phase in PHASES:
        sp = shifted(labiodental_speech, phase / fps)
        p = AnimationParams(fps=fps, blink=False)
        anim = animate(sp, p)
        margin = geo.contact_margin_px(anim.track.values)
        t = timebase.frame_times(anim.track.n_frames, fps)
        for ph, m in windows(sp, "f", p.lead_ms / 1000.0, fps):
            assert margin[m(t)].min() <= 0.0, (phase, ph)
            n += 1
    n_f = sum(s.initial == "f" for s in labiodental_speech.timeline.syllables)
    assert n_f == 16 and n == len(PHASES) * n_f


def test_the_f_target_is_a_contact_and_bpm_a_closure(geo):
    """The targets themselves: I_f puts the lower lip at the teeth, I_bpm shuts the lips."""
    tab = viseme_table()
    vals = np.zeros((3, 68))
    for row, vid in enumerate(("I_f", "I_bpm", "F_a")):
        vals[row, VISEME_COLUMNS] = tab[vid]
    margin = geo.contact_margin_px(vals)
    opening = geo.opening(vals)
    assert margin[0] <= 0.0 and opening[1] <= CLOSED
    assert margin[2] > 0.0 and opening[2] == pytest.approx(1.0)  # a: lip far below the teeth


def envelope_db(sp: Speech, fps: float, n: int) -> np.ndarray:
    """Audio level in dB (25 ms RMS windows centred on the frame times), floored 50 dB down."""
    x = sp.audio.astype(np.float64)
    c = np.round(timebase.frame_times(n, fps) * sp.sample_rate).astype(np.int64)
    half = int(round(0.0125 * sp.sample_rate))
    cs = np.concatenate([[0.0], np.cumsum(x * x)])
    lo, hi = np.clip(c - half, 0, len(x)), np.clip(c + half, 0, len(x))
    db = 10 * np.log10((cs[hi] - cs[lo]) / np.maximum(hi - lo, 1) + 1e-12)
    return np.maximum(db, db.max() - 50.0)


def best_lag(opening: np.ndarray, env: np.ndarray, fps: float, max_lag_s: float = 0.25):
    """(lag_s, r) of the best Pearson correlation of opening(t) with env(t + lag)."""
    best = (0.0, -2.0)
    for lag in range(-int(max_lag_s * fps), int(max_lag_s * fps) + 1):
        a = opening[: len(opening) - lag] if lag >= 0 else opening[-lag:]
        b = env[lag:] if lag >= 0 else env[: len(env) + lag]
        r = float(np.corrcoef(a, b)[0, 1])
        if r > best[1]:
            best = (lag / fps, r)
    return best


@pytest.mark.slow
@pytest.mark.parametrize("text", PARAGRAPHS)
def test_mouth_leads_the_sound(geo, text):
    sp = ttvs.speak(text, engine="fastspeech2")
    fps = 100.0  # the same track model, sampled finely enough to resolve 10 ms of lag
    lags = {}
    for name, params in (("default", {}), ("paper", {"paper": True}), ("zero", {"lead_ms": 0.0})):
        anim = animate(sp, AnimationParams(fps=fps, blink=False, **params))
        opening = geo.areas(anim.track.values)
        lags[name] = best_lag(opening, envelope_db(sp, fps, len(opening)), fps)
    lag_s, r = lags["default"]
    # measured: +50 / +60 ms, r 0.66 / 0.55 (paper mode: -30 ms, r 0.68 / 0.60; lead 0: -20 ms)
    assert 0.020 <= lag_s <= 0.120, lags
    assert r >= 0.5, lags
    assert lags["paper"][0] < 0.020 and lags["zero"][0] < 0.020  # the lead is what leads


def test_paper_mode_is_the_paper():
    """--paper: the track is exactly the interpolation of formula 5's keyframes at the engine's
    timing; the default mode changes only keyframe times (and adds hold keyframes)."""
    sp = ttvs.speak(BILABIAL_TEXT, engine="silent")
    p = AnimationParams(fps=25.0, blink=False, paper=True)
    anim = animate(sp, p)
    raw = viseme.keyframes(sp.timeline, viseme_table())
    kfs = fap.coarticulate(raw, p.alpha)
    ref = fap.interpolate(kfs, sp.timeline.duration_s, 25.0, kind=p.interp)
    np.testing.assert_array_equal(anim.track.values, ref.values)
    assert track_keyframes(anim.keyframes, sp.timeline, p) == anim.keyframes
    assert p.lead_ms == 0.0
    d = AnimationParams(fps=25.0, blink=False)
    improved = animate(sp, d)
    assert d.lead_ms > 0 and not np.array_equal(improved.track.values, anim.track.values)
    # the timeline JSON's keyframes stay at the engine's timing in both modes
    assert [k.t_s for k in improved.keyframes] == [k.t_s for k in anim.keyframes]
    retimed = track_keyframes(improved.keyframes, sp.timeline, d)
    targets = {id(k.faps) for k in improved.keyframes}
    assert all(id(k.faps) in targets for k in retimed)  # same targets, new times


@pytest.mark.parametrize("params", [{}, {"paper": True}, {"lead_ms": 30.0, "interp": "hermite"}])
def test_render_of_the_timeline_json_rebuilds_the_track(tmp_path, params):
    from ttvs.pipeline import animation_from_file, write_outputs

    sp = ttvs.speak(BILABIAL_TEXT, engine="silent")
    anim = animate(sp, AnimationParams(blink=False, **params))
    write_outputs(anim, visemes=tmp_path / "t.json")
    back = animation_from_file(tmp_path / "t.json", blink=False)
    assert back.params == anim.params
    # the JSON keeps FAP values to 0.01 units: the rebuilt viseme track is that close (the head
    # motion, which also follows the audio, is not what the timeline file pins)
    cols = VISEME_COLUMNS
    np.testing.assert_allclose(back.track.values[:, cols], anim.track.values[:, cols], atol=0.01)
    # another frame rate re-places the holds on its own frames
    at30 = animation_from_file(tmp_path / "t.json", blink=False, fps=30.0)
    assert at30.params.lead_ms == anim.params.lead_ms and at30.track.fps == 30.0


def test_paper_mode_has_no_motion_or_expression_but_blinks():
    sp = ttvs.speak("我们一起学习普通话吧！你觉得怎么样？", engine="silent")
    paper = animate(sp, AnimationParams(paper=True, seed=2))
    v = paper.track.values
    assert paper.params.still and paper.gestures == ()
    assert not v[:, 47:50].any() and not v[:, 22:26].any() and not v[:, 30:42].any()
    assert v[:, 18:22].max() > 700  # the blinks stay
    default = animate(sp, AnimationParams(seed=2)).track.values
    assert default[:, 47:50].any()  # while the default mode moves the head
    assert not animate(sp, AnimationParams(paper=True, blink=False)).track.values[:, 18:22].any()
    with pytest.raises(UsageError, match="paper"):
        AnimationParams(paper=True, expression="joy").validate()


def test_textgrid_visemes_show_the_face_timing(tmp_path):
    """The TextGrid's viseme tier is the face's (led, held); its phone tier stays the audio's."""
    from ttvs.pipeline import write_outputs

    sp = ttvs.speak(None, pinyin="ma1 ma1", engine="silent")
    for paper in (True, False):
        anim = animate(sp, AnimationParams(blink=False, paper=paper))
        out = tmp_path / f"{paper}.TextGrid"
        write_outputs(anim, textgrid=out)
        text = out.read_text(encoding="utf-8")
        starts = [
            float(block.split("xmin = ")[1].split()[0])
            for block in text.split("intervals [")[1:]
            if '"I_bpm"' in block
        ]
        m2 = [p for p in sp.timeline.phones if p.kind == "initial"][1]
        if paper:  # the keyframe in the middle of the phone
            assert any(abs(s - 0.5 * (m2.start_s + m2.end_s)) < 1e-6 for s in starts)
        else:  # the closure starts before the acoustic m, by at least the lead
            lead = anim.params.lead_ms / 1000.0
            assert any(m2.start_s - 0.2 < s <= m2.start_s - lead + 1e-6 for s in starts), starts
