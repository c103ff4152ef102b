"""Tilted photos deform in the face's own axes: the default photo and mesh rotated by 8 and 15
degrees (an exact ground truth), and a rotated photo fitted with the landmark detector."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from tilted import rotate_face, rotation_on_screen, to_upright_frame

from ttvs.face import REGIONS, deformer, load_face
from ttvs.face.mesh import signed_areas
from ttvs.render import Renderer, opening_area
from ttvs.types import N_FAPS, VISEME_COLUMNS
from ttvs.viseme import load_visemes

DEGREES = [8, 15, -15]


def viseme(vid: str) -> np.ndarray:
    v = np.zeros(N_FAPS)
    v[VISEME_COLUMNS] = load_visemes()[vid]
    return v


@pytest.fixture(scope="module")
def upright():
    f = load_face()
    return f, deformer(f)


@pytest.fixture(scope="module", params=DEGREES)
def tilted(request):
    f = rotate_face(load_face(), request.param)
    return request.param, f, deformer(f)


def angle_deg(v: np.ndarray) -> float:
    """Angle of an image vector from the image's downward vertical, degrees (counter-clockwise
    on screen positive)."""
    return float(np.degrees(np.arctan2(v[0], v[1])))


def test_roll_and_fapu_follow_the_rotation(upright, tilted):
    face, _ = upright
    deg, f, _ = tilted
    # cv2's positive angle turns the photo counter-clockwise on screen: the eye line's angle
    # (image y down) falls by the same amount
    assert np.degrees(f.roll_rad) == pytest.approx(np.degrees(face.roll_rad) - deg, abs=1e-9)
    for k, v in face.fapu.items():
        assert f.fapu[k] == pytest.approx(v, abs=0.01), k  # as measured upright


def test_jaw_opens_along_the_face_vertical(upright, tilted):
    face, d0 = upright
    deg, f, d = tilted
    chin = f.feature_points["2.1"]
    for values in (viseme("F_a"), np.eye(N_FAPS)[2] * 512):
        up = d0(values)[chin] - face.vertices[chin]
        tl = d(values)[chin] - f.vertices[chin]
        # the face's vertical in the tilted photo is the upright one turned by deg
        expect = angle_deg(up) + deg
        assert angle_deg(tl) == pytest.approx(expect, abs=2.0)  # measured: < 1e-6 degrees
        assert np.hypot(*tl) == pytest.approx(np.hypot(*up), rel=1e-3)


def test_the_whole_mouth_deforms_as_the_upright_one_turned(upright, tilted):
    """Every vertex but the lids (which close along the fit's image columns) moves like the
    upright face's, rotated; the triangles stay valid."""
    face, d0 = upright
    deg, f, d = tilted
    m = rotation_on_screen(face, deg)[:, :2]
    eye = np.asarray(f.regions) == REGIONS["eye"]
    for vid in ("F_a", "F_u", "F_i", "I_bpm", "I_f"):
        values = viseme(vid)
        want = (d0(values) - face.vertices) @ m.T
        got = d(values) - f.vertices
        err = np.hypot(*(got - want)[~eye].T)
        assert err.max() < 0.01 * f.fapu["MNS0"], vid  # px; measured ~1e-4 (FAPU rounding)
        assert (signed_areas(d(values), f.triangles) > -1e-9).all(), vid
    blink = np.zeros(N_FAPS)
    blink[18:20] = 1024
    assert (signed_areas(d(blink), f.triangles) > -1e-9).all()


def test_same_opening_as_upright(upright, tilted):
    face, d0 = upright
    deg, f, d = tilted
    r0, r = Renderer(face, size=512), Renderer(f, size=512)
    for vid in ("F_a", "F_e", "F_o"):
        values = viseme(vid)
        v0, v = r0.to_output(d0(values)), r.to_output(d(values))
        a0 = opening_area(v0[r0.mouth.lips.upper], v0[r0.mouth.lips.lower])
        a = opening_area(v[r.mouth.lips.upper], v[r.mouth.lips.lower])
        assert a0 > 100 and a == pytest.approx(a0, rel=0.01), vid


def teeth_angle_deg(r: Renderer, vertices: np.ndarray, values: np.ndarray) -> float:
    """Direction of the bright band of teeth in the rendered opening, degrees from image x.

    The interior's pixels are those the mouth drawing changed; the teeth are the brightest of
    them; the angle is the principal axis of their positions (the band is much wider than high).
    """
    img = r.frame(vertices, values).astype(float)
    v = r.to_output(vertices)
    bare = r.image.copy()
    r._warper.warp(v, bare, r.moving_triangles(vertices))
    r.eyes.draw(bare, v, values)
    changed = np.abs(img - bare).sum(axis=2) > 30
    lum = img @ [0.299, 0.587, 0.114]
    lo, hi = np.percentile(lum[changed], [10, 98])
    teeth = (changed & (lum > lo + 0.6 * (hi - lo))).astype(np.uint8)
    # the upper teeth: the largest bright blob (the lower teeth show only a sliver)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(teeth, connectivity=8)
    ys, xs = np.nonzero(labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA])))
    assert xs.size > 100
    pts = np.stack([xs, ys], axis=1) - (xs.mean(), ys.mean())
    w, vec = np.linalg.eigh(pts.T @ pts)
    major = vec[:, np.argmax(w)]
    major = major if major[0] > 0 else -major
    assert w.max() > 6 * w.min()  # a band, well defined
    return float(np.degrees(np.arctan2(major[1], major[0])))


def test_teeth_stay_parallel_to_the_eye_line(upright, tilted):
    face, d0 = upright
    deg, f, d = tilted
    values = viseme("F_a")
    r0, r = Renderer(face, size=512), Renderer(f, size=512)
    a0 = teeth_angle_deg(r0, d0(values), values)
    a = teeth_angle_deg(r, d(values), values)
    assert abs(a0) < 2.0
    eye_line = np.degrees(f.roll_rad)
    assert a == pytest.approx(eye_line, abs=2.0)  # image axes would give ~0


def opening_difference(face, d0, deg, values) -> float:
    """Mean |difference| (0-255) over the upright opening between the upright render and the
    tilted face's render turned back upright."""
    r0 = Renderer(face, size=512)
    v0 = d0(values)
    img0 = r0.frame(v0, values)
    bare = r0.neutral_frame()
    r0._warper.warp(r0.to_output(v0), bare, r0.moving_triangles(v0))
    inside = np.abs(img0.astype(int) - bare).sum(axis=2) > 30
    f = rotate_face(face, deg)
    d = deformer(f)
    r = Renderer(f, size=512)
    back = to_upright_frame(r.frame(d(values), values), face, deg, r0, r)
    return float(np.abs(back.astype(int) - img0)[inside].mean())


def test_tilted_mouth_is_the_upright_mouth_turned(upright, monkeypatch):
    """Turned back upright, the tilted face's open mouth (lips, teeth, tongue, cavity) matches
    the upright render up to resampling; an interior drawn in image axes (sheared teeth) does
    not."""
    import ttvs.render.renderer as renderer_mod

    face, d0 = upright
    values = viseme("F_a")
    diff = {deg: opening_difference(face, d0, deg, values) for deg in (8, 15)}
    # measured 2.72 and 2.95 (resampling); 2.33 and 2.34 before the teeth were lit by the
    # mouth's light (1.42 x brighter on this photo: the resampling error grows with contrast)
    assert max(diff.values()) < 3.3
    monkeypatch.setattr(renderer_mod, "UPRIGHT_ROLL_RAD", 10.0)  # the old image-axes interior
    sheared = opening_difference(face, d0, 15, values)
    assert sheared > 1.35 * diff[15]  # measured 4.28 (5.18 with the dimmer teeth)


def test_interior_stays_inside_the_opening_on_a_tilted_face(tilted):
    """Outside the (dilated) opening the frame is the warped photo (and the irises drawn over it,
    ttvs.render.eyes), bit for bit."""
    deg, f, d = tilted
    values = viseme("F_a")
    r = Renderer(f, size=512)
    vertices = d(values)
    img = r.frame(vertices, values)
    v = r.to_output(vertices)
    bare = r.image.copy()
    r._warper.warp(v, bare, r.moving_triangles(vertices))
    r.eyes.draw(bare, v, values)
    ring = np.concatenate([v[r.mouth.lips.upper], v[r.mouth.lips.lower][::-1]])
    mask = np.zeros((512, 512), np.uint8)
    cv2.fillPoly(mask, [np.round(ring * 16).astype(np.int32)], 1, shift=4)
    mask = cv2.dilate(mask, np.ones((5, 5), np.uint8)).astype(bool)
    np.testing.assert_array_equal(img[~mask], bare[~mask])
    assert (np.abs(img.astype(int) - bare)[mask].sum(axis=1) > 30).sum() > 500


@pytest.mark.slow
def test_tilted_photo_fitted_by_the_detector_opens_along_its_vertical(shared, tmp_path):
    pytest.importorskip("mediapipe")
    from PIL import Image

    from ttvs.face import fit

    man = shared / "faces" / "man-047.jpg"
    im = np.asarray(Image.open(man).convert("RGB"))
    h, w = im.shape[:2]
    f0 = fit(man)
    d0 = deformer(f0)
    values = viseme("F_a")
    chin = f0.feature_points["2.1"]
    up = d0(values)[chin] - f0.vertices[chin]
    for deg in (8, 15):
        m = cv2.getRotationMatrix2D((w / 2, h / 2), float(deg), 1.0)
        rot = cv2.warpAffine(im, m, (w, h), borderMode=cv2.BORDER_REPLICATE)
        p = tmp_path / f"rot{deg}.png"
        Image.fromarray(rot).save(p)
        f = fit(p)
        # the detector sees the roll
        assert np.degrees(f.roll_rad) == pytest.approx(np.degrees(f0.roll_rad) - deg, abs=1.5)
        d = deformer(f)
        tl = d(values)[chin] - f.vertices[chin]
        assert angle_deg(tl) == pytest.approx(angle_deg(up) + deg, abs=2.0)
        assert np.hypot(*tl) == pytest.approx(np.hypot(*up), rel=0.05)
        assert f.fapu["MW0"] == pytest.approx(f0.fapu["MW0"], rel=0.03)
        assert (signed_areas(d(values), f.triangles) > -1e-9).all()
