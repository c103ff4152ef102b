"""The mouth interior on the default face: measured light, teeth, tongue, cavity (issue 8 item 4).

Frames are rendered at 512 px like the CLI's default; each check measures pixels of a rendered
frame or the model's own layer visibilities (``MouthModel.shade(..., layers)``), at the columns
and rows the anatomy says.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from ttvs.render import Renderer, face_colors
from ttvs.types import VISEME_COLUMNS

SIZE = 512


@pytest.fixture(scope="module")
def setup(default_face_and_deformer):
    from ttvs.viseme import load_visemes

    face, deform = default_face_and_deformer
    return face, deform, Renderer(face, size=SIZE), load_visemes()


def _faps(table, name, scale=1.0):
    f = np.zeros(68)
    f[VISEME_COLUMNS] = np.asarray(table[name], dtype=float) * scale
    return f


def _luma(rgb):
    return np.asarray(rgb, dtype=float)[..., :3] @ [0.299, 0.587, 0.114]


def _model_view(r, deform, f):
    """(xs, ys, yu, yl, rgb, layers) of the interior over its bounding box, as draw() sees it."""
    m = r.mouth
    v = r.to_output(deform(f))
    up, lo = v[m.lips.upper], v[m.lips.lower]
    xs = np.arange(int(up[:, 0].min()) + 1, int(up[:, 0].max()), dtype=np.float32)
    ys = np.arange(int(up[:, 1].min()) - 1, int(lo[:, 1].max()) + 2, dtype=np.float32)[:, None]
    yu = np.interp(xs, up[:, 0], up[:, 1]).astype(np.float32)
    gap = np.interp(xs, m._nl_x, m._nl_y) - np.interp(xs, m._nu_x, m._nu_y)
    yl = (np.interp(xs, lo[:, 0], lo[:, 1]) - np.maximum(gap, 0)).astype(np.float32)
    layers: dict = {}
    rgb = m.shade(xs, ys, yu, yl, f, layers)
    inside = (ys > yu + 0.5) & (ys < yl - 0.5)
    return xs, ys, yu, yl, rgb, layers, inside


def test_sclera_is_sampled_from_the_photos_eye_whites(setup):
    face, _, r, _ = setup
    # by hand on the default photo: the lit (image-left) eye's white is ~(160, 160, 147) at its
    # brightest, ~(150, 140, 130) over its upper tenth; the iris is ~60, the skin ~170 but pink
    sclera = face_colors(face)["sclera"]
    assert 125 < _luma(sclera) < 170
    assert max(sclera) - min(sclera) < 0.3 * max(sclera)  # a white, not skin or iris
    assert r.mouth.sclera_luma == pytest.approx(_luma(sclera), abs=0.01)


def test_a_face_without_eyes_falls_back_to_the_table(setup, syn_face):
    colors = face_colors(syn_face)  # a synthetic mesh: no eye contours
    assert len(colors["sclera"]) == 3 and _luma(colors["sclera"]) > 150


@pytest.mark.parametrize(
    "name, lo, hi", [("F_a", 0.80, 1.05), ("F_ai", 0.80, 1.05), ("F_i", 0.70, 1.0)]
)
def test_teeth_are_lit_like_the_photos_eye_whites(setup, name, lo, hi):
    """The brightest tenth of the visible upper teeth against the eye whites lit as the mouth
    is (the sclera's luma times the photo's light at the mouth over its light at the eyes): an
    open vowel's incisors nearly as bright as the eye whites (before this model: a fixed grey,
    72-146 against ~150-190). A rounded, protruded mouth: see
    test_a_protruded_opening_is_dark_with_lit_incisal_edges."""
    _, deform, r, table = setup
    *_, rgb, layers, inside = _model_view(r, deform, _faps(table, name))
    teeth = (layers["upper_teeth"] > 0.95) & (layers["inner_upper"] < 0.05) & inside
    assert teeth.sum() > 60
    assert r.mouth.white_luma == pytest.approx(r.mouth.sclera_luma * r.mouth.light_ratio)
    ratio = np.percentile(_luma(rgb[teeth]), 90) / r.mouth.white_luma
    assert lo <= ratio <= hi, ratio


def _centre_profile(r, deform, f):
    """Down the middle 5 columns (the central incisors): luma of the rendered frame per row of
    the model's view, with the rows' layers (upper/lower teeth, inner lips) there."""
    m = r.mouth
    xs, ys, yu, yl, rgb, layers, inside = _model_view(r, deform, f)
    cols = np.flatnonzero(np.abs(xs - m.center_x) <= 2.0)
    lum = _luma(rgb[:, cols]).mean(axis=1)
    lay = {k: layers[k][:, cols].mean(axis=1) for k in layers}
    return lum, lay, inside[:, cols].all(axis=1)


@pytest.mark.parametrize("which", ["default", "man"])
@pytest.mark.parametrize("name", ["F_u", "F_o", "F_v"])
def test_a_protruded_opening_is_dark_with_lit_incisal_edges(setup, man_setup, which, name):
    """u, o, ü: the lips held ahead of the teeth let little light in (data/render/mouth.toml
    [tube]): behind the small round opening the mouth is dark, the crowns in the upper lip's
    shadow, the incisal edges the lit part of the teeth, the gap under them dark.

    Measured (default face; man-047 within 0.01): behind the inner lips the opening's mean luma
    is 0.15 (u), 0.22 (o), 0.31 (ü) of the eye whites (before: 0.48, 0.48, 0.57: the flat
    grey-beige disc); the brightest tenth of the teeth 0.25, 0.41, 0.43 of the eye whites
    (before 0.54-0.63, all over the disc), and those pixels are the eye whites' colour times the
    light the model lets reach them (1.11-1.21, the rest the lips' warm bounce, which shows in
    so little light; F_a: 0.98): the teeth are still lit like the photo, by less light. Down
    the central incisors the brightest teeth row is in the lower half of the visible crowns
    (the edges; their upper third at most 0.75 of it: 0.31-0.67) and the rows under the edge
    reach at most 0.45 of it (0.15-0.41)."""
    _, deform, r, table = setup if which == "default" else man_setup
    m = r.mouth
    f = _faps(table, name)
    *_, rgb, layers, inside = _model_view(r, deform, f)
    lum = _luma(rgb)
    behind = inside & (layers["inner_upper"] < 0.05) & (layers["inner_lower"] < 0.05)
    mean_max = {"F_u": 0.2, "F_o": 0.28, "F_v": 0.37}[name]
    assert lum[behind].mean() / m.white_luma <= mean_max
    teeth = (layers["upper_teeth"] > 0.95) & (layers["inner_upper"] < 0.05) & inside
    assert teeth.sum() > 30
    bright = lum[teeth] >= np.percentile(lum[teeth], 90)
    p90 = np.percentile(lum[teeth], 90) / m.white_luma
    assert 0.2 <= p90 <= 0.5, p90
    lit_like_eyes = lum[teeth][bright] / (m.white_luma * layers["light"][teeth][bright])
    assert 0.9 <= np.median(lit_like_eyes) <= 1.3, np.median(lit_like_eyes)
    # down the middle: dark crowns, lit edges, dark gap
    prof, lay, ok = _centre_profile(r, deform, f)
    crown = np.flatnonzero(ok & (lay["upper_teeth"] > 0.95) & (lay["inner_upper"] < 0.05))
    assert crown.size >= 4, name
    top, bottom = crown[: max(crown.size // 3, 1)], crown[crown.size // 2 :]
    edge = prof[bottom].max()
    assert prof[top].max() <= 0.75 * edge, (prof[crown].round(0), name)
    under = prof[crown[-1] + 1 : crown[-1] + 3]  # the edge's last rows, the gap (1-3 px)
    assert lay["lower_teeth"][crown[-1] + 1 : crown[-1] + 3].max() < 0.05
    assert under.min() <= 0.45 * edge, (prof[crown[0] : crown[-1] + 4].round(0), name)


def test_the_gap_between_the_incisors_is_dark_when_the_jaw_is_open(setup):
    """The jaw (FAP 3) carries the lower incisors down from their overlap under the upper ones:
    wherever it opens further than the overbite (teeth_overlap, 0.06 MNS0), the middle columns
    show a band free of teeth between the upper incisal edge and the lower teeth, as tall as
    the jaw's drop less the overbite (within 1.5 px), darker than the incisors by at least 1.7x
    (measured 10x at a and ai, where the cavity shows; 2.0x at e, where the lit tongue fills
    it); with the jaw closed (FAP 3 = 0 under F_a's open
    lips: teeth together, lips apart) no such band."""
    _, deform, r, table = setup
    m = r.mouth
    for name, jaw in (("F_a", None), ("F_e", None), ("F_ai", None), ("F_a", 0.0)):
        f = _faps(table, name)
        if jaw is not None:
            f[2] = jaw
        prof, lay, ok = _centre_profile(r, deform, f)
        upper = np.flatnonzero(ok & (lay["upper_teeth"] > 0.5))
        lower = np.flatnonzero(ok & (lay["lower_teeth"] > 0.5))
        assert upper.size and lower.size, name
        free = (lay["upper_teeth"] < 0.05) & (lay["lower_teeth"] < 0.05) & ok
        between = np.arange(upper.max() + 1, lower.min())
        band = between[free[between]]
        gap_px = (max(float(f[2]), 0.0) / 1024.0 - 0.06) * m.mns
        if gap_px <= 0:
            assert band.size == 0, (name, band)
            continue
        assert abs(band.size - gap_px) <= 1.5, (name, band.size, gap_px)
        incisors = prof[upper[(lay["inner_upper"][upper] < 0.05)]].max()
        assert np.median(prof[band]) * 1.7 <= incisors, (name, prof[band].round(0), incisors)


def _behind_lips_mean(r, deform, f):
    *_, rgb, layers, inside = _model_view(r, deform, f)
    behind = inside & (layers["inner_upper"] < 0.05) & (layers["inner_lower"] < 0.05)
    return _luma(rgb[behind]).mean()


def test_the_mouth_is_darker_behind_a_protruded_opening_of_the_same_size(setup):
    """Per unit of opening, u's mouth is darker than a's: F_a scaled down to F_u's opening area
    (to within 2 %) shows the teeth and the cavity in the opening's plane, F_u the same area at
    the end of its lips' tube. Measured: behind the inner lips F_u's mean luma is 0.31x the
    small a's (31 against 98; before this model 101 against 98); and the darkness grows with
    the protrusion: F_u's FAPs 16/17 at 0, 0.5, 1 x give 139, 80, 31."""
    _, deform, r, table = setup
    m = r.mouth
    fu = _faps(table, "F_u")
    target = m.opening(r.to_output(deform(fu)))
    lo, hi = 0.05, 1.0
    for _ in range(30):  # bisect the scale of F_a that opens as much as F_u
        s = 0.5 * (lo + hi)
        area = m.opening(r.to_output(deform(_faps(table, "F_a", s))))
        lo, hi = (s, hi) if area < target else (lo, s)
    fa = _faps(table, "F_a", 0.5 * (lo + hi))
    assert m.opening(r.to_output(deform(fa))) == pytest.approx(target, rel=0.02)
    assert _behind_lips_mean(r, deform, fu) <= 0.5 * _behind_lips_mean(r, deform, fa)
    means = []
    for k in (0.0, 0.5, 1.0):
        f = fu.copy()
        f[[15, 16]] *= k  # FAPs 16, 17
        means.append(_behind_lips_mean(r, deform, f))

    assert means[0] > 1.3 * means[1] > 1.3 * 1.3 * means[2], means


POINTS = Path(__file__).resolve().parents[1] / "data" / "face" / "man-047-points.json"


@pytest.fixture(scope="module")
def man_setup(shared):
    from ttvs.face import deformer, fit
    from ttvs.viseme import load_visemes

    face = fit(shared / "faces" / "man-047.jpg", points=POINTS)
    return face, deformer(face), Renderer(face, size=SIZE), load_visemes()


def test_the_mouths_light_is_measured_against_the_eyes(setup, man_setup):
    """The teeth are lit by the light at the mouth, the eye whites by the light at the eyes:
    the lit skin (upper quartile of luma) around the lips over that around the eyes. By hand on
    the default photo (its eyes in the brows' shadow): skin ~168 around the lips, ~118 around
    the eyes (1.42); on man-047 (bright, even light) ~163 against ~179 (0.91)."""
    assert 1.3 <= face_colors(setup[0])["light"] <= 1.45
    assert 0.8 <= face_colors(man_setup[0])["light"] <= 1.0


def _lab(rgb):
    px = np.asarray(rgb, dtype=np.float32).reshape(-1, 1, 3) / 255.0
    return cv2.cvtColor(px, cv2.COLOR_RGB2LAB).reshape(-1, 3)


@pytest.mark.parametrize("which", ["default", "man"])
@pytest.mark.parametrize("name", ["F_a", "F_ai", "F_i", "I_dtn"])
def test_teeth_are_neutral_ivory(setup, man_setup, which, name):
    """Not khaki, not grey-green: the visible upper crowns' median CIELab chroma is small and
    warm (ivory: hue 60-85 degrees in full light; the lips' warm bounce in the mouth's shadow
    turns dim teeth toward 30-40 degrees, never toward green, 90+). Before: the sclera's warm
    cast times an ivory tint, darkened to L* 51,
    read as khaki (a* 3, b* 9)."""
    _, deform, r, table = setup if which == "default" else man_setup
    *_, rgb, layers, inside = _model_view(r, deform, _faps(table, name))
    teeth = (layers["upper_teeth"] > 0.95) & (layers["inner_upper"] < 0.05) & inside
    teeth &= layers["translucent"] < 0.1  # the crowns, not the edge the cavity shows through
    assert teeth.sum() > 60
    _, a, b = np.median(_lab(rgb[teeth]), axis=0)
    chroma, hue = np.hypot(a, b), np.degrees(np.arctan2(b, a))
    assert 0.0 <= a <= 9.0 and 2.0 <= b <= 9.0, (a, b)
    assert chroma <= 11.0 and 30.0 <= hue <= 90.0, (chroma, hue)


def test_no_green_around_the_teeth_in_a_decoded_mp4(setup, tmp_path):
    """H.264 keeps colour at half resolution (4:2:0): beside the red lips the teeth must not
    turn green. Every pixel of the opening (and 2 px around it) of the decoded frames keeps a
    CIELab a* >= -1 (green is a* < 0; a just noticeable difference is ~1-2), 99 % >= 0. Also
    behind u's and o's protruded openings, whose dark shadowed teeth stay warm for it (a
    neutral dark decoded to a* -6 at u's corners; measured now: min 6.0 and 5.3)."""
    import av

    from ttvs.export import write_video

    face, deform, r, table = setup
    m = r.mouth
    names = ["F_a", "F_i", "F_e", "F_u", "F_o"]
    fs = [_faps(table, n) for n in names]
    frames = [r.frame(deform(f), f) for f in fs]
    path = write_video(
        tmp_path / "m.mp4", [x for x in frames for _ in range(3)], fps=25, progress=False
    )
    with av.open(str(path)) as c:
        decoded = [
            fr.to_ndarray(format="rgb24") for k, fr in enumerate(c.decode(video=0)) if k % 3 == 1
        ]
    for name, f, img in zip(names, fs, decoded, strict=True):
        v = r.to_output(deform(f))
        poly = np.concatenate([v[m.lips.upper], v[m.lips.lower][::-1]])
        mask = np.zeros(img.shape[:2], np.uint8)
        cv2.fillPoly(mask, [np.round(poly * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
        near = cv2.dilate(mask, np.ones((5, 5), np.uint8)) > 0
        a = _lab(img[near])[:, 1]
        assert a.min() >= -1.0 and np.percentile(a, 1) >= 0.0, (name, a.min())


def test_protrusion_and_a_small_opening_dim_the_teeth(setup):
    _, deform, r, table = setup

    def teeth_p90(f):
        *_, rgb, layers, inside = _model_view(r, deform, f)
        teeth = (layers["upper_teeth"] > 0.95) & (layers["inner_upper"] < 0.05) & inside
        return np.percentile(_luma(rgb[teeth]), 90)

    assert teeth_p90(_faps(table, "F_u")) < 0.8 * teeth_p90(_faps(table, "F_a"))


def _teeth_band_profile(r, deform, f):
    """Luma per column of the upper teeth's band in the rendered frame (rows fully on teeth)."""
    m = r.mouth
    img = r.frame(deform(f), f)
    xs, ys, yu, yl, _, layers, inside = _model_view(r, deform, f)
    on = (layers["upper_teeth"] > 0.98) & (layers["inner_upper"] < 0.02) & inside
    on &= layers["translucent"] < 0.12  # the crowns, above the biting edge and its embrasures
    cols = np.abs(xs - m.center_x) < 0.25 * m.mw  # incisors and laterals, facing the camera
    rows = np.flatnonzero(on[:, cols].all(axis=1))
    assert rows.size >= 1, "no teeth band to measure"
    y = ys[rows, 0].astype(int)
    x = xs[cols].astype(int)
    return _luma(img[y][:, x]).mean(axis=0)


@pytest.mark.parametrize("name", ["F_a", "F_ai", "F_i", "I_dtn"])
def test_teeth_have_no_grid_lines(setup, name):
    """A line between teeth is a narrow dip in the band's column profile; the teeth here are
    shaded as smooth convex crowns instead. Residual of the profile against its 5-column
    running mean (its two ends left out): the old model's lines gave 13-19 luma levels on the
    same rows and columns."""
    _, deform, r, table = setup
    prof = _teeth_band_profile(r, deform, _faps(table, name))
    smooth = np.convolve(np.pad(prof, 2, mode="edge"), np.ones(5) / 5, mode="valid")
    resid = (prof - smooth)[2:-2]
    assert np.abs(resid).max() < 3.0, resid.round(1)
    # and the teeth are still shaded one by one (not a flat grey slab): some structure remains
    assert np.ptp(prof) > 3.0


def test_upper_lip_covers_the_top_of_the_upper_teeth(setup):
    """Right under the upper lip's edge, its wet inner surface, not teeth, as the lips part."""
    _, deform, r, table = setup
    xs, ys, yu, yl, rgb, layers, inside = _model_view(r, deform, _faps(table, "F_a"))
    c = int(np.argmin(np.abs(xs - r.mouth.center_x)))
    first = int(np.ceil(yu[c] - ys[0, 0]))  # first row fully below the lip's edge
    assert layers["inner_upper"][first, c] > 0.9
    assert layers["upper_teeth"][first, c] > 0.9  # the teeth are there, behind it
    # the wet surface is the photo's lip colour, darker: redder than the teeth, darker than lip
    lip = np.asarray(face_colors(setup[0])["lip"])
    px = rgb[first, c]
    assert px[0] - px[1] > 25 and _luma(px) < _luma(lip)


TONGUE_COLUMNS = np.array([44, 45, 46, 47]) - 1


def _in_context(table, name, vowel="F_a"):
    """``name``'s tongue (FAPs 44-47) with the jaw and lips halfway to ``vowel``'s: the
    consonant inside a syllable like 'da' or 'la' (the viseme's own target nearly closes the
    lips: teeth together, only the upper teeth between them)."""
    f = 0.5 * (_faps(table, name) + _faps(table, vowel))
    f[TONGUE_COLUMNS] = _faps(table, name)[TONGUE_COLUMNS]
    return f


def test_tongue_tip_shows_behind_the_upper_teeth_for_dtn(setup):
    """l/d/t/n raise the tip to the alveolar ridge: under the upper incisors' edge the opening
    shows tongue (lit, red), where /a/ shows the dark cavity."""
    _, deform, r, table = setup
    m = r.mouth

    def under_teeth(name):
        f = _in_context(table, name) if name != "F_a" else _faps(table, name)
        img = r.frame(deform(f), f)
        xs, ys, yu, yl, _, layers, inside = _model_view(r, deform, f)
        cols = np.abs(xs - m.center_x) < 0.08 * m.mw
        free = (
            inside
            & (layers["upper_teeth"] < 0.05)
            & (layers["lower_teeth"] < 0.05)
            & (layers["inner_upper"] < 0.05)
            & (layers["inner_lower"] < 0.05)
        )
        sel = free & cols[None, :]
        yy, xx = np.nonzero(sel)
        px = img[(ys[yy, 0]).astype(int), xs[xx].astype(int)].astype(float)
        return px, layers["tongue"][sel]

    for name in ("I_dtn", "I_l"):
        px, tongue = under_teeth(name)
        assert len(px) >= 3, name
        assert (tongue > 0.9).mean() > 0.9, name
        assert np.median(px[:, 0] - px[:, 1]) > 40 and np.median(_luma(px)) > 60, name
    px, tongue = under_teeth("F_a")
    assert np.median(_luma(px)) < 40  # the cavity under the teeth at /a/


def test_tongue_lies_low_for_a(setup):
    _, deform, r, table = setup
    xs, ys, yu, yl, rgb, layers, inside = _model_view(r, deform, _faps(table, "F_a"))
    c = np.abs(xs - r.mouth.center_x) < 0.15 * r.mouth.mw
    seen = (layers["tongue"] > 0.5) & inside & (layers["inner_lower"] < 0.5)
    seen &= c[None, :]
    rows = np.nonzero(seen)[0]
    assert rows.size > 5
    mid = 0.5 * (yu + yl)[c].mean() - ys[0, 0]
    assert rows.min() > mid  # only in the lower half of the opening


def test_cavity_darkens_as_the_mouth_opens_wider(setup):
    """More of the unlit back of the mouth shows through a wider opening: the mean luma of the
    cavity's own pixels (nothing in front of it) falls monotonically along 0.3..1 x F_a."""
    _, deform, r, table = setup
    means = []
    for s in (0.3, 0.45, 0.6, 0.8, 1.0):
        *_, rgb, layers, inside = _model_view(r, deform, _faps(table, "F_a", s))
        front = sum(layers[k] for k in ("tongue", "lower_teeth", "gum", "upper_teeth"))
        front = front + layers["inner_upper"] + layers["inner_lower"]
        cav = inside & (front < 0.02)
        assert cav.sum() > 5
        means.append(_luma(rgb[cav]).mean())
    assert all(b < a for a, b in zip(means, means[1:], strict=False)), means


def test_a_raised_tongue_tip_is_soft_rounded_and_shaded(setup):
    """er (tip up and curled back) and l/d/t/n in context: the tip is one smooth outline with
    the body, soft across its steep flanks and shaded like a rounded body, not a hard flat
    trapezoid. Measured on the model's own tongue layer and colour: in the row halfway down
    the visible tip, its edges rise over at least 2 px on each side (a hard edge: 1); the
    outline has no corner (second difference of its height at most 0.6 px per column^2; the
    fillets where a raised tip meets the body measure 0.5); the
    middle of the tip is brighter than its flanks by at least 8 % (measured 10 % for er, whose
    curled tip shows its darker underside)."""
    _, deform, r, table = setup
    m = r.mouth
    for name in ("F_er", "I_l", "I_dtn"):
        f = _faps(table, name) if name == "F_er" else _in_context(table, name)
        xs, ys, yu, yl, rgb, layers, inside = _model_view(r, deform, f)
        a_t = layers["tongue"]
        free = inside & (layers["upper_teeth"] < 0.05) & (layers["inner_lower"] < 0.05)
        free &= layers["lower_teeth"] < 0.05
        seen = (a_t > 0.5) & free
        cols = np.flatnonzero(seen.any(axis=0))
        c = int(np.argmin(np.abs(xs - m.center_x)))
        assert seen[:, c].any(), name
        # the outline: where the tongue layer crosses 0.5 in each column near the tip
        near = (np.abs(xs - m.center_x) < 0.3 * m.mw) & (a_t.max(axis=0) > 0.95)
        tops = np.array([np.interp(0.5, a_t[:, j], ys[:, 0]) for j in np.flatnonzero(near)])
        seen_top = tops > ys[0, 0] + 1.0  # where the outline is inside this view
        d2 = np.diff(tops, 2)[seen_top[:-2] & seen_top[1:-1] & seen_top[2:]]
        assert np.abs(d2).max() <= 0.6, (name, d2.round(2))
        # halfway down the visible part of the tip (below the teeth), across
        rows = np.flatnonzero(seen[:, c])
        row = rows[len(rows) // 3]
        prof = a_t[row] * free[row]
        left, right = prof[: c + 1][::-1], prof[c:]
        for side in (left, right):
            edge = side[(side > 0.05) & (side < 0.95)]
            if side.min() < 0.05:  # the tip's flank is inside the opening on this row
                assert edge.size >= 2, (name, prof.round(2))
        lum = _luma(rgb[row])
        half = int(np.flatnonzero(right < 0.5)[0]) if (right < 0.5).any() else right.size
        if half >= 4:
            flank = lum[c + int(0.75 * half)]
            assert lum[c] >= 1.08 * flank, (name, lum[c], flank)
        assert cols.size > 3
