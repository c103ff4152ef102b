"""Brow raises move the skin under the brow with it (issue 14, item 3): the upper lid's crease (the
eye's "above" ring) follows the brow by a share, so the stretch is spread over brow -> crease -> lid
instead of all of it in the thin band under the brow, which dragged the brow's hair down.

Measured on the default face and man-047 from its hand-placed points at a surprise-sized raise
(200 ENS on FAPs 31-36): the largest area growth of a triangle on a brow vertex was 2.42 (default)
and 3.12 (man-047) before, 1.97 and 2.17 with the crease following.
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
    assert ratio.min() > 0.1  # nothing folds (the forehead above is compressed: 0.37, 0.15)
    assert ratio.max() < 2.3, ratio.max()  # 2.42 on the default face, 3.12 on man-047 before
