"""Framing over HTTP and on the page: the API's video ``framing``, the face document's framings
and tilt-aware matrix, and the page's canvas cropped as the server's videos are."""

from __future__ import annotations

from pathlib import Path

import av
import numpy as np
import pytest
import scipy.sparse as sp
from PIL import Image

from ttvs import pipeline
from ttvs.render import Renderer

from .test_browser import CHROMIUM, ROOT, page, server  # noqa: F401 (fixtures)

HELLO = {"text": "啊", "engine": "silent", "blink": False}


def first_frame(data: bytes, tmp_path: Path) -> np.ndarray:
    p = tmp_path / "v.mp4"
    p.write_bytes(data)
    with av.open(str(p)) as c:
        return next(c.decode(video=0)).to_ndarray(format="rgb24")


def neutral(framing: str, size: int) -> np.ndarray:
    return Renderer(pipeline.load_face(), size=size, framing=framing).neutral_frame()


def test_video_framing(client, tmp_path):
    got = {}
    for framing in (None, "portrait", "photo", "mouth"):
        body = {**HELLO, "size": 128, **({} if framing is None else {"framing": framing})}
        r = client.post("/api/v1/video", json=body)
        assert r.status_code == 200, r.text
        got[framing] = first_frame(r.content, tmp_path).astype(int)
    for framing in ("portrait", "photo", "mouth"):
        # the first frame (rest) is the framing's crop of the photo, through H.264
        assert np.abs(got[framing] - neutral(framing, 128)).mean() < 4.0, framing
    assert np.abs(got[None] - got["portrait"]).mean() < 1.0  # portrait is the default
    assert np.abs(got["photo"] - got["mouth"]).mean() > 20
    r = client.post("/api/v1/video", json={**HELLO, "framing": "wide"})
    assert r.status_code == 422 and "framing" in r.text


def test_result_video_takes_framing(client, tmp_path):
    r = client.post("/api/v1/speak", json=HELLO)
    assert r.status_code == 200
    rid = r.json()["id"]
    v = client.get(f"/api/v1/results/{rid}.mp4?framing=mouth")
    assert v.status_code == 200
    frame = first_frame(v.content, tmp_path).astype(int)
    assert np.abs(frame - neutral("mouth", 512)).mean() < 4.0
    assert client.get(f"/api/v1/results/{rid}.mp4?framing=wide").status_code == 422


def test_face_document_has_the_framings_and_the_face_axes_matrix(client):
    doc = client.get("/api/v1/face").json()
    face = pipeline.load_face()
    assert doc["default_framing"] == "portrait"
    assert doc["framings"] == {n: list(pipeline.framing_crop(face, n)) for n in pipeline.FRAMINGS}
    assert doc["roll_deg"] == pytest.approx(np.degrees(face.roll_rad), abs=1e-3)
    # the page warps with exactly the deformer's matrix (built in the face's own axes)
    m = doc["matrix"]
    got = sp.coo_matrix((m["data"], (m["row"], m["col"])), shape=m["shape"]).toarray()
    want = pipeline.face.deformer(face).matrix.toarray()
    np.testing.assert_allclose(got, want, atol=1e-6)


def test_tilted_face_document_moves_the_chin_along_the_face(tmp_path):
    """What /api/v1/face sends for a tilted face opens the jaw along the face's vertical."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "render"))
    from tilted import rotate_face

    face = rotate_face(pipeline.load_face(), 15)
    doc = pipeline.face_dict(face)
    m = doc["matrix"]
    mat = sp.coo_matrix((m["data"], (m["row"], m["col"])), shape=m["shape"]).tocsr()
    chin = face.feature_points["2.1"]
    d = (mat @ (np.eye(68)[2] * 512)).reshape(-1, 2)[chin]
    down = face.axes[:, 1]
    assert np.degrees(np.arccos(d @ down / np.hypot(*d))) < 0.01
    assert doc["roll_deg"] == pytest.approx(np.degrees(face.roll_rad), abs=1e-3)


_CANVAS = """() => {
  const cv = document.getElementById('face');
  const d = cv.getContext('2d').getImageData(0, 0, cv.width, cv.height).data;
  return Array.from(d);
}"""


def canvas(pg) -> np.ndarray:
    return np.asarray(pg.evaluate(_CANVAS), dtype=np.uint8).reshape(512, 512, 4)[..., :3]


@pytest.mark.browser
@pytest.mark.slow
@pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian chromium is not installed")
def test_page_canvas_crops_as_the_video(server, page):  # noqa: F811 (fixtures)
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    assert page.evaluate("window.ttvs.framing") == "portrait"
    for framing in ("portrait", "photo", "mouth"):
        page.select_option("#framing", framing)
        page.wait_for_function(f"window.ttvs.framing === '{framing}'")
        img = canvas(page).astype(int)
        (ROOT / "out").mkdir(exist_ok=True)
        Image.fromarray(img.astype(np.uint8)).save(ROOT / "out" / f"web-framing-{framing}.png")
        # the browser's bilinear drawImage against OpenCV's area/cubic resampling of the same
        # square: a few grey levels on average; another framing differs by tens
        diff = {n: float(np.abs(img - neutral(n, 512)).mean()) for n in pipeline.FRAMINGS}
        assert diff[framing] < 6.0, (framing, diff)
        assert all(diff[n] > 15.0 for n in diff if n != framing), (framing, diff)
    assert not page.errors, page.errors
