"""The page turns the head as the video does: the same FAPs 48-50 drawn by Chromium (app.js
turnHead, the face document's head rig) and by Python (ttvs.render with the same rig), compared
on the face (eyes to chin). The page draws the mesh's triangles with per-vertex weights where the
renderer interpolates the rig's grid; on the face itself (weight 1) both are the same rotation
and depth shift, so they must agree to within the warp's resampling (measured on the default face
at 2-4 degrees: MAE 1.05-1.16 levels, against 13-20 levels between the turned and the unturned
face)."""

from __future__ import annotations

import numpy as np
import pytest

from .test_browser import CHROMIUM, FLAGS, ROOT, page, server  # noqa: F401

pytestmark = [
    pytest.mark.browser,
    pytest.mark.slow,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian chromium is not installed"),
]


def test_page_turns_the_head_like_the_video(server, page):  # noqa: F811
    from ttvs import face as face_mod
    from ttvs import motion
    from ttvs.render import Renderer

    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    assert page.evaluate("!!(window.ttvs.face.head && window.ttvs.face.head.weights)")
    face = face_mod.load_face()
    deform = face_mod.deformer(face)
    crop = tuple(page.evaluate("window.ttvs.face.framings[window.ttvs.framing]"))
    r = Renderer(face, size=512, crop=crop, head=face_mod.head_rig(face))
    fp = face.feature_points
    pts = r.to_output(face.vertices[[fp[k] for k in ("3.5", "3.6", "2.1")]])
    x0, x1 = int(pts[:, 0].min()) - 10, int(pts[:, 0].max()) + 10
    y0, y1 = int(pts[:, 1].min()) - 10, int(pts[:, 1].max())

    def js(vals):
        data = page.evaluate(
            """([vals, x, y, w, h]) => {
                window.ttvs.renderFaps(vals);
                return Array.from(document.getElementById('face').getContext('2d')
                  .getImageData(x, y, w, h).data);
            }""",
            [vals.tolist(), x0, y0, x1 - x0, y1 - y0],
        )
        return np.array(data, np.uint8).reshape(y1 - y0, x1 - x0, 4)[..., :3].astype(float)

    flat = js(np.zeros(68))
    for angles in ((3.0, 0.0, 0.0), (0.0, 4.0, 0.0), (0.0, 0.0, 3.0), (-2.0, -3.0, 2.0)):
        f = np.zeros(68)
        f[47:50] = np.array(angles) * motion.AU_PER_DEG
        page_img = js(f)
        py = r.frame(deform(f), f)[y0:y1, x0:x1].astype(float)
        moved = np.abs(page_img - flat).mean()
        same = np.abs(page_img - py).mean()
        assert moved > 8.0, (angles, moved)
        assert same < 0.4 * moved and same < 6.0, (angles, same, moved)
