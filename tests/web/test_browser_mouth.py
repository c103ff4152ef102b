"""The page's mouth is the renderer's mouth: the same FAP frames drawn by Chromium (app.js
drawMouth) and by Python (ttvs.render), compared on the mouth box (issue 8 item 8).

Both sides get the same data: the face document's ``mouth`` (data/render/mouth.toml, the face's
sampled sclera and lip colours, the inner-lip vertex chains), and app.js evaluates the same
formulas per pixel as :meth:`ttvs.render.mouth.MouthModel.shade`, with the same coverage. What
may still differ, and sets the tolerances: the photo reaches the page as a JPEG (quality 92,
~1-2 levels), the lips and skin around the opening are warped by canvas ``drawImage`` with
per-triangle clips rather than by ``cv2.remap`` (bilinear sampling at other sub-pixel positions
and 0.7 px seam overlaps), and JS computes in float64 where numpy uses float32. Measured on the
default face (F_a ... I_zcs, and 'da': I_dtn's tongue tip in an open context): inside the
opening (the interior only, eroded by 1 px) mean absolute RGB difference 0.00-0.05 levels, 99 %
of pixels within 1; over the whole box (lips and skin, warped) 1.1-1.8 levels, SSIM of the luma
0.996-0.999. The tolerances leave room for a
rounding flip or another Chromium's image decoder, not for a different model: inside <= 1 level
on average with 99 % within 4, the box <= 4 on average, SSIM >= 0.97 (the old page's gradients
and strokes differed from the renderer by tens of levels inside the opening).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from .test_browser import CHROMIUM, FLAGS, ROOT, page, server  # noqa: F401

pytestmark = [
    pytest.mark.browser,
    pytest.mark.slow,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian chromium is not installed"),
]

VISEMES = ("F_a", "F_ai", "F_i", "F_u", "F_o", "I_dtn", "I_zcs", "I_bpm", "da")
TONGUE_COLUMNS = [43, 44, 45, 46]  # FAPs 44-47


def _ssim(a: np.ndarray, b: np.ndarray) -> float:
    """Global SSIM of two luma images (one window: the whole box)."""
    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2
    ma, mb = a.mean(), b.mean()
    va, vb = a.var(), b.var()
    cov = ((a - ma) * (b - mb)).mean()
    return float((2 * ma * mb + c1) * (2 * cov + c2) / ((ma**2 + mb**2 + c1) * (va + vb + c2)))


def _compare(pg, face, png_name):
    """Render every frame of VISEMES on ``face`` in the page and in Python; stats per frame."""
    from ttvs import face as face_mod
    from ttvs.render import Renderer
    from ttvs.types import VISEME_COLUMNS
    from ttvs.viseme import load_visemes

    deform = face_mod.deformer(face)
    # the page draws the square of its framing (portrait by default) on its 512 px canvas
    crop = tuple(pg.evaluate("window.ttvs.face.framings[window.ttvs.framing]"))
    assert pg.evaluate("window.ttvs.framing") == "portrait"
    scale = pg.evaluate("window.ttvs.scale")
    assert scale == pytest.approx(512 / crop[2])
    r = Renderer(face, size=512, crop=crop)
    lips = r.mouth.lips
    table = load_visemes()
    cells, stats = [], {}
    for name in VISEMES:
        f = np.zeros(68)
        if name == "da":  # I_dtn's raised tongue tip, jaw and lips halfway to F_a (visible)
            c, a = np.zeros(68), np.zeros(68)
            c[VISEME_COLUMNS], a[VISEME_COLUMNS] = table["I_dtn"], table["F_a"]
            f = 0.5 * (c + a)
            f[TONGUE_COLUMNS] = c[TONGUE_COLUMNS]
        else:
            f[VISEME_COLUMNS] = table[name]
        py = r.frame(deform(f), f)
        v = r.to_output(deform(f))
        up, lo = v[lips.upper], v[lips.lower]
        pts = np.concatenate([up, lo[::-1]])
        x0, y0 = (np.floor(pts.min(0)) - [6, 8]).astype(int)
        x1, y1 = (np.ceil(pts.max(0)) + [7, 9]).astype(int)
        data = pg.evaluate(
            """([vals, x, y, w, h]) => {
                window.ttvs.renderFaps(vals);
                const d = document.getElementById('face').getContext('2d')
                  .getImageData(x, y, w, h).data;
                return Array.from(d);
            }""",
            [f.tolist(), int(x0), int(y0), int(x1 - x0), int(y1 - y0)],
        )
        js = np.array(data, np.uint8).reshape(y1 - y0, x1 - x0, 4)[..., :3]
        pyb = py[y0:y1, x0:x1]
        mask = np.zeros(js.shape[:2], np.uint8)
        cv2.fillPoly(mask, [np.round((pts - [x0, y0]) * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
        inner = cv2.erode(mask, np.ones((3, 3), np.uint8)) > 0
        diff = np.abs(js.astype(float) - pyb.astype(float))
        luma = [0.299, 0.587, 0.114]
        stats[name] = dict(
            box_mae=diff.mean(),
            ssim=_ssim(js.astype(float) @ luma, pyb.astype(float) @ luma),
            inner_mae=diff[inner].mean() if inner.any() else 0.0,
            inner_p99=np.percentile(diff[inner].max(axis=1), 99) if inner.any() else 0.0,
            n_inner=int(inner.sum()),
        )
        z = 4
        pair = np.hstack([pyb, np.zeros((pyb.shape[0], 2, 3), np.uint8), js])
        cells.append(cv2.resize(pair, None, fx=z, fy=z, interpolation=cv2.INTER_NEAREST))
    out = ROOT / "out"
    out.mkdir(exist_ok=True)
    width = max(c.shape[1] for c in cells)
    sheet = np.vstack([np.pad(c, ((0, 4), (0, width - c.shape[1]), (0, 0))) for c in cells])
    cv2.imwrite(str(out / png_name), sheet[:, :, ::-1])
    print({k: {a: round(float(b), 3) for a, b in v.items()} for k, v in stats.items()})
    return stats


def test_page_draws_the_renderers_mouth(server, page):  # noqa: F811
    from ttvs import face as face_mod

    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    assert page.evaluate("window.ttvs.face.mouth && window.ttvs.face.mouth.face") is not None
    stats = _compare(page, face_mod.load_face(), "web-mouth-python-vs-chromium.png")
    for name, s in stats.items():
        if name == "I_bpm":
            assert s["n_inner"] == 0  # closed: nothing drawn on either side
        else:
            assert s["n_inner"] > 20, name
            assert s["inner_mae"] <= 1.0, (name, s)
            assert s["inner_p99"] <= 4.0, (name, s)
        assert s["box_mae"] <= 4.0, (name, s)
        assert s["ssim"] >= 0.97, (name, s)
    assert not page.errors, page.errors


TILT_DEG = 10.0


@pytest.fixture
def tilted_fitter(monkeypatch):
    """An 'uploaded' photo is the default face turned by TILT_DEG (photo and mesh together):
    the page then draws a tilted face, whose interior both sides draw upright in the face's
    axes and turn back (Renderer._draw_mouth_upright, app.js drawMouth)."""
    import sys

    from ttvs import face as face_mod
    from ttvs import pipeline

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "render"))
    from tilted import rotate_face

    face = rotate_face(face_mod.load_face(), TILT_DEG)

    def fit(photo, output, **kw):
        Path(output).write_text("{}")
        return face

    monkeypatch.setattr(pipeline, "fit_face", fit)
    return face


@pytest.mark.parametrize("server", [{"fit_available": True}], indirect=True)
def test_page_draws_the_renderers_mouth_on_a_tilted_face(tilted_fitter, server, page, tmp_path):  # noqa: F811
    """Both sides resample the interior twice (into the upright patch and back), with bilinear
    filters of their own (cv2 vs Skia). Measured: inside the opening mean 0.03-0.36 levels, 99 %
    within 1-7.4; the box 1.0-1.8, SSIM >= 0.997. Tolerances: inside <= 1.5 on average, 99 %
    within 16; the box <= 4; SSIM >= 0.97."""
    photo = tmp_path / "me.png"
    cv2.imwrite(str(photo), np.full((64, 48, 3), 150, np.uint8))
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    page.set_input_files("#photo", str(photo))
    page.wait_for_function(
        "window.ttvs.face && window.ttvs.face.id !== 'default' || window.ttvs.error", timeout=30000
    )
    assert page.evaluate("window.ttvs.error") is None
    stats = _compare(page, tilted_fitter, "web-mouth-python-vs-chromium-tilted.png")
    for name, s in stats.items():
        if name == "I_bpm":
            assert s["n_inner"] == 0
        else:
            assert s["n_inner"] > 20, name
            assert s["inner_mae"] <= 1.5, (name, s)
            assert s["inner_p99"] <= 16.0, (name, s)
        assert s["box_mae"] <= 4.0, (name, s)
        assert s["ssim"] >= 0.97, (name, s)
    assert not page.errors, page.errors
