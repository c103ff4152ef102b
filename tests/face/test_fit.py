"""Placing the mesh on a new photo: the detector (the [fit] extra) and hand-placed points."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ttvs.errors import FaceError
from ttvs.face import HAND_REQUIRED, deformer, fit, load_face
from ttvs.face.mesh import signed_areas
from ttvs.types import N_FAPS

POINTS = Path(__file__).resolve().parents[1] / "data" / "face" / "man-047-points.json"

F_A = {3: 510, 4: -100, 5: -690, 10: -620, 11: -620, 8: -220, 9: -220, 12: -160, 13: -160, 6: -30,
       7: -30, 16: -30, 17: 70, 51: -260, 52: -510, 53: -40, 54: -40, 55: -230, 56: -230, 57: -520,
       58: -520, 59: -20, 60: -20, 19: 942, 20: 942, 21: 82, 22: 82}  # fmt: skip


def vec(values: dict[int, float]) -> np.ndarray:
    v = np.zeros(N_FAPS)
    for k, x in values.items():
        v[k - 1] = x
    return v


def check_valid_face(f, template) -> None:
    assert f.vertices.shape == template.vertices.shape
    assert np.array_equal(f.regions, template.regions)
    assert dict(f.feature_points) == dict(template.feature_points)
    assert (signed_areas(f.vertices, f.triangles) > 0).all()
    assert all(v > 0 for v in f.fapu.values())
    d = deformer(f)
    assert (signed_areas(d(vec(F_A)), f.triangles) > -1e-9).all()  # an open mouth with a blink


@pytest.fixture(scope="module")
def man(shared):
    return shared / "faces" / "man-047.jpg"


@pytest.mark.slow
def test_fit_with_detector_lands_lip_corners(man, face):
    pytest.importorskip("mediapipe")
    from ttvs.face.fit import detect_landmarks
    from ttvs.face.io import read_photo

    f = fit(man)
    lm = detect_landmarks(read_photo(man))
    fp = f.feature_points
    # Outer corners (MediaPipe 291 = face's left, 61 = right): the corner vertices themselves.
    assert np.hypot(*(f.vertices[fp["8.3"]] - lm[291])) < 1.0
    assert np.hypot(*(f.vertices[fp["8.4"]] - lm[61])) < 1.0
    # Inner corners (308, 78) are a few pixels inside: the shared corner vertex is within 0.06 MW0.
    assert np.hypot(*(f.vertices[fp["2.4"]] - lm[308])) < 0.06 * f.fapu["MW0"]
    assert np.hypot(*(f.vertices[fp["2.5"]] - lm[78])) < 0.06 * f.fapu["MW0"]
    # Lip midpoints and chin on the detector's points too.
    assert np.hypot(*(f.vertices[fp["2.2"]] - lm[13])) < 2.0
    assert np.hypot(*(f.vertices[fp["2.1"]] - lm[152])) < 1e-6
    check_valid_face(f, face)
    assert f.name == "man-047" and f.photo == str(man)
    # MW0: the detector's corner distance along the face's eye line.
    assert f.fapu["MW0"] == pytest.approx(f.axes[:, 0] @ (lm[291] - lm[61]), abs=1e-6)


@pytest.mark.slow
def test_fit_no_face(tmp_path):
    pytest.importorskip("mediapipe")
    from PIL import Image

    rng = np.random.default_rng(1)
    Image.fromarray(rng.integers(90, 110, (400, 400, 3), dtype=np.uint8)).save(
        tmp_path / "wall.png"
    )
    with pytest.raises(FaceError, match="no face found"):
        fit(tmp_path / "wall.png")
    with pytest.raises(FaceError, match="no face found"):
        load_face(tmp_path / "wall.png")


def test_fit_from_hand_points(man, face):
    given = json.loads(POINTS.read_text())["points"]
    assert set(HAND_REQUIRED) <= set(given)
    f = fit(man, points=POINTS)
    for label, xy in given.items():
        p = f.vertices[f.feature_points[label]]
        if label in ("3.1", "3.2", "3.3", "3.4"):  # lid centres: on the lid's middle column
            assert abs(p[1] - xy[1]) < 0.5 and abs(p[0] - xy[0]) < 0.05 * f.fapu["ES0"], label
        else:
            assert np.hypot(*(p - xy)) < 0.05, label
    check_valid_face(f, face)


@pytest.mark.slow
def test_hand_points_agree_with_detector(man):
    pytest.importorskip("mediapipe")
    a, b = fit(man), fit(man, points=POINTS)
    fp = a.feature_points
    for label in ("2.4", "2.5", "8.3", "8.4", "2.1", "3.5", "3.6"):
        assert np.hypot(*(a.vertices[fp[label]] - b.vertices[fp[label]])) < 0.2, label
    # The rest of the mesh follows the spline: most vertices within a few pixels of the detector's.
    d = np.hypot(*(a.vertices - b.vertices).T)
    assert np.median(d) < 0.05 * a.fapu["MW0"]


def test_hand_points_of_the_default_face_reproduce_it(face):
    pts = {k: face.vertices[i].tolist() for k, i in face.feature_points.items()}
    f = fit(face.photo, points=pts)
    assert np.abs(f.vertices - face.vertices).max() < 0.5


def test_hand_points_errors(man, tmp_path):
    given = json.loads(POINTS.read_text())["points"]
    partial = {k: v for k, v in given.items() if k not in ("2.3", "9.15")}
    with pytest.raises(FaceError, match="missing points 2.3, 9.15"):
        fit(man, points=partial)
    with pytest.raises(FaceError, match="outside"):
        fit(man, points={**given, "2.1": [5000, 10]})
    with pytest.raises(FaceError, match=r"must be \[x, y\]"):
        fit(man, points={**given, "2.1": "chin"})
    with pytest.raises(FaceError, match="does not exist"):
        fit(man, points=tmp_path / "none.json")
    (tmp_path / "bad.json").write_text("[1, 2]")
    with pytest.raises(FaceError, match="expected a JSON object"):
        fit(man, points=tmp_path / "bad.json")


def test_draw_mesh_preview(face, tmp_path):
    from PIL import Image

    from ttvs.face import draw_mesh

    out = draw_mesh(face, tmp_path / "p.png", box=(300, 450, 700, 750), scale=2)
    assert out.shape == (600, 800, 3)
    back = np.asarray(Image.open(tmp_path / "p.png"))
    assert np.array_equal(back, out)
    # The drawing differs from the photo where the mesh is.
    assert (
        np.abs(
            out.astype(int)
            - np.asarray(Image.fromarray(face.image[450:750, 300:700]).resize((800, 600))).astype(
                int
            )
        ).mean()
        > 5
    )


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["rot-12", "rot12", "mirrored", "tight", "small"])
def test_fit_survives_tilt_mirror_and_framing(man, face, tmp_path, variant):
    """Tilted, mirrored, tight or small photos: a valid mesh, no fold on F_a + blink."""
    pytest.importorskip("mediapipe")
    import cv2
    from PIL import Image

    from ttvs.face import save_face

    im = np.asarray(Image.open(man).convert("RGB"))
    h, w = im.shape[:2]
    if variant.startswith("rot"):
        m = cv2.getRotationMatrix2D((w / 2, h / 2), float(variant[3:]), 1.0)
        im = cv2.warpAffine(im, m, (w, h), borderMode=cv2.BORDER_REPLICATE)
    elif variant == "mirrored":
        im = im[:, ::-1]
    elif variant == "tight":  # the face fills the photo: the crop box reaches past its edges
        im = im[150:850, 180:720]
    else:
        im = cv2.resize(im, (320, 320), interpolation=cv2.INTER_AREA)
    p = tmp_path / "v.png"
    Image.fromarray(np.ascontiguousarray(im)).save(p)
    f = fit(p)
    check_valid_face(f, face)
    x0, y0, side = f.crop
    v = f.vertices
    assert v[:, 0].min() == pytest.approx(x0) and v[:, 1].max() == pytest.approx(y0 + side - 1)
    if variant == "tight":
        assert x0 < 0 and side > im.shape[1]
    assert np.allclose(load_face(save_face(f, tmp_path / "v.json")).vertices, v, atol=1e-3)
