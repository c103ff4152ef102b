"""The side view drawing: contacts drawn as contacts, the velum and the nasal arrow."""

from __future__ import annotations

import numpy as np

from ttvs.articulation import shape
from ttvs.render.side import SideView, geometry


def test_frame_shape_and_dtype():
    img = SideView(256).frame(shape("a"))
    assert img.shape == (256, 256, 3) and img.dtype == np.uint8


def test_tip_touches_the_ridge_for_d_and_not_for_a():
    tip_d = geometry(shape("d"))["tip"][0]
    tip_a = geometry(shape("a"))["tip"][0]
    ridge = np.array([8.0, 11.0])
    assert np.hypot(*(tip_d - ridge)) < 0.5
    assert np.hypot(*(tip_a - ridge)) > 8.0


def test_velum_lowers_and_the_arrow_is_drawn_for_nasals():
    up = geometry(shape("b"))["velum"][:, 1].min()
    down = geometry(shape("m"))["velum"][:, 1].min()
    assert down < up - 8.0
    blue = lambda im: int(np.sum((im[..., 2] > 180) & (im[..., 0] < 90)))  # noqa: E731
    assert blue(SideView(256).frame(shape("m"))) > 50
    assert blue(SideView(256).frame(shape("b"))) == 0


def test_lips_closed_draws_no_gap():
    g = geometry(shape("b"))
    assert abs(g["upper_lip"][18][1] - g["lower_lip"][6][1]) < 1e-9
