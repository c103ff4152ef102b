"""The page turns the eyes as the video does: the same FAPs 23-26 drawn by Chromium (app.js
drawEyes, the face document's "eyes") and by Python (ttvs.render.eyes), compared on each eye's
box. Both draw the same iris patch over the same sclera fill, moved by R sin(angle) and clipped by
the same lid lines; they differ in resampling (the page scales the photo-sized patch with the
canvas's bilinear filter, the video area-averages it once and shifts it by 1/8 px), in the clip's
anti-aliasing (Skia's path coverage against the renderer's per-column coverage) and in the page's
half-pixel vertex convention (its lids are drawn there too). Measured on the default face: see
the numbers in the assertions (the tolerances are about 1.5x them)."""

from __future__ import annotations

import numpy as np
import pytest

from .test_browser import CHROMIUM, FLAGS, ROOT, page, server  # noqa: F401

pytestmark = [
    pytest.mark.browser,
    pytest.mark.slow,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian chromium is not installed"),
]

AU_PER_DEG = np.pi / 180 / 1e-5


def gaze(yaw_deg: float, pitch_deg: float, blink: float = 0.0) -> np.ndarray:
    f = np.zeros(68)
    f[22] = f[23] = yaw_deg * AU_PER_DEG
    f[24] = f[25] = pitch_deg * AU_PER_DEG
    f[18] = f[19] = 0.92 * 1024 * blink
    f[20] = f[21] = 0.08 * 1024 * blink
    return f


def test_page_turns_the_eyes_like_the_video(server, page):  # noqa: F811
    from ttvs import face as face_mod
    from ttvs.render import Renderer

    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    assert page.evaluate("window.ttvs.face.irises.length") == 2
    face = face_mod.load_face()
    deform = face_mod.deformer(face)
    crop = tuple(page.evaluate("window.ttvs.face.framings[window.ttvs.framing]"))
    r = Renderer(face, size=512, crop=crop)
    boxes = []
    for m in r.eyes.models:
        c = r.to_output(m.centre_px[None])[0]
        half = 1.6 * m.radius_px * r.scale
        boxes.append(
            (int(c[0] - 1.5 * half), int(c[1] - half), int(c[0] + 1.5 * half), int(c[1] + half))
        )

    def js(vals):
        data = page.evaluate(
            """(vals) => {
                window.ttvs.renderFaps(vals);
                return Array.from(document.getElementById('face').getContext('2d')
                  .getImageData(0, 0, 512, 512).data);
            }""",
            vals.tolist(),
        )
        return np.array(data, np.uint8).reshape(512, 512, 4)[..., :3].astype(float)

    def eyes(img):
        return [img[y0:y1, x0:x1] for x0, y0, x1, y1 in boxes]

    rest_js = eyes(js(np.zeros(68)))
    rest_py = eyes(r.frame(deform(np.zeros(68)), np.zeros(68)).astype(float))
    # the page draws the photo with the canvas's filter, the video with cv2 (area): at rest
    rest_err = [np.abs(a - b).mean() for a, b in zip(rest_js, rest_py, strict=True)]
    assert max(rest_err) < 2.5, rest_err  # measured 1.66, 1.39
    for vals, label in (
        (gaze(8.0, 0.0), "right"),
        (gaze(-8.0, 0.0), "left"),
        (gaze(0.0, 8.0), "down"),
        (gaze(6.0, -5.0), "up-right"),
        (gaze(6.0, 0.0, 0.5), "half blink"),
    ):
        page_eyes = eyes(js(vals))
        py_eyes = eyes(r.frame(deform(vals), vals).astype(float))
        for k, (pg, py, rp, rj, err) in enumerate(
            zip(page_eyes, py_eyes, rest_py, rest_js, rest_err, strict=True)
        ):
            # on the pixels the video changed (the iris's old and new place), the page changed
            # them the same way: its error there is a fraction of the change
            changed = np.abs(py - rp).max(axis=2) > 12
            assert changed.sum() > 40, (label, k, changed.sum())
            change = np.abs(py - rp)[changed].mean()
            same = np.abs(pg - py)[changed].mean()
            assert same < 0.25 * change, (label, k, same, change)  # measured <= 0.17
            # and over the whole eye the page is as close to the video as at rest (measured
            # +-0.1 levels of it with the gaze alone, +0.7 in a half blink: the page's lid is
            # not anti-aliased)
            assert np.abs(pg - py).mean() < err + 1.0, (label, k)
            assert np.abs(pg - rj).mean() > 1.0, (label, k)  # (the page's eye moved)
    # the iris is covered in a full blink on the page too: the gaze changes nothing there
    shut = eyes(js(gaze(0.0, 0.0, 1.0)))
    shut_turned = eyes(js(gaze(8.0, 6.0, 1.0)))
    for a, b in zip(shut, shut_turned, strict=True):
        assert np.abs(a - b).max() <= 2.0
    assert not page.errors, page.errors
