"""The mouth interior on the default face: measured light, teeth, tongue, cavity (issue 8 item 4).

Frames are rendered at 512 px like the CLI's default; each check measures pixels of a rendered
frame or the model's own layer visibilities (``MouthModel.shade(..., layers)``), at the columns
and rows the anatomy says.
"""

from __future__ import annotations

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
    "name, lo, hi",
    [("F_a", 0.80, 1.05), ("F_ai", 0.80, 1.05), ("F_i", 0.70, 1.0), ("F_u", 0.45, 0.8)],
)
def test_teeth_are_lit_like_the_photos_eye_whites(setup, name, lo, hi):
    """The brightest tenth of the visible upper teeth against the sclera: an open vowel's
    incisors nearly as bright as the eye whites; a rounded, protruded mouth dimmer (before this
    model: a fixed grey, 72-146 against ~150-190)."""
    _, deform, r, table = setup
    *_, rgb, layers, inside = _model_view(r, deform, _faps(table, name))
    teeth = (layers["upper_teeth"] > 0.95) & (layers["inner_upper"] < 0.05) & inside
    assert teeth.sum() > 60
    ratio = np.percentile(_luma(rgb[teeth]), 90) / r.mouth.sclera_luma
    assert lo <= ratio <= hi, ratio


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
