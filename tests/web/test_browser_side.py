"""The page's side view (issue 13 item 3): the toggle, the drawing, the same geometry and picture
as ``ttvs.render.side``, and slow motion showing the same frames slower.

Both sides draw the same model: app.js ``sideGeometry`` is ``ttvs.kernel.sagittal.geometry`` in
float64 from the same float32 articulator rows (the /speak answer's ``articulators``), so the
contours agree to rounding (measured: 2e-14 mm; the test allows 1e-6 mm). The pictures differ
only where the two rasterizers anti-alias differently: OpenCV's LINE_AA polygons and 1-2 px
strokes versus Chromium's Skia coverage (measured at 512 px on lips-closed b/p/m frames: see
``_PIXEL`` below). What the learner must see, the lips closed, is checked exactly: no pixel of
the air colour between the lips on either side.
"""

from __future__ import annotations

import base64

import numpy as np
import pytest

from .test_browser import CHROMIUM, ROOT, page, server  # noqa: F401

pytestmark = [
    pytest.mark.browser,
    pytest.mark.slow,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian chromium is not installed"),
]

PINYIN = "a1 ba1 a1 ma1 a1 pa1 a1"


def _ready(pg, srv):
    pg.goto(srv + "/")
    pg.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)


def _speak(pg, pinyin=PINYIN, speed="1"):
    pg.select_option("#engine", "silent")
    pg.check("#is-pinyin")
    pg.fill("#text", pinyin)
    pg.select_option("#speed", speed)
    pg.click("#speak")
    pg.wait_for_function("window.ttvs.chunks.length === 1 || window.ttvs.error", timeout=60000)
    assert pg.evaluate("window.ttvs.error") is None


def _decode(a) -> np.ndarray:
    return np.frombuffer(base64.b64decode(a["data"]), "<f4").reshape(a["shape"])


def _canvas(pg, cid="side") -> np.ndarray:
    data = pg.evaluate(
        """(id) => { const c = document.getElementById(id);
           return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data); }""",
        cid,
    )
    return np.array(data, np.uint8).reshape(512, 512, 4)[..., :3]


def test_view_toggle_shows_and_draws_the_side(server, page):  # noqa: F811
    _ready(page, server)
    opts = page.eval_on_selector_all("#view option", "els => els.map(e => e.value)")
    assert opts == ["front", "side", "both"]
    assert page.is_visible("#face") and not page.is_visible("#side")
    _speak(page)
    page.evaluate("window.ttvs.seek(1.0)")
    page.select_option("#view", "side")
    assert page.is_visible("#side") and not page.is_visible("#face")
    img = _canvas(page)
    tongue = np.all(np.abs(img.astype(int) - [214, 92, 110]) <= 2, axis=-1)
    teeth = np.all(np.abs(img.astype(int) - [255, 253, 240]) <= 2, axis=-1)
    assert tongue.sum() > 5000 and teeth.sum() > 500  # the tongue and the incisors are drawn
    page.select_option("#view", "both")
    assert page.is_visible("#side") and page.is_visible("#face")
    fb, sb = page.locator("#face").bounding_box(), page.locator("#side").bounding_box()
    assert sb["x"] >= fb["x"] + fb["width"] - 1 and abs(sb["y"] - fb["y"]) < 1  # side by side
    plain = _canvas(page)
    page.check("#side-labels")  # the parts' names are drawn on the picture
    changed = np.any(_canvas(page) != plain, axis=-1)
    assert changed.sum() > 300
    (ROOT / "out").mkdir(exist_ok=True)
    page.screenshot(path=str(ROOT / "out" / "web-side-both.png"), full_page=False)
    page.select_option("#view", "front")
    assert not page.is_visible("#side")
    assert not page.errors, page.errors


def test_page_geometry_is_the_python_geometry(server, page):  # noqa: F811
    from ttvs.articulation import shape, shape_names
    from ttvs.render.side import geometry

    _ready(page, server)
    rng = np.random.default_rng(13)
    rows = [shape(n) for n in shape_names()]
    lo = np.array([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.0])
    hi = np.array([20, 15, 6, 16, 14, 16, 12, 1, 1, 2, 1, 1.0])
    rows += list(lo + rng.random((40, 12)) * (hi - lo))
    rows = [np.asarray(r, np.float32).astype(np.float64) for r in rows]
    js = page.evaluate(
        "(rows) => rows.map((r) => window.ttvs.side.geometry(r))", [r.tolist() for r in rows]
    )
    worst = 0.0
    for r, g in zip(rows, js, strict=True):
        py = geometry(r)
        assert set(g) == set(py)
        for key in py:
            a, b = np.asarray(py[key]), np.asarray(g[key])
            assert a.shape == b.shape, key
            worst = max(worst, float(np.abs(a - b).max()))
    print("largest geometry difference, mm:", worst)
    assert worst < 1e-6


def _closed_frames(arts: np.ndarray) -> np.ndarray:
    from ttvs.types import ARTICULATOR_COLUMNS

    return np.flatnonzero(arts[:, ARTICULATOR_COLUMNS.index("lip_aperture_mm")] == 0.0)


def test_lips_closed_frames_match_the_python_render(server, page):  # noqa: F811
    import cv2

    from ttvs import pipeline
    from ttvs.render.side import SideView, geometry

    _ready(page, server)
    page.select_option("#view", "side")
    _speak(page)
    res = page.evaluate("window.ttvs.result")
    arts = _decode(res["articulators"])
    # the page got the pipeline's own track (the page's request: fps 25, alpha 0.3, ...)
    sp = pipeline.speak(pinyin=PINYIN, engine="silent")
    anim = pipeline.animate(sp, pipeline.AnimationParams(**res["params"]))
    np.testing.assert_array_equal(arts, anim.articulators.values)
    closed = _closed_frames(arts)
    assert len(closed) >= 3
    view = SideView(512)
    cells, stats = [], []
    # one closed frame of each of b, m, p (the middle one of each run)
    runs = np.split(closed, np.flatnonzero(np.diff(closed) > 1) + 1)
    assert len(runs) == 3, runs
    for run in runs:
        k = int(run[len(run) // 2])
        page.evaluate("(t) => window.ttvs.seek(t)", k / res["fps"])
        js = _canvas(page)
        py = view.frame(arts[k])
        diff = np.abs(js.astype(int) - py.astype(int)).max(axis=-1)
        p99 = float(np.percentile(diff, 99))
        stats.append((float(diff.mean()), float(np.mean(diff > 32)), p99))
        # the lips: the air colour (white) appears nowhere between them on either side
        for img in (js, py):
            g = geometry(arts[k])
            y_px = (50 - g["u_low"][0][1]) * 512 / 100
            x_px = (g["u_low"][0][0] + 34) * 512 / 100
            box = img[int(y_px) - 3 : int(y_px) + 4, int(x_px) - 2 : int(x_px) + 12]
            assert not np.any(np.all(box >= 254, axis=-1)), "a gap between closed lips"
        z = 3
        x0, y0 = 0, 100
        pair = np.hstack([py[y0 : y0 + 260, x0 : x0 + 300], js[y0 : y0 + 260, x0 : x0 + 300]])
        cells.append(cv2.resize(pair, None, fx=z, fy=z, interpolation=cv2.INTER_NEAREST))
    out = ROOT / "out"
    out.mkdir(exist_ok=True)
    cv2.imwrite(str(out / "web-side-python-vs-chromium.png"), np.vstack(cells)[:, :, ::-1])
    print("mean, fraction > 32, p99:", stats)
    for mean, frac, _ in stats:
        assert mean <= _PIXEL["mean"] and frac <= _PIXEL["frac32"], stats
    assert not page.errors, page.errors


#: Tolerances of the picture comparison (see the module docstring). Measured on the three closed
#: frames: mean largest-channel difference 1.4 levels (2.2 for m: the nose arrow's head), 1.3-2.0 %
#: of pixels over 32 levels (all on anti-aliased edges, 1 px wide). A wrong velum (b drawn for m)
#: measures 5.9 levels and 4.5 %; a 1 mm lip gap only 0.15 levels and 0.15 %, which is why the
#: closed lips are checked on their own (no air-coloured pixel between them).
_PIXEL = {"mean": 3.0, "frac32": 0.03}


def test_slow_motion_plays_the_same_frames_slower(server, page):  # noqa: F811
    _ready(page, server)
    page.select_option("#view", "side")
    watch = """async () => {
      const st = window.ttvs, out = [];
      while (!st.playing) await new Promise(r => requestAnimationFrame(r));
      let last = -1;
      while (st.playing) {
        await new Promise(r => requestAnimationFrame(r));
        if (st.sideCount !== last && st.sideValues) {
          last = st.sideCount;
          out.push([performance.now(), st.t, Array.from(st.sideValues)]);
        }
      }
      return out;
    }"""
    seen = {}
    for speed in ("1", "0.5"):
        _speak(page, speed=speed)
        obs = page.evaluate(watch)
        res = page.evaluate("window.ttvs.result")
        arts = _decode(res["articulators"]).astype(np.float64)
        fps = res["fps"]
        assert len(obs) >= 10
        wall = np.array([o[0] for o in obs]) / 1000.0
        t = np.array([o[1] for o in obs])
        drawn = np.array([o[2] for o in obs])
        # every drawn picture is the track at the page's clock (linear between frames)
        x = np.clip(t * fps, 0, len(arts) - 1)
        k0 = np.floor(x).astype(int)
        k1 = np.minimum(k0 + 1, len(arts) - 1)
        w = (x - k0)[:, None]
        np.testing.assert_allclose(drawn, arts[k0] * (1 - w) + arts[k1] * w, atol=1e-4)
        slope = np.polyfit(wall, t, 1)[0]  # seconds of speech per second shown
        seen[speed] = (slope, arts)
        # the lips close in the browser's pictures too
        assert np.any(drawn[:, 1] < 0.5)
    assert np.array_equal(seen["1"][1], seen["0.5"][1])  # the same track, the same frames
    assert seen["1"][0] == pytest.approx(1.0, rel=0.05)
    assert seen["0.5"][0] == pytest.approx(0.5, rel=0.05)
    assert not page.errors, page.errors
