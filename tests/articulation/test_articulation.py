"""The side view's articulators: contacts per place at the phone's span, velum, codas, lips.

Measured on the pipeline's own tracks (silent engine, default improved mode, 100 fps so a 60 ms
phone spans several frames; the lips check also runs at 25 and 30 fps). The gaps are measured on
the side view's drawn contours (:func:`ttvs.kernel.sagittal.gaps`, as the CSV writes them).
"""

from __future__ import annotations

import numpy as np
import pytest

from ttvs import fap, pipeline, viseme
from ttvs.articulation.model import _rules
from ttvs.kernel import sagittal
from ttvs.types import ARTICULATOR_COLUMNS

FPS = 100.0


def _anim(pinyin: str, fps: float = FPS, **kw) -> pipeline.Animation:
    sp = pipeline.speak(pinyin=pinyin, engine="silent")
    return pipeline.animate(sp, pipeline.AnimationParams(fps=fps, blink=False, still=True, **kw))


def _span_frames(anim: pipeline.Animation, syllable: int, kind: str) -> np.ndarray:
    """Frames of the phone (``initial`` / ``final``) of ``syllable``, shifted by the visual lead."""
    lead_s = anim.params.lead_ms / 1000.0
    if kind == "initial" and anim.speech.timeline.syllables[syllable].final[:1] in ("u", "v"):
        lead_s += fap.timing_rules().rounding_s  # rounded syllables start earlier (timing.toml)
    ph = next(p for p in anim.speech.timeline.phones if p.syllable == syllable and p.kind == kind)
    t = np.arange(anim.track.n_frames) / anim.track.fps
    return np.flatnonzero((t >= ph.start_s - lead_s) & (t <= ph.end_s - lead_s))


def _col(anim, name):
    """A column of the track; the gaps MEASURED on the drawn contours (what the CSV writes)."""
    if name in sagittal.GAP_COLUMNS:
        if getattr(anim, "_gaps", None) is None:
            object.__setattr__(anim, "_gaps", sagittal.gaps(anim.articulators.values))
        return anim._gaps[:, sagittal.GAP_COLUMNS.index(name)]
    return anim.articulators.column(name)


def _tail_frames(anim, syllable):
    """The last third of the final's span (where a coda is)."""
    fr = _span_frames(anim, syllable, "final")
    return fr[len(fr) * 2 // 3 :]


@pytest.mark.parametrize(
    ("pinyin", "column"),
    [
        ("da1", "tongue_tip_gap_mm"),
        ("ta1", "tongue_tip_gap_mm"),
        ("na1", "tongue_tip_gap_mm"),
        ("la1", "tongue_tip_gap_mm"),
        ("ga1", "tongue_dorsum_gap_mm"),
        ("ka1", "tongue_dorsum_gap_mm"),
        ("ba1", "lip_aperture_mm"),
        ("pa1", "lip_aperture_mm"),
        ("ma1", "lip_aperture_mm"),
        ("fa1", "lip_teeth_gap_mm"),
        ("zi1", "tongue_tip_gap_mm"),
        ("zhi1", "tongue_tip_gap_mm"),
        ("ji1", "tongue_blade_gap_mm"),
        ("qi1", "tongue_blade_gap_mm"),
    ],
)
def test_contact_at_the_initial(pinyin, column):
    anim = _anim(f"a1 {pinyin} a1")  # between open vowels: nothing else makes the contact
    gap = _col(anim, column)[_span_frames(anim, 1, "initial")]
    assert gap.min() <= 1.0
    assert _col(anim, column)[_span_frames(anim, 0, "final")].max() > 5.0  # a: far away


@pytest.mark.parametrize("pinyin", ["zha1", "cha1", "sha1", "ran2", "er2"])
def test_retroflex_curl(pinyin):
    anim = _anim(f"a1 {pinyin} a1")
    kind = "final" if pinyin.startswith("er") else "initial"
    assert _col(anim, "tongue_tip_curl")[_span_frames(anim, 1, kind)].max() >= 0.6
    for plain in ("za1", "sa1", "da1", "ji1"):
        other = _anim(f"a1 {plain} a1")
        assert _col(other, "tongue_tip_curl").max() < 0.05


@pytest.mark.parametrize("pinyin", ["ji1", "qi1", "xi1"])
def test_alveolo_palatal_blade_up_tip_down(pinyin):
    anim = _anim(f"a1 {pinyin} a1")
    fr = _span_frames(anim, 1, "initial")
    k = fr[np.argmin(_col(anim, "tongue_blade_gap_mm")[fr])]
    assert _col(anim, "tongue_blade_gap_mm")[k] <= 1.0
    assert _col(anim, "tongue_tip_gap_mm")[k] >= 5.0  # the tip is down, behind the lower teeth
    assert _col(anim, "tongue_tip_curl")[k] == 0.0


_VELUM_CASES = [("ma1", True), ("na1", True), ("ba1", False), ("da1", False), ("sa1", False),
                ("ga1", False)]  # fmt: skip


@pytest.mark.parametrize(("pinyin", "nasal"), _VELUM_CASES)
def test_velum_at_the_initial(pinyin, nasal):
    anim = _anim(f"a1 {pinyin} a1")
    vel = _col(anim, "velum_open")[_span_frames(anim, 1, "initial")]
    if nasal:
        assert vel.max() >= 0.9
    else:
        assert vel.max() <= 0.15


@pytest.mark.parametrize(
    ("n_final", "ng_final"),
    [("an", "ang"), ("en", "eng"), ("in", "ing"), ("ian", "iang"), ("uan", "uang")],
)
def test_n_versus_ng_codas(n_final, ng_final):
    for fin, tip_up in ((n_final, True), (ng_final, False)):
        onset = {"i": "x", "u": "h"}.get(fin[0], "d")
        anim = _anim(f"{onset}{fin}1 ta1")
        tail = _tail_frames(anim, 0)
        tip = _col(anim, "tongue_tip_gap_mm")[tail].min()
        dorsum = _col(anim, "tongue_dorsum_gap_mm")[tail].min()
        assert _col(anim, "velum_open")[tail].max() >= 0.9  # the nasal coda lowers the velum
        if tip_up:
            assert tip <= 1.0 and dorsum > 3.0
        else:
            assert dorsum <= 1.0 and tip > 5.0
        # the t after the coda is oral again
        assert _col(anim, "velum_open")[_span_frames(anim, 1, "initial")].min() <= 0.15


def test_oral_vowel_velum_closed_and_nasalized_before_a_coda():
    oral = _anim("ta1 ta1")
    assert _col(oral, "velum_open")[_span_frames(oral, 0, "final")].max() <= 0.05
    nasal = _anim("tan1 ta1")
    mid = _span_frames(nasal, 0, "final")
    assert _col(nasal, "velum_open")[mid[len(mid) // 3]] >= 0.3


def test_jaw_open_for_a_and_protrusion_for_rounded_vowels():
    a = _anim("ta1")
    assert _col(a, "jaw_open_mm")[_span_frames(a, 0, "final")].max() >= 10.0
    i = _anim("ti1")
    assert _col(i, "jaw_open_mm")[_span_frames(i, 0, "final")].max() <= 6.0
    assert _col(i, "lip_protrusion_mm")[_span_frames(i, 0, "final")].max() <= 0.5
    for rounded in ("tu1", "lv4", "bo1", "duo1"):
        r = _anim(rounded)
        assert _col(r, "lip_protrusion_mm")[_span_frames(r, 0, "final")].max() >= 3.0


@pytest.mark.parametrize("fps", [25.0, 30.0, 100.0])
@pytest.mark.parametrize("paper", [False, True])
def test_lips_close_on_the_fap_tracks_closed_frames(fps, paper):
    anim = _anim("ni3 hao3 ma1 ba4 ba5 mai3 bu4 mai3 pa4 ma5", fps=fps, paper=paper)
    fixed = np.array(fap.BILABIAL_FIXED_FAPS) - 1
    target = pipeline.viseme_table()["I_bpm"]
    from ttvs.types import VISEME_FAPS

    tgt = np.array([target[VISEME_FAPS.index(f)] for f in fap.BILABIAL_FIXED_FAPS])
    closed_front = np.all(np.abs(anim.track.values[:, fixed] - tgt) < 1e-9, axis=1)
    closed_side = _col(anim, "lip_aperture_mm") < 1e-9
    # (the paper mode has no holds: a frame is closed only if it falls on the keyframe)
    assert closed_front.sum() >= (0 if paper else 5)
    assert np.array_equal(closed_front, closed_side)


def test_every_final_of_the_viseme_rules_has_matching_shapes():
    r = _rules()
    vr = viseme.classes.rules()
    for fin, shapes in vr.finals.items():
        if fin == "-i":
            continue
        body = [s for s in r.finals[fin] if not s.startswith("+")]
        assert len(body) == len(shapes), fin


def test_held_out_syllables():
    """Syllables not used above: the place of each initial still shows."""
    anim = _anim("a1 chuang1 a1 nv3 a1 kou3 a1 zeng1 a1 lve4 a1")
    checks = [
        (1, "tongue_tip_curl", lambda v: v.max() >= 0.6),
        (3, "tongue_tip_gap_mm", lambda v: v.min() <= 1.0),
        (5, "tongue_dorsum_gap_mm", lambda v: v.min() <= 1.0),
        (7, "tongue_tip_gap_mm", lambda v: v.min() <= 1.0),
        (9, "tongue_tip_gap_mm", lambda v: v.min() <= 1.0),
    ]
    for syl, col, ok in checks:
        assert ok(_col(anim, col)[_span_frames(anim, syl, "initial")]), (syl, col)
    assert _col(anim, "velum_open")[_tail_frames(anim, 1)].max() >= 0.8  # chuang's -ng (opening)
    assert _col(anim, "tongue_dorsum_gap_mm")[_tail_frames(anim, 7)].min() <= 1.0  # zeng's -ng


def test_frame_weights_reproduce_the_fap_track():
    anim = _anim("ni3 hao3 shi4 jie4", fps=25.0)
    timed = anim.visual_keyframes
    i, w = fap.frame_weights([k.t_s for k in timed], [k.part for k in timed], anim.track.n_frames,
                             25.0)  # fmt: skip
    kv = np.stack([k.faps for k in timed])
    nxt = np.minimum(i + 1, len(kv) - 1)
    from ttvs.types import VISEME_COLUMNS

    again = kv[i] + w[:, None] * (kv[nxt] - kv[i])
    np.testing.assert_allclose(anim.track.values[:, VISEME_COLUMNS], again, atol=1e-9)


def test_csv_columns_and_units(tmp_path):
    anim = _anim("shan1 shang4")
    out = tmp_path / "a.csv"
    pipeline.write_outputs(anim, articulators=out)
    lines = out.read_text().splitlines()
    assert lines[0] == (
        "frame,t_s,jaw_open_mm,lip_aperture_mm,lip_protrusion_mm,lip_teeth_gap_mm,"
        "tongue_tip_gap_mm,tongue_blade_gap_mm,tongue_dorsum_gap_mm,tongue_tip_curl,velum_open"
    )
    assert len(lines) == anim.track.n_frames + 1
    assert ARTICULATOR_COLUMNS[:9] == tuple(lines[0].split(",")[2:])


def _plan(pinyin, alpha):
    anim = _anim(pinyin, alpha=alpha)
    from ttvs.articulation import plan

    return plan(anim.visual_keyframes, anim.speech.timeline, alpha), anim


def test_formula_5_pulls_the_articulator_targets_like_the_faps():
    """F'(n) = F(n) + alpha (F(n-1) - F(n)) on the original targets; the tip by alpha / 2."""
    from ttvs.articulation import shape

    p0, _ = _plan("ta1 ti1", 0.0)
    p3, _ = _plan("ta1 ti1", 0.3)
    names = [p for p in p3.lip_parts]
    fin = [n for n, part in enumerate(names) if part == "final"]
    a_k, i_k = fin[0], fin[1]  # ta's a, ti's i (the t of ti between them)
    t_k = i_k - 1
    assert names[t_k] == "initial"
    jaw = ARTICULATOR_COLUMNS.index("jaw_open_mm")
    tip = ARTICULATOR_COLUMNS.index("tongue_tip_gap_mm")
    blade = ARTICULATOR_COLUMNS.index("tongue_blade_gap_mm")
    np.testing.assert_allclose(p0.lip_values[i_k], shape("i"))  # alpha 0: the targets
    i, d = shape("i"), shape("d")
    assert p3.lip_values[i_k, jaw] == pytest.approx(i[jaw] + 0.3 * (d[jaw] - i[jaw]))
    assert p3.lingual_values[p3.lingual_source.index(i_k), blade] == pytest.approx(
        i[blade] + 0.3 * (d[blade] - i[blade])
    )
    i_row = p3.lingual_source.index(i_k)
    assert p3.lingual_values[i_row, tip] == pytest.approx(i[tip] + 0.15 * (d[tip] - i[tip]))
    # the t keeps its contact (and its velum) whatever the a before it
    assert (
        p3.lip_values[t_k, tip] == 0.0
        and p3.lingual_values[p3.lingual_source.index(t_k), tip] == 0.0
    )
    a = shape("a")
    assert p3.lip_values[a_k, jaw] == pytest.approx(a[jaw] + 0.3 * (d[jaw] - a[jaw]))


def test_alpha_reaches_the_articulators():
    """The second a of ta ta is pulled toward the t before it (jaw 3 mm): less open with alpha."""
    peaks = []
    for al in (0.0, 0.2, 0.45):
        anim = _anim("ta1 ta1", alpha=al)
        peaks.append(_col(anim, "jaw_open_mm")[_span_frames(anim, 1, "final")].max())
    # (the frame nearest the a's keyframe is up to 5 ms from it at 100 fps: measured 0.008 mm)
    assert peaks[0] == pytest.approx(14.0, abs=0.05)
    assert peaks[1] == pytest.approx(14.0 - 0.2 * 11.0, abs=0.05)
    assert peaks[2] == pytest.approx(14.0 - 0.45 * 11.0, abs=0.05)


@pytest.mark.parametrize("alpha", [0.0, 0.49])
@pytest.mark.parametrize(
    ("pinyin", "column"),
    [("da1", "tongue_tip_gap_mm"), ("ga1", "tongue_dorsum_gap_mm"), ("ba1", "lip_aperture_mm"),
     ("fa1", "lip_teeth_gap_mm"), ("ji1", "tongue_blade_gap_mm"), ("zhi1", "tongue_tip_gap_mm")],
)  # fmt: skip
def test_contacts_survive_any_alpha(pinyin, column, alpha):
    anim = _anim(f"a1 {pinyin} a1", alpha=alpha)
    assert _col(anim, column)[_span_frames(anim, 1, "initial")].min() <= 1.0


def test_the_side_sheet_shows_coarticulated_targets():
    from ttvs.articulation import plan

    anim = _anim("ta1 ti1")
    p = plan(anim.keyframes, anim.speech.timeline, anim.params.alpha)
    raw = plan(anim.keyframes, anim.speech.timeline, 0.0)
    assert not np.allclose(p.lingual_values, raw.lingual_values)
