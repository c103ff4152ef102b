"""Spread versus round, measured on the deformed mesh (issue 8, item 3).

For each viseme vector the outer lip width (corners 8.3-8.4) relative to rest and the inner opening
(the gap between the inner upper and lower lip contours) are measured on the default face and on a
fitted face (man-047 from its hand-placed points): i, z/c/s and j/q/x spread; zh/ch/sh/r narrower
than z/c/s; u, o, ü (and ou) narrow with a round opening; i flat; teeth-together consonants
nearly closed. Opening sizes are stated in MW0 (the face's mouth width; 71 px at 512 px on the
whole-photo framing, so 0.06 MW0 is about 4 px).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ttvs.face import deformer, fit, load_face
from ttvs.face.mesh import signed_areas
from ttvs.types import N_FAPS, VISEME_FAPS
from ttvs.viseme import VISEME_IDS, load_visemes

POINTS = Path(__file__).resolve().parents[1] / "data" / "face" / "man-047-points.json"


def viseme_vector(vid: str) -> np.ndarray:
    v = np.zeros(N_FAPS)
    v[np.asarray(VISEME_FAPS) - 1] = load_visemes()[vid]
    return v


def lip_geometry(face, verts: np.ndarray) -> dict[str, float]:
    """Outer width / rest, inner opening height and width (fractions of MW0), height / width.

    The opening's height is the largest vertical gap between the inner contours (sampled densely
    along x); its width is the x extent where the gap exceeds 10 % of that height.
    """
    fp, c = face.feature_points, face.contours
    rest = np.asarray(face.vertices)
    w0 = np.hypot(*(rest[fp["8.3"]] - rest[fp["8.4"]]))
    width = np.hypot(*(verts[fp["8.3"]] - verts[fp["8.4"]])) / w0
    up, lo = verts[list(c["lip_inner_upper"])], verts[list(c["lip_inner_lower"])]
    xs = np.linspace(min(up[:, 0].min(), lo[:, 0].min()), max(up[:, 0].max(), lo[:, 0].max()), 800)
    ou, ol = np.argsort(up[:, 0]), np.argsort(lo[:, 0])
    gap = np.interp(xs, lo[ol, 0], lo[ol, 1]) - np.interp(xs, up[ou, 0], up[ou, 1])
    h = float(max(gap.max(), 0.0))
    open_ = gap > max(0.1 * h, 1e-9)
    ow = float(xs[open_].max() - xs[open_].min()) if open_.any() else 0.0
    mw0 = face.fapu["MW0"]
    return {
        "width": float(width),
        "height": h / mw0,
        "open_width": ow / mw0,
        "aspect": h / ow if ow > 0 else 0.0,
        "min_gap_px": float(gap.min()),
    }


@pytest.fixture(scope="module", params=["default", "man-047"])
def shapes(request, shared):
    if request.param == "default":
        f = load_face()
    else:
        f = fit(shared / "faces" / "man-047.jpg", points=POINTS)
    d = deformer(f)
    return f, {vid: lip_geometry(f, d(viseme_vector(vid))) for vid in VISEME_IDS}


def test_spread_visemes_widen(shapes):
    _, g = shapes
    assert g["F_i"]["width"] >= 1.05
    assert g["I_zcs"]["width"] >= 1.0
    assert g["I_jqx"]["width"] >= 1.0
    # zh ch sh r: slightly rounded and protruded, so narrower than z c s (and than rest)
    assert g["I_zhchshr"]["width"] < g["I_zcs"]["width"] - 0.05
    assert g["I_zhchshr"]["width"] < 0.97


def test_i_is_flat(shapes):
    _, g = shapes
    assert g["F_i"]["aspect"] <= 0.25
    assert 0.08 <= g["F_i"]["height"] <= 0.2  # open (teeth showing), but a close vowel


@pytest.mark.parametrize(
    ("vid", "min_aspect"), [("F_u", 0.45), ("F_o", 0.45), ("F_v", 0.4), ("F_ou", 0.4)]
)
def test_rounded_vowels_narrow_with_a_round_opening(shapes, vid, min_aspect):
    _, g = shapes
    assert g[vid]["width"] <= 0.8, g[vid]
    assert g[vid]["aspect"] >= min_aspect, g[vid]
    # a real hole, narrower than the lips: the lips meet between the opening and the corners
    assert g[vid]["height"] >= 0.1, g[vid]
    assert g[vid]["open_width"] <= 0.6 * g[vid]["width"] or vid == "F_ou", g[vid]


def test_rounded_initials_are_narrow_and_nearly_closed(shapes):
    _, g = shapes
    for vid in ("I_dtn_u", "I_l_u", "I_gkh_u", "I_jqx_u", "I_zhchshr_u", "I_zcs_u"):
        assert g[vid]["width"] <= 0.8, vid
        assert g[vid]["height"] <= 0.12, vid
        assert g[vid]["open_width"] <= 0.6 * g[vid]["width"], vid


def test_teeth_together_consonants_nearly_close(shapes):
    _, g = shapes
    # Before: 0.19-0.21 MW0 (13-15 px at 512 px on the whole photo); now a few px.
    for vid in ("I_dtn", "I_jqx", "I_zcs", "I_zhchshr"):
        assert 0.02 <= g[vid]["height"] <= 0.08, (vid, g[vid])
    assert g["I_l"]["height"] <= 0.09
    assert g["I_gkh"]["height"] <= 0.12
    # ... and stay far from the vowels: a is at least four times as open as s
    assert g["F_a"]["height"] >= 4 * g["I_zcs"]["height"]


def test_no_viseme_crosses_the_lips_or_folds_a_triangle(shapes, shared):
    f, g = shapes
    d = deformer(f)
    for vid in VISEME_IDS:
        # (where the lips meet, the two contours' vertices sit at slightly different x when the
        # upper and lower lip protrude differently (16 != 17): at most a fraction of a photo pixel
        # of overlap between vertices, invisible at any output size)
        assert g[vid]["min_gap_px"] >= -0.25, vid
        assert signed_areas(d(viseme_vector(vid)), f.triangles).min() > 0.05, vid


def _notch_depth(xs: np.ndarray, ys: np.ndarray, down: bool) -> float:
    """How far (px) a lip contour dips into the opening below its convex hull: 0 for a convex
    opening. ``down``: the lower lip (the opening lies above it, in image y)."""
    order = np.argsort(xs)
    x, y = xs[order], (ys[order] if down else -ys[order])
    hull: list[tuple[float, float]] = []  # upper hull of (x, y): the concave majorant
    for p in zip(x.tolist(), y.tolist(), strict=True):
        while len(hull) >= 2:
            (ax, ay), (bx, by) = hull[-2], hull[-1]
            if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) >= 0:
                hull.pop()
            else:
                break
        hull.append(p)
    hx, hy = np.array(hull).T
    return float(np.max(np.interp(x, hx, hy) - y))


@pytest.mark.parametrize("vid", ["F_a", "F_ai", "F_ao", "F_e", "F_ei", "F_er", "F_ou", "F_i"])
def test_open_vowels_have_a_convex_opening(shapes, vid):
    """Neither inner lip steps into the opening (the F_ou lower lip used to drop 11 px between
    two vertices at the side points, a notch 8 px deep at 512 px): every inner-lip vertex lies
    within 0.02 MW0 (~1.4 px at 512 px on the whole photo) of the opening's convex hull."""
    face, _ = shapes
    d = deformer(face)
    verts = d(viseme_vector(vid))
    c = face.contours
    up, lo = verts[list(c["lip_inner_upper"])], verts[list(c["lip_inner_lower"])]
    mw0 = face.fapu["MW0"]
    depth_u = _notch_depth(up[:, 0], up[:, 1], down=False) / mw0
    depth_l = _notch_depth(lo[:, 0], lo[:, 1], down=True) / mw0
    assert depth_u <= 0.02 and depth_l <= 0.02, (vid, depth_u, depth_l)
