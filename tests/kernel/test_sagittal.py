"""The side view's model: distances between contours (analytic cases) and the gaps it draws."""

from __future__ import annotations

import numpy as np
import pytest

from ttvs.articulation import shape
from ttvs.kernel.sagittal import GAP_COLUMNS, distance, gaps, geometry
from ttvs.types import ARTICULATOR_COLUMNS


def test_distance_analytic_cases():
    a = np.array([[0.0, 0.0], [10.0, 0.0]])
    assert distance(a, a + [0.0, 2.0]) == pytest.approx(2.0)
    assert distance(a, np.array([[5.0, 3.0], [12.0, 3.0]])) == pytest.approx(3.0)
    assert distance(a, np.array([[12.0, 0.0], [15.0, 4.0]])) == pytest.approx(2.0)  # end to end
    assert distance(a, np.array([[5.0, -1.0], [5.0, 1.0]])) == 0.0  # crossing
    sq = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    assert distance(sq, sq * 0.25 + 1.0, closed=True) == 0.0  # one inside the other
    assert distance(sq, sq + [6.0, 0.0], closed=True) == pytest.approx(2.0)


@pytest.mark.parametrize(
    ("name", "column"),
    [("b", None), ("f", "lip_teeth_gap_mm"), ("d", "tongue_tip_gap_mm"),
     ("z", "tongue_tip_gap_mm"), ("zh", "tongue_tip_gap_mm"), ("j", "tongue_blade_gap_mm"),
     ("g", "tongue_dorsum_gap_mm"), ("coda_n", "tongue_tip_gap_mm"),
     ("coda_ng", "tongue_dorsum_gap_mm")],
)  # fmt: skip
def test_a_contact_target_is_drawn_as_contact(name, column):
    if column is None:  # b: the lips' outlines touch
        g = geometry(shape(name))
        assert distance(g["upper_lip"], g["lower_lip"], closed=True) == 0.0
        return
    assert gaps(shape(name))[0, GAP_COLUMNS.index(column)] == 0.0


@pytest.mark.parametrize(
    ("name", "column", "tol"),
    [("d", "tongue_tip_gap_mm", 0.15), ("z", "tongue_tip_gap_mm", 0.05),
     ("zh", "tongue_tip_gap_mm", 0.05), ("f", "lip_teeth_gap_mm", 0.05),
     ("j", "tongue_blade_gap_mm", 0.35), ("g", "tongue_dorsum_gap_mm", 0.2)],
)  # fmt: skip
def test_the_drawn_gap_follows_the_target(name, column, tol):
    """Measured 1-3 mm gaps: the tip and lips within 0.15 mm of their target; the blade and the
    dorsum, whose smooth surface bulges between its control points, within 0.35 mm."""
    j = ARTICULATOR_COLUMNS.index(column)
    for gap in (1.0, 2.0, 3.0):
        row = shape(name).copy()
        row[j] = gap
        assert gaps(row)[0, GAP_COLUMNS.index(column)] == pytest.approx(gap, abs=tol)


def test_a_fricative_channel_is_drawn_open():
    """x's blade channel (0.7 mm) and s's tip groove (0.8 mm) are not drawn as contact."""
    assert 0.4 <= gaps(shape("x"))[0, GAP_COLUMNS.index("tongue_blade_gap_mm")] <= 1.2
    assert 0.4 <= gaps(shape("s"))[0, GAP_COLUMNS.index("tongue_tip_gap_mm")] <= 1.2


# --- the drawing's look, measured on its contours -------------------------------------------
from ttvs.kernel.sagittal import PHARYNX_X, ROOF  # noqa: E402

#: every initial (before a, or its own final) and every final, with tones and a pause
_ALL = (
    "ba1 pa2 ma3 fa4 da5 ta1 na2 la3 ga4 ka1 ha2 ji3 qi4 xi1 zhi2 chi3 shi4 ri1 zi2 ci3 si4，"
    "a1 o2 e3 er4 yi1 wu2 yu3 ai4 ei1 ao2 ou3 an4 en1 ang2 deng3 dong4 ya1 ye2 yao3 you4 yan1 "
    "yin2 yang3 ying4 yong1 wa2 wo3 wai4 wei1 wan2 wen3 wang4 weng1 yue2 yuan3 yun4。"
)


def _rows():
    """The target shapes (codas after an open vowel) and every frame of a track of all the
    syllables: what the drawing is ever asked to show."""
    from ttvs import pipeline
    from ttvs.articulation import shape_names

    rows = []
    for n in shape_names():
        v = shape(n).copy()
        if n.startswith("coda"):
            v[:4] = shape("a_front")[:4]
        rows.append(v)
    sp = pipeline.speak(pinyin=_ALL, engine="silent")
    anim = pipeline.animate(sp, pipeline.AnimationParams(blink=False, still=True))
    return rows + list(anim.articulators.values.astype(np.float64))


def _turns(c: np.ndarray) -> tuple[float, float]:
    """Largest turning angle (degrees) between successive segments of a polyline, and the
    smallest radius of curvature (mm: the mean of the two segments' lengths over the angle)."""
    d = np.diff(np.asarray(c, np.float64), axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    d, length = d[length > 1e-9], length[length > 1e-9]
    a = np.arctan2(d[:, 1], d[:, 0])
    t = np.abs((np.diff(a) + np.pi) % (2 * np.pi) - np.pi)
    r = 0.5 * (length[:-1] + length[1:]) / np.maximum(t, 1e-12)
    return float(np.degrees(t).max()), float(r.min())


def test_the_contours_are_smooth():
    """No spike, jag or cusp on the tongue's surface, the lips' profiles or the velum, on the
    shapes and every frame of a track of all the syllables (measured: tongue 34 degrees at most
    between samples, radius of curvature 0.60 mm; lips 31 degrees, 0.90 mm; velum 57 degrees,
    0.59 mm at the uvula; before: the tongue 67 degrees and 0.17 mm at zh's spike and -ng's
    jag, the lower lip 153 degrees, folded over for o, the velum 85 degrees)."""
    worst = {}
    for v in _rows():
        g = geometry(v)
        for key in ("tongue_surface", "upper_edge", "lower_edge", "velum"):
            t, r = _turns(g[key])
            wt, wr = worst.get(key, (0.0, np.inf))
            worst[key] = (max(wt, t), min(wr, r))
    print(worst)
    assert worst["tongue_surface"][0] <= 40.0 and worst["tongue_surface"][1] >= 0.5
    for key in ("upper_edge", "lower_edge"):
        assert worst[key][0] <= 35.0 and worst[key][1] >= 0.8, key
    assert worst["velum"][0] <= 60.0 and worst["velum"][1] >= 0.5


def test_any_row_in_range_draws_no_fold():
    """Random rows over the columns' whole ranges (the browser test's): no fold (a turn near
    180 degrees) on the tongue or the lips (measured: 57 degrees at most; before 179)."""
    rng = np.random.default_rng(13)
    lo = np.zeros(12)
    hi = np.array([20, 15, 6, 16, 14, 16, 12, 1, 1, 2, 1, 1.0])
    for v in lo + rng.random((200, 12)) * (hi - lo):
        g = geometry(v)
        for key in ("tongue_surface", "upper_edge", "lower_edge"):
            assert _turns(g[key])[0] <= 70.0, (key, v.round(1).tolist())


_RIDGE = ROOF[np.argmin(np.hypot(*(ROOF - [7.4, 11.6]).T))]


@pytest.mark.parametrize(("name", "above"), [("zh", 2.5), ("sh", 2.5), ("r", 2.5),
                                             ("apical_retro", 1.5)])  # fmt: skip
def test_retroflex_tip_curls_up_behind_the_ridge(name, above):
    """zh ch sh r: the tip above and behind the alveolar ridge's point (measured for zh: 8.1 mm
    behind, 4.5 mm above), pointing up (the apex is the tongue's front end's highest point), its
    front no nearer the ridge than 1 mm (the contact is behind it), and a smooth tip run (-i
    of zhi: the same, 3 mm off the roof)."""
    g = geometry(shape(name))
    tip = g["tip"][0]
    assert tip[0] > _RIDGE[0] + 4.0 and tip[1] > _RIDGE[1] + above
    run = g["tongue_tip"]
    assert run[:, 1].max() <= tip[1] + 0.5  # nothing of the tip's run rises above the apex
    front = ROOF[: int(np.argmin(np.hypot(*(ROOF - _RIDGE).T))) + 1]
    assert distance(front, g["tongue"], closed=False) > 1.0
    assert _turns(run)[0] <= 30.0


def test_j_blade_on_the_palate_tip_behind_the_lower_incisors():
    """j q x: the blade at the hard palate, the tip down against the lower incisor (< 0.5 mm);
    z c s: the tip at the upper incisor's back (a contact, not curled, far from the lower)."""
    for name in ("j", "x"):
        g = geometry(shape(name))
        assert distance(g["tongue_tip"], g["lower_incisor"]) < 0.5
        assert g["tip"][0][1] < -2.0  # below the upper incisor's edge
    g = geometry(shape("z"))
    assert gaps(shape("z"))[0, GAP_COLUMNS.index("tongue_tip_gap_mm")] == 0.0
    assert distance(g["tongue_tip"], g["lower_incisor"]) > 2.0


def _port_mm(name: str) -> float:
    """The velopharyngeal port: the velum's gap to the pharynx wall (mm)."""
    v = shape(name).copy()
    return float(PHARYNX_X - geometry(v)["velum"][:, 0].max())


def test_velum_lowered_for_nasals_raised_for_orals():
    """m n and the -n / -ng codas open the port to the nose (measured 5.9 mm); every oral
    consonant and vowel closes it against the pharynx wall (1.8 mm: the wall's and the velum's
    drawn edges meet)."""
    for name in ("m", "n", "coda_n", "coda_ng"):
        assert _port_mm(name) >= 5.0, name
    for name in ("b", "f", "d", "l", "g", "h", "j", "zh", "z", "a", "o", "e", "i", "u", "v"):
        assert _port_mm(name) <= 2.0, name
    # and the nasal's velum hangs: its lowest point 15 mm under the oral one's
    assert (
        geometry(shape("m"))["velum"][:, 1].min() < geometry(shape("b"))["velum"][:, 1].min() - 12
    )


def _front_mm(name: str) -> tuple[float, float]:
    g = geometry(shape(name))
    return float(g["upper_edge"][:, 0].min()), float(g["lower_edge"][:, 0].min())


def test_rounded_vowels_push_both_lips_forward():
    """u ü o: both lips' most forward points 3-6.5 mm ahead of i's (their protrusion 5 mm;
    shared/docs/articulation.md: 3-6 mm beyond rest); zh's slight rounding (2 mm) 1-3 mm; i
    none beyond rest."""
    i_up, i_lo = _front_mm("i")
    for name in ("u", "v", "o"):
        up, lo = _front_mm(name)
        assert 3.0 <= i_up - up <= 6.5 and 3.0 <= i_lo - lo <= 6.5, (name, i_up - up, i_lo - lo)
    up, lo = _front_mm("zh")
    assert 1.0 <= i_up - up <= 3.0 and 1.0 <= i_lo - lo <= 3.0
    r_up, _ = _front_mm("rest")
    assert abs(r_up - i_up) < 1.0


@pytest.mark.parametrize("name", ["rest", "b", "i", "u", "o", "a", "zh"])
def test_the_upper_lip_has_a_rounded_vermilion(name):
    """The upper lip's profile from the vermilion border to its edge is one convex curve that
    bulges at least 1 mm off its chord (before: a straight slant from the philtrum down)."""
    g = geometry(shape(name))
    run = g["upper_lip"][2 * 6 : 4 * 6 + 1]  # the border (control point 2) to the edge (4)
    a, b = run[0], run[-1]
    ab = (b - a) / np.hypot(*(b - a))
    off = (run[:, 0] - a[0]) * ab[1] - (run[:, 1] - a[1]) * ab[0]  # signed distance
    assert np.abs(off).max() >= 1.0
    d = np.diff(run, axis=0)
    cross = (d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0])[1:]  # (at the border: the philtrum's)
    assert np.all(cross >= -1e-9) or np.all(cross <= 1e-9)  # no inflection
