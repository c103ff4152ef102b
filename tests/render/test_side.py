"""The side view drawing: contacts drawn as contacts, the velum and the nasal arrow."""

from __future__ import annotations

import numpy as np

from ttvs.articulation import shape
from ttvs.render.side import SideView, geometry


def test_frame_shape_and_dtype():
    img = SideView(256).frame(shape("a"))
    assert img.shape == (256, 256, 3) and img.dtype == np.uint8


def test_tip_touches_the_ridge_for_d_and_not_for_a():
    """Measured on the drawn contours: d's tip on the alveolar ridge, a's far below it."""
    from ttvs.kernel.sagittal import ROOF, gaps

    tip_d = geometry(shape("d"))["tip"][0]
    ridge = ROOF[np.argmin(np.hypot(*(ROOF - [7.4, 11.6]).T))]  # the ridge's point of the roof
    assert np.hypot(*(tip_d - ridge)) < 1e-9
    tip = 1  # gaps() columns: lip-teeth, tip, blade, dorsum
    assert gaps(shape("d"))[0, tip] == 0.0
    assert gaps(shape("a"))[0, tip] > 8.0


def test_velum_lowers_and_the_arrow_is_drawn_for_nasals():
    up = geometry(shape("b"))["velum"][:, 1].min()
    down = geometry(shape("m"))["velum"][:, 1].min()
    assert down < up - 8.0
    blue = lambda im: int(np.sum((im[..., 2] > 180) & (im[..., 0] < 90)))  # noqa: E731
    assert blue(SideView(256).frame(shape("m"))) > 50
    assert blue(SideView(256).frame(shape("b"))) == 0


def test_lips_closed_draws_no_gap():
    from ttvs.kernel.sagittal import distance

    g = geometry(shape("b"))
    assert np.hypot(*(g["u_low"][0] - g["l_top"][0])) < 1e-9  # the lips' edges meet
    assert distance(g["upper_lip"], g["lower_lip"], closed=True) == 0.0
    open_ = geometry(shape("a"))
    assert distance(open_["upper_lip"], open_["lower_lip"], closed=True) > 10.0


def test_both_view_is_front_and_side_of_the_same_instant():
    from ttvs import pipeline
    from ttvs.render.side import side_frames

    sp = pipeline.speak(pinyin="ma1 ba4", engine="silent")
    anim = pipeline.animate(sp, pipeline.AnimationParams(blink=False, still=True))
    face_model = pipeline.load_face()
    both = list(pipeline.view_frames(anim, face_model, size=128, view="both"))
    front = list(pipeline.frames(anim.track, face_model, size=128))
    side = list(side_frames(anim.articulators.values, 128))
    assert len(both) == anim.track.n_frames
    for k in (0, len(both) // 2, len(both) - 1):
        assert both[k].shape == (128, 256, 3)
        np.testing.assert_array_equal(both[k][:, :128], front[k])
        np.testing.assert_array_equal(both[k][:, 128:], side[k])


def test_side_sheet_and_view_errors(tmp_path):
    import subprocess
    import sys

    ttvs = [sys.executable, "-m", "ttvs.cli"]
    out = tmp_path / "s.png"
    r = subprocess.run([*ttvs, "visemes", "--sheet", str(out), "--text", "山上", "--view", "side"],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 1000
    r = subprocess.run([*ttvs, "visemes", "--view", "side"], capture_output=True, text=True)
    assert r.returncode == 2 and "--text" in r.stderr and "Traceback" not in r.stderr


def test_part_labels_lie_inside_the_picture():
    """The learner's part names (labels=True, sheets of 384 px and up, and the page): each text
    box inside the picture, and no two overlapping."""
    import cv2

    from ttvs.render.side import LABELS

    for size in (384, 512, 768):
        view = SideView(size, labels=True)
        fs, th = size / 1400, max(1, round(size / 600))
        boxes = []
        for text, at, _ in LABELS:
            x, y = view._px(np.array([at]))[0] // 16
            (w, h), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, fs, th)
            assert 0 <= x and x + w <= size and 0 <= y - h and y + base <= size, (size, text)
            boxes.append((x, y - h, x + w, y + base))
        for i, a in enumerate(boxes):
            for b in boxes[i + 1 :]:
                assert a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1], (a, b)
