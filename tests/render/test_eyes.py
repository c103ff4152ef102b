"""Eyeballs (issue 14, item 3): the iris disc turns with the gaze inside the eye, under the lids.

Measured on the default face, on man-047 from its hand-placed points, on both photos fitted by
the landmark detector, and on a synthetic photo whose iris is a known disc: the iris is found
where it is, the rest frame keeps the photo's eyes, the disc moves by R sin(angle) the right way,
it never leaves the eye opening over a paragraph with motion, and a closed lid covers it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from ttvs import face as face_mod
from ttvs import pipeline
from ttvs.face.mesh import signed_areas
from ttvs.render.eyes import EyeLayer, eye_models, eye_params
from ttvs.render.renderer import Renderer
from ttvs.types import N_FAPS

POINTS = Path(__file__).resolve().parents[1] / "data" / "face" / "man-047-points.json"
AU_PER_DEG = np.pi / 180 / 1e-5
TEXT = (
    "今天天气很好，我们去公园散步吧。你觉得怎么样？[joy]我觉得这个主意非常好！[/joy]"
    "明天下午三点，我们在学校门口见面。"
)


def gaze(yaw_deg: float = 0.0, pitch_deg: float = 0.0, blink: float = 0.0) -> np.ndarray:
    f = np.zeros(N_FAPS)
    f[22] = f[23] = yaw_deg * AU_PER_DEG
    f[24] = f[25] = pitch_deg * AU_PER_DEG
    f[18] = f[19] = 0.92 * 1024 * blink
    f[20] = f[21] = 0.08 * 1024 * blink
    return f


@pytest.fixture(scope="module", params=["default", "man-047", "fit:woman-001", "fit:man-047"])
def face(request, shared):
    name = request.param
    if name == "default":
        return face_mod.load_face()
    if name == "man-047":
        return face_mod.fit(shared / "faces" / "man-047.jpg", points=POINTS)
    if not face_mod.have_detector():
        pytest.skip("the landmark detector (mediapipe) is not installed")
    return face_mod.fit(shared / "faces" / f"{name[4:]}.jpg")


def opening_mask(r: Renderer, v_out: np.ndarray, shape, grow_px: float = 1.0) -> np.ndarray:
    """Pixels whose centre is inside an eye's current opening (upper lid .. lower lid), grown.

    The lower lid is the mesh's, lowered where the photo's iris was measured below it
    (``EyeModel.lower_ext_px``, at most 0.2 iris radii).
    """
    face = r.face
    h, w = shape
    ys, xs = np.mgrid[0:h, 0:w].astype(float)
    mask = np.zeros((h, w), dtype=bool)
    ext = {m.side: np.asarray(m.lower_ext_px) * r.scale for m in r.eyes.models}
    for side in ("r", "l"):
        up = v_out[list(face.contours[f"eye_{side}_upper"])]
        lo = v_out[list(face.contours[f"eye_{side}_lower"])]
        up, lo = up[np.argsort(up[:, 0])], lo[np.argsort(lo[:, 0])]
        lo[:, 1] += ext.get(side, 0.0)
        x0, x1 = up[0, 0], up[-1, 0]
        top = np.interp(xs, up[:, 0], up[:, 1]) - grow_px
        bot = np.interp(xs, lo[:, 0], lo[:, 1]) + grow_px
        mask |= (xs >= x0 - grow_px) & (xs <= x1 + grow_px) & (ys >= top) & (ys <= bot)
    return mask


def drawn_by_eyes(r: Renderer, vertices: np.ndarray, values: np.ndarray):
    """The frame and the pixels the eye layer changed in it."""
    changed = np.zeros((r.size, r.size), dtype=bool)
    draw = r.eyes.draw

    def spy(out, *args, **kwargs):
        before = out.copy()
        draw(out, *args, **kwargs)
        changed[:] |= (out != before).any(axis=2)

    r.eyes.draw = spy
    try:
        img = r.frame(vertices, values)
    finally:
        r.eyes.draw = draw
    return img, changed


def test_both_irises_are_found(face):
    models = eye_models(face)
    assert [m.side for m in models] == ["r", "l"]
    guess = eye_params()["iris_radius_irisd"] * face.fapu["IRISD0"]
    (a, b) = models
    assert a.radius_px == b.radius_px  # one iris size per face
    # an iris is wider than the lid gap (IRISD0): 11.7 mm against ~10 mm
    assert 0.5 * face.fapu["IRISD0"] <= a.radius_px <= 0.85 * face.fapu["IRISD0"]
    for m in models:
        off = m.centre_px - np.asarray(face.vertices[m.pupil])
        assert off[1] == 0 and abs(off[0]) <= 0.35 * guess


def test_a_known_disc_is_measured_and_turned_exactly():
    """A synthetic photo: white eye openings, a grey iris disc of known centre and radius at each
    pupil. The measured disc is the painted one; turned by 8 degrees its centroid moves by
    R sin(8 deg) (R = 0.19 ES0) to the image right (the face's left: FAP 23/24 positive), to a
    tenth of a pixel."""
    f = face_mod.load_face()
    img = np.full_like(f.image, 200)
    v = np.asarray(f.vertices)
    ys, xs = np.mgrid[0 : img.shape[0], 0 : img.shape[1]].astype(float)
    radius = 0.4 * f.fapu["IRISD0"]  # (inside the opening: no lid clips it)
    for side in ("r", "l"):
        up = v[list(f.contours[f"eye_{side}_upper"])]
        lo = v[list(f.contours[f"eye_{side}_lower"])]
        up, lo = up[np.argsort(up[:, 0])], lo[np.argsort(lo[:, 0])]
        inside = (
            (xs >= up[0, 0])
            & (xs <= up[-1, 0])
            & (ys >= np.interp(xs, up[:, 0], up[:, 1]) - 3)
            & (ys <= np.interp(xs, lo[:, 0], lo[:, 1]) + 3)
        )
        img[inside] = 250
        c = v[f.contours[f"eye_{side}_pupil"][0]]
        disc = np.clip(radius + 0.5 - np.hypot(xs - c[0], ys - c[1]), 0, 1)
        img[:] = np.where(
            inside[..., None], img * (1 - disc[..., None]) + 60 * disc[..., None], img
        )
    syn = dataclasses.replace(f, image=img.astype(np.uint8))
    models = eye_models(syn)
    for m in models:
        c = v[m.pupil]
        assert abs(m.radius_px - radius) < 0.6, (m.radius_px, radius)
        assert np.hypot(*(m.centre_px - c)) < 0.6
    r = Renderer(syn, size=512)
    d = face_mod.deformer(syn)

    def centroids(frame):
        dark = np.clip(200.0 - frame[..., 0].astype(float), 0, None)  # iris only
        out = []
        for m in models:
            c = r.to_output(m.centre_px[None])[0]
            x0, x1 = int(c[0] - 60), int(c[0] + 60)
            y0, y1 = int(c[1] - 30), int(c[1] + 30)
            w = dark[y0:y1, x0:x1]
            out.append((w * np.arange(x0, x1)[None, :]).sum() / w.sum())
        return np.array(out)

    rest = centroids(r.frame(d(np.zeros(N_FAPS)), np.zeros(N_FAPS)))
    vals = gaze(8.0)
    moved = centroids(r.frame(d(vals), vals))
    expected = 0.19 * f.fapu["ES0"] * np.sin(np.radians(8.0)) * r.scale
    np.testing.assert_allclose(moved - rest, expected, atol=0.1)


def test_the_rest_frame_keeps_the_photos_eyes(face):
    r = Renderer(face, size=512)
    photo = r._crop_image(face.image, *r.crop)
    rest = r.neutral_frame()
    for m in r.eyes.models:
        c = r.to_output(m.centre_px[None])[0]
        half = int(2.0 * m.radius_px * r.scale)
        box = np.s_[int(c[1]) - half : int(c[1]) + half, int(c[0]) - half : int(c[0]) + half]
        err = np.abs(rest[box].astype(float) - photo[box])
        # only the iris's anti-aliased rim is redrawn over the sclera filled in behind it
        assert err.mean() < 1.5, err.mean()
        assert np.percentile(err, 99) < 30, np.percentile(err, 99)


@pytest.mark.parametrize("yaw, pitch", [(8, 0), (-8, 0), (0, 8), (0, -6), (6, 5)])
def test_the_iris_stays_in_the_opening(face, yaw, pitch):
    r = Renderer(face, size=512)
    d = face_mod.deformer(face)
    vals = gaze(yaw, pitch)
    v = d(vals)
    img, changed = drawn_by_eyes(r, v, vals)
    assert changed.sum() > 50  # something was drawn
    assert not (changed & ~opening_mask(r, r.to_output(v), changed.shape)).any()
    # and elsewhere the frame is the photo without its irises (the gaze moves no vertex)
    assert (img[~changed] == r.image[~changed]).all()


def test_a_closed_lid_covers_the_iris(face):
    r = Renderer(face, size=512)
    d = face_mod.deformer(face)
    shut = gaze(blink=1.0)
    looking = gaze(8.0, 6.0, blink=1.0)
    a, b = r.frame(d(shut), shut), r.frame(d(looking), looking)
    assert np.abs(a.astype(int) - b).max() <= 2  # the gaze shows nowhere


def test_a_fitted_face_speaks_a_paragraph_with_its_eyes_in_place(face):
    """A paragraph with motion (nods, gaze shifts, blinks, joy) on the face at 256 px: at every
    frame the iris is drawn only inside the current eye opening, no triangle of the mesh is
    degenerate or folded, and at the blink peaks the lids hide most of the iris."""
    sp = pipeline.speak(TEXT, engine="silent")
    anim = pipeline.animate(sp)
    vals = anim.track.values
    assert np.abs(vals[:, 22:26]).max() > 2 * AU_PER_DEG  # the gaze moves
    closure = vals[:, 18] + vals[:, 20]
    assert closure.max() > 800  # a blink
    d = face_mod.deformer(face)
    r = Renderer(face, size=256, head=face_mod.head_rig(face))
    visible = []
    for k, f in enumerate(vals):
        v = d(f)
        _, changed = drawn_by_eyes(r, v, f)
        v_fin = r._head.vertex_shift(r.to_output(v), f[47:50]) + r.to_output(v)
        assert not (changed & ~opening_mask(r, v_fin, changed.shape, 1.5)).any(), k
        area = signed_areas(v, face.triangles)
        assert area.min() > 0.05, (k, area.min())  # photo px^2
        visible.append(changed.sum())
    visible = np.array(visible)
    open_eyes = np.median(visible[closure < 10])
    peaks = visible[closure >= 0.95 * closure.max()]
    # the peak closures are 0.85-1.0 of a full blink: at most a sliver of the iris shows
    assert peaks.max() < 0.25 * open_eyes, (peaks, open_eyes)


def test_without_eyes_in_the_mesh_nothing_is_drawn():
    f = face_mod.load_face()
    bare = dataclasses.replace(
        f, contours={k: v for k, v in f.contours.items() if not k.endswith("_pupil")}
    )
    layer = EyeLayer(bare, 1.0)
    assert layer.models == ()
    out = np.zeros((8, 8, 3), np.uint8)
    layer.draw(out, np.asarray(f.vertices), gaze(8.0))
    assert not out.any()
