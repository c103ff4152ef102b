"""Brow raises move the skin under the brow with it (issue 14, item 3): the upper lid's crease (the
eye's "above" ring) follows the brow by a share, so the stretch is spread over brow -> crease -> lid
instead of all of it in the thin band under the brow, which dragged the brow's hair down.

Measured on the default face and man-047 from its hand-placed points at a surprise-sized raise
(200 ENS on FAPs 31-36): the largest area growth of a triangle on a brow vertex was 2.42 (default)
and 3.12 (man-047) before, 1.97 and 2.17 with the crease following.

The forehead above the brows follows the raise with a smooth falloff toward the hairline
(deform.toml ``[forehead]``): before, a still row of vertices 0.3-0.4 ES0 above the brows took the
whole raise (a crease there: the forehead's triangles squeezed to 37 % / 15 % of their area, the
lift's slope 2.9-3.4 brow lifts per ES0, its largest slope change 1.5 / 1.2); now 60 % / 57 %,
at most 1.9, 0.96 / 0.85, and the lift is gone (< 6 %) at 0.8 ES0, the hairline.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ttvs.face import deformer, fit, load_face
from ttvs.face.deform import _rules
from ttvs.face.mesh import signed_areas
from ttvs.types import N_FAPS

POINTS = Path(__file__).resolve().parents[1] / "data" / "face" / "man-047-points.json"


@pytest.fixture(scope="module", params=["default", "man-047"])
def face(request, shared):
    if request.param == "default":
        return load_face()
    return fit(shared / "faces" / "man-047.jpg", points=POINTS)


def raise_brows(amount: float) -> np.ndarray:
    v = np.zeros(N_FAPS)
    v[30:36] = amount  # FAPs 31-36: inner, middle, outer brows, both sides
    return v


def test_the_crease_follows_the_brow(face):
    d = deformer(face)
    rest = np.asarray(face.vertices)
    v = d(raise_brows(200.0))
    gain = _rules()["brows"]["crease_gain"]
    for side in ("r", "l"):
        brow = list(face.contours[f"brow_{side}"])
        above = list(face.contours[f"eye_{side}_above"])
        lift_brow = (rest[brow, 1] - v[brow, 1]).mean()
        lift_crease = (rest[above, 1] - v[above, 1]).mean()
        assert lift_brow > 10  # px: a surprise-sized raise
        assert lift_crease == pytest.approx(gain * lift_brow, rel=0.15)
        # the lid itself does not move with the brows (its skin between crease and lid stretches)
        lid = list(face.contours[f"eye_{side}_upper"])
        assert np.array_equal(v[lid], rest[lid])


def test_no_band_under_the_brow_stretches_much(face):
    d = deformer(face)
    a0 = signed_areas(np.asarray(face.vertices), face.triangles)
    a1 = signed_areas(d(raise_brows(200.0)), face.triangles)
    brow = list(face.contours["brow_r"]) + list(face.contours["brow_l"])
    near = np.isin(face.triangles, brow).any(axis=1)
    ratio = a1[near] / a0[near]
    assert ratio.min() > 0.5  # nothing folds nor creases (the forehead above: 0.60, 0.57)
    assert ratio.max() < 2.3, ratio.max()  # 2.42 on the default face, 3.12 on man-047 before


def _lift_along(face, values: np.ndarray, x: float, ys: np.ndarray) -> np.ndarray:
    """Upward displacement (px) of the mesh at points (x, ys): linear inside each triangle."""
    v0 = np.asarray(face.vertices, dtype=np.float64)
    lift = v0[:, 1] - deformer(face)(values)[:, 1]
    a, b, c = (v0[face.triangles[:, k]] for k in range(3))
    out = np.full(ys.size, np.nan)
    for k, y in enumerate(ys):
        p = np.array([x, y])
        e1, e2, q = b - a, c - a, p - a
        den = e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1]
        l1 = (q[:, 0] * e2[:, 1] - e2[:, 0] * q[:, 1]) / den
        l2 = (e1[:, 0] * q[:, 1] - q[:, 0] * e1[:, 1]) / den
        inside = np.flatnonzero((l1 >= -1e-9) & (l2 >= -1e-9) & (l1 + l2 <= 1 + 1e-9))
        t = inside[0]
        tri = face.triangles[t]
        out[k] = (1 - l1[t] - l2[t]) * lift[tri[0]] + l1[t] * lift[tri[1]] + l2[t] * lift[tri[2]]
    return out


@pytest.mark.parametrize("label", ["4.1", "4.2", "4.3", "4.4"])
def test_the_forehead_rises_with_the_brow_and_fades_smoothly(face, label):
    es0 = face.fapu["ES0"]
    brow = np.asarray(face.vertices)[face.feature_points[label]]
    h = np.linspace(0.0, 1.2, 241)  # height above the brow point, ES0
    lift = _lift_along(face, raise_brows(200.0), brow[0], brow[1] - h * es0)
    full = lift[0]
    assert full > 15  # px
    # monotone: the skin never rises more than the skin below it
    assert np.diff(lift).max() < 1e-3 * full
    # the skin just above the brow goes with it (0.1 ES0: 1/2 to 2/3 of a brow's height) ...
    assert lift[h <= 0.1].min() > 0.7 * full
    # ... and the lift fades out toward the hairline (0.6-0.8 ES0 above the brows)
    assert lift[h >= 0.8].max() < 0.06 * full
    assert lift[h >= 1.0].max() < 0.04 * full  # the hair: under a pixel
    # no crease: the compression (slope) stays near the raised cosine's pi / (2 x 0.8) = 1.96
    # per ES0 (it was 2.9-3.4 at a still row 0.3-0.4 ES0 up), and its kinks are gentle
    slope = -np.gradient(lift, h) / full
    assert slope.max() < 2.0
    assert np.abs(np.diff(slope)).max() < 1.0  # was 1.06-1.58
