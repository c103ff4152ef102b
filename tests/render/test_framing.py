"""Framings measured on both faces: face height fraction, mouth width at 512 px, clamping."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from tilted import rotate_face

from ttvs.face import fit, load_face
from ttvs.render import DEFAULT_FRAMING, FRAMINGS, Renderer, default_crop, framing_crop

POINTS = Path(__file__).resolve().parents[1] / "data" / "face" / "man-047-points.json"


@pytest.fixture(scope="module")
def faces(shared):
    return {
        "woman-001": load_face(),
        "man-047": fit(shared / "faces" / "man-047.jpg", POINTS),
    }


def measure(face, framing, size=512):
    """(face height / frame height, outer mouth width px, hairline y, chin y) in the output."""
    r = Renderer(face, size=size, framing=framing)
    fp = face.feature_points
    p = {k: r.to_output(face.vertices[fp[k]]) for k in ("11.1", "2.1", "8.3", "8.4")}
    height = float(face.axes[:, 1] @ (p["2.1"] - p["11.1"]))
    mouth = float(np.hypot(*(p["8.3"] - p["8.4"])))
    return height / size, mouth, float(p["11.1"][1]) / size, float(p["2.1"][1]) / size


def test_framings_and_default():
    assert FRAMINGS == ("portrait", "photo", "mouth") and DEFAULT_FRAMING == "portrait"
    f = load_face()
    assert default_crop(f) == framing_crop(f, "portrait")
    assert Renderer(f, size=128).crop == framing_crop(f, "portrait")
    with pytest.raises(ValueError, match="unknown framing"):
        framing_crop(f, "wide")


@pytest.mark.parametrize("name", ["woman-001", "man-047"])
def test_portrait_is_head_and_shoulders_with_a_100_px_mouth(faces, name):
    face = faces[name]
    frac, mouth_px, hair_y, chin_y = measure(face, "portrait")
    assert mouth_px >= 100.0  # at 512 px
    if name == "woman-001":
        # measured: 62 % of the height, 106 px
        assert 0.55 <= frac <= 0.65
    else:
        # a long face (hairline to chin 3.5 MW0): the 100 px mouth wins, 68 % of the height
        assert 0.55 <= frac <= 0.70
    # the whole face inside, the hairline near the top, room for the neck below the chin
    assert 0.08 <= hair_y <= 0.22 and 0.72 <= chin_y <= 0.86
    # the face's midline in the middle
    r = Renderer(face, size=512, framing="portrait")
    eyes = r.to_output(face.vertices[[face.feature_points["3.5"], face.feature_points["3.6"]]])
    assert abs(eyes[:, 0].mean() - 256) < 0.05 * 512


@pytest.mark.parametrize("name", ["woman-001", "man-047"])
def test_photo_framing_is_the_fitted_photo_crop(faces, name):
    face = faces[name]
    assert framing_crop(face, "photo") == tuple(face.crop)
    frac, mouth_px, _, _ = measure(face, "photo")
    assert frac < 0.5 and mouth_px < 80  # what ttvs showed before (42 %, 71 px on the default)


@pytest.mark.parametrize("name", ["woman-001", "man-047"])
def test_mouth_framing_is_a_lower_face_close_up(faces, name):
    face = faces[name]
    r = Renderer(face, size=512, framing="mouth")
    fp = face.feature_points
    p = {k: r.to_output(face.vertices[fp[k]]) for k in ("3.5", "3.6", "9.15", "2.1", "8.3", "8.4")}
    mouth_px = float(np.hypot(*(p["8.3"] - p["8.4"])))
    assert 180 <= mouth_px <= 215  # 2.6 mouth widths across: ~197 px at 512
    assert 0 < p["9.15"][1] < p["2.1"][1] < 512  # nose bottom to chin inside
    assert max(p["3.5"][1], p["3.6"][1]) < 0  # the eyes are not (a lip-reading view)


def test_framings_are_deterministic_integers(faces):
    for face in faces.values():
        for fr in FRAMINGS:
            c = framing_crop(face, fr)
            assert c == framing_crop(face, fr) and all(isinstance(x, int) for x in c)


def shifted(face, x0, y0, x1, y1):
    """The face on the photo cut to ``[y0:y1, x0:x1]`` (mesh moved alike)."""
    return dataclasses.replace(
        face,
        image=np.ascontiguousarray(face.image[y0:y1, x0:x1]),
        vertices=face.vertices - (x0, y0),
        crop=(0, 0, min(x1 - x0, y1 - y0)),
    )


def test_portrait_shifts_inside_a_tight_photo():
    face = load_face()
    # the face near the photo's left and top edges: the square is shifted, not padded
    tight = shifted(face, 300, 200, 1000, 1000)
    x, y, side = framing_crop(tight, "portrait")
    h, w = tight.image.shape[:2]
    assert side == framing_crop(face, "portrait")[2] and side <= min(w, h)
    assert x == 0 and 0 <= y <= h - side
    frac, mouth_px, _, _ = measure(tight, "portrait")
    assert mouth_px >= 100


def test_portrait_pads_with_the_edge_colour_when_the_photo_is_too_small():
    face = load_face()
    small = shifted(face, 250, 180, 760, 760)  # 510 x 580: narrower than the 669 px square
    x, y, side = framing_crop(small, "portrait")
    assert side > small.image.shape[1] and x < 0  # centred on the face, reaching past the edges
    r = Renderer(small, size=512, framing="portrait")
    img = r.neutral_frame()
    left = int(np.floor((-x - 0.5) * 512 / side))  # output columns left of the photo
    assert left > 10
    # the padding repeats the photo's edge column (scaled): constant along each row
    pad = img[:, : left - 2].astype(int)
    assert np.abs(pad - pad[:, :1]).max() <= 2
    frac, mouth_px, _, _ = measure(small, "portrait")
    assert 0.55 <= frac <= 0.65 and mouth_px >= 100


@pytest.mark.parametrize("deg", [8, 15, -15])
def test_tilted_face_gets_the_upright_framing(deg):
    face = load_face()
    tilted = rotate_face(face, deg)
    up_frac, up_mouth, _, _ = measure(face, "portrait")
    frac, mouth_px, _, _ = measure(tilted, "portrait")
    assert frac == pytest.approx(up_frac, abs=0.005)
    assert mouth_px == pytest.approx(up_mouth, abs=0.5)

    # the frame's centre sits where it sits upright, in the face's own axes (from the mouth)
    def centre_in_face(f, fr):
        x, y, side = framing_crop(f, fr)
        fp = f.feature_points
        mouth = 0.5 * (f.vertices[fp["2.2"]] + f.vertices[fp["2.3"]])
        return f.axes.T @ (np.array([x, y]) + side / 2.0 - mouth)

    for fr in ("portrait", "mouth"):
        assert centre_in_face(tilted, fr) == pytest.approx(centre_in_face(face, fr), abs=1.0), fr
