"""The head turn on the picture: the frame moves, the torso and background stay, nothing tears."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from ttvs import face, motion, pipeline, render
from ttvs.kernel.headpose import displacement

TEXT = (
    "今天天气很好，我们去公园散步吧。你觉得怎么样？[joy]我觉得这个主意非常好！[/joy]"
    "明天下午三点，我们在学校门口见面，然后一起坐车去博物馆。"
)


@pytest.fixture(scope="module")
def default_face():
    return face.load_face()


@pytest.fixture(scope="module")
def man_face(shared, tmp_path_factory):
    from pathlib import Path

    points = Path(__file__).resolve().parents[1] / "data" / "face" / "man-047-points.json"
    out = tmp_path_factory.mktemp("man") / "man.json"
    return pipeline.fit_face(shared / "faces" / "man-047.jpg", out, points=points)


def _grey(img):
    return cv2.cvtColor(img, cv2.COLOR_RGB2GRAY).astype(np.int16)


@pytest.mark.parametrize("which", ["default_face", "man_face"])
def test_a_quarter_of_the_picture_moves_during_a_paragraph(which, request):
    f = request.getfixturevalue(which)
    sp = pipeline.speak(TEXT, engine="silent")
    anim = pipeline.animate(sp)
    changed = []
    g0 = None
    for img in pipeline.frames(anim.track, f, size=512):
        g = _grey(img)
        g0 = g if g0 is None else g0
        changed.append((np.abs(g - g0) > 12).mean())
    # the issue: 4 % of the pixels change today; a living face moves at least a quarter of them
    assert max(changed) >= 0.25, max(changed)


def test_still_frames_are_todays(default_face):
    sp = pipeline.speak("你好，世界。", engine="silent")
    anim = pipeline.animate(sp, pipeline.AnimationParams(still=True))
    d = face.deformer(default_face)
    plain = render.Renderer(default_face, size=256, crop=None)
    for img, v in zip(
        pipeline.frames(anim.track, default_face, size=256), anim.track.values, strict=True
    ):
        np.testing.assert_array_equal(img, plain.frame(d(v), v))


def test_torso_and_background_stay_and_no_hole_opens(default_face):
    d = face.deformer(default_face)
    rig = face.head_rig(default_face)
    r = render.Renderer(default_face, size=256, head=rig)
    base = r.frame(d(np.zeros(68)), np.zeros(68))
    v = np.zeros(68)
    v[47:50] = np.array([4.0, -5.0, 4.0]) * motion.AU_PER_DEG
    img = r.frame(d(v), v)
    diff = np.abs(img.astype(int) - base).max(axis=2)
    assert (diff > 30).mean() > 0.1  # the head moved
    assert diff[-8:].max() < 30  # the torso at the bottom of the portrait stays still
    # no hole: every pixel is a resample of the photo (no black or undefined pixels appear)
    assert img.min(axis=2).min() >= base.min(axis=2).min() - 2


def test_roll_is_exact_and_lips_move_together(default_face):
    rig = face.head_rig(default_face)
    fp = default_face.feature_points
    v = np.asarray(default_face.vertices)
    roll = 0.05
    angles = np.array([0.0, 0.0, roll / 1e-5])
    i = fp["2.1"]
    shift = displacement(v, rig.weights, rig.depth_px, rig.pivot, rig.axes, angles)
    # a vertex of weight 1 turns exactly by the roll about the pivot
    rel = v[fp["9.15"]] - rig.pivot
    c, s = np.cos(-roll), np.sin(-roll)
    want = np.array([c * rel[0] - s * rel[1], s * rel[0] + c * rel[1]]) - rel
    assert rig.weights[fp["9.15"]] == 1.0
    np.testing.assert_allclose(shift[fp["9.15"]], want, atol=1e-9)
    # the two lips move alike: a closure stays closed whatever the head does
    angles = np.array([5.0, 5.0, 5.0]) * motion.AU_PER_DEG
    shift = displacement(v, rig.weights, rig.depth_px, rig.pivot, rig.axes, angles)
    assert np.hypot(*(shift[fp["2.2"]] - shift[fp["2.3"]])) < 0.05 * default_face.fapu["MNS0"]
    assert rig.weights[i] == 1.0 and rig.weights.min() == 0.0


def test_face_dict_carries_the_head_rig(default_face):
    d = pipeline.face_dict(default_face)
    assert len(d["head"]["weights"]) == len(default_face.vertices)
    assert len(d["head"]["depth_px"]) == len(default_face.vertices)


@pytest.mark.parametrize("which", ["default_face", "man_face"])
def test_the_background_beside_the_head_stays_still(which, request, monkeypatch):
    """A roll turns the head (hair included) but not the background beside it (face/head.py's
    silhouette). Measured on the rendered portrait at a 3 degree roll: the share of the frame's
    background (outside the head's silhouette and its soft band) that changes."""
    from ttvs.face import head as head_mod

    f = request.getfixturevalue(which)
    d = face.deformer(f)
    sil = head_mod.silhouette(f)
    assert sil is not None
    mask, scale = sil
    # the segmented head: the face and the hair's middle above it, not the photo's corners
    fp = f.feature_points
    v = np.asarray(f.vertices)
    for label in ("9.3", "2.1", "11.1"):
        x, y = np.round((v[fp[label]] + 0.5) * scale - 0.5).astype(int)
        assert mask[y, x] > 0.99
    assert mask[0, 0] == mask[-1, -1] == mask[0, -1] == 0.0
    roll = np.zeros(68)
    roll[49] = 3.0 * motion.AU_PER_DEG

    def changed(rig):
        r = render.Renderer(f, size=256, head=rig, framing="photo")  # all of the photo
        base = _grey(r.frame(d(np.zeros(68)), np.zeros(68)))
        img = _grey(r.frame(d(roll), roll))
        # background: far from the head (beyond 2 bands: the band is blurred) above the chin
        x0, y0, cs = r.crop
        ys, xs = np.mgrid[0:256, 0:256]
        px = ((xs + 0.5) / r.scale - 0.5 + x0, (ys + 0.5) / r.scale - 0.5 + y0)
        qx = np.clip(np.round((px[0] + 0.5) * scale - 0.5).astype(int), 0, mask.shape[1] - 1)
        qy = np.clip(np.round((px[1] + 0.5) * scale - 0.5).astype(int), 0, mask.shape[0] - 1)
        head = (mask > 0.999).astype(np.uint8)
        half = float(np.mean(head_mod._ellipse(f)[1])) * scale
        far = cv2.distanceTransform(1 - head, cv2.DIST_L2, 5) > 2 * head_mod.SILHOUETTE_BAND * half
        # ... and near it: inside the head ellipse's reach, which the roll used to turn
        r_ell = head_mod._ellipse_radius(f, np.stack([px[0].ravel(), px[1].ravel()], 1))
        near = r_ell.reshape(256, 256) < head_mod.HEAD_SCALE + head_mod.FADE
        bg = far[qy, qx] & near & (px[1] < v[fp["2.1"], 1])
        assert bg.mean() > 0.02
        moved = np.abs(img - base) > 6
        face_px = np.hypot(px[0] - v[fp["9.3"], 0], px[1] - v[fp["9.3"], 1]) < 80
        return moved[bg].mean(), moved[face_px].mean()

    bg_now, face_now = changed(face.head_rig(f))
    monkeypatch.setattr(head_mod, "_silhouette_at", lambda f_, p: np.ones(len(p)))
    bg_before, _ = changed(face.head_rig(f))
    assert face_now > 0.2  # the face turned
    # measured: 7.1 % (default: a blurred sky) / 9.0 % (man-047) of those background pixels
    # changed by more than 6 grey levels before, 0.10 % / 0 now
    assert bg_before > 0.04
    assert bg_now < 0.005, (bg_now, bg_before)
