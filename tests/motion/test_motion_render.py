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
