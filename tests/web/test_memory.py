"""Memory: the result cache is bounded in bytes (measured sizes), uploads stay on disk."""

from __future__ import annotations

import gc
import json
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from ttvs import pipeline
from ttvs.web.cache import LRU, deep_nbytes
from ttvs.web.limits import Limits
from ttvs.web.results import build_result, display_dict, encode_track

HELLO = {"text": "你好，世界。", "engine": "silent"}
#: A 2,000-character text of ordinary sentences (the /speak limit).
TEXT_2000 = ("我们一起学习普通话，今天天气很好。" * 120)[:2000]


def test_lru_is_bounded_in_bytes():
    lru = LRU(capacity=100, max_bytes=1000)
    for i in range(10):
        assert lru.put(f"k{i}", i, 300)
        assert lru.total_bytes <= 1000
    assert len(lru) == 3 and lru.total_bytes == 900
    assert lru.get("k9") == 9 and lru.get("k6") is None  # the oldest went first
    lru.get("k7")  # used: now the newest
    lru.put("k10", 10, 300)
    assert lru.get("k7") == 7 and lru.get("k8") is None
    assert not lru.put("huge", 0, 1001)  # larger than the whole budget: not kept
    assert lru.get("huge") is None and lru.total_bytes <= 1000
    lru.put("k7", 7, 100)  # replacing an entry replaces its size
    assert lru.total_bytes == 700
    assert LRU(capacity=2).put("a", 1, 10**12)  # no byte bound: only the count


def test_deep_nbytes_matches_measured_allocation():
    pipeline.animate(pipeline.speak("你好", engine="silent"))  # warm up tables and caches
    gc.collect()
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        anim = pipeline.animate(pipeline.speak(TEXT_2000, engine="silent"))
        gc.collect()
        held = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    est = deep_nbytes(anim)
    assert held > 1_000_000
    assert est == pytest.approx(held, rel=0.2), (est, held)
    arr = np.zeros((100, 68))
    assert deep_nbytes([arr, arr, arr[:10]]) < 2 * arr.nbytes  # views and repeats count once


def test_a_result_keeps_its_payload_as_bytes():
    anim = pipeline.animate(pipeline.speak(TEXT_2000, engine="silent"))
    res = build_result("0" * 24, {"text": TEXT_2000}, anim, "/api/v1/results")
    as_dicts = {
        **pipeline.timeline_dict(anim),
        "track": encode_track(anim.track),
        "display": display_dict(anim),
    }
    payload = json.loads(res.payload())
    assert payload["track"] == as_dicts["track"] and payload["display"] == as_dicts["display"]
    assert payload["keyframes"] == json.loads(json.dumps(as_dicts["keyframes"]))
    # measured: the bytes hold a fraction of the dicts' memory
    assert len(res.payload()) < deep_nbytes(as_dicts) / 2
    n = int(res.nbytes)
    assert n == pytest.approx(deep_nbytes(res), abs=100)
    assert n < deep_nbytes(anim) + deep_nbytes(as_dicts)


def test_the_result_cache_is_bounded_in_bytes(make_client):
    # room for one result of the longest text below (好久不见。x12: 607 KB since results carry the
    # side view's articulator track, 25 KB of it) and not for two
    budget = 650_000
    client = make_client(memory_bytes=budget)
    svc = client.app.state.service
    words = ["你好。", "谢谢你。", "再见了。", "早上好。", "晚上好。", "我们走吧。", "好久不见。"]
    ids = []
    for w in words:
        d = client.post("/api/v1/speak", json={**HELLO, "text": w * 12}).json()
        ids.append(d["id"])
        assert svc.memory.total_bytes <= budget
    kept = [i for i in ids if svc.results.get(i) is not None]
    assert ids[-1] in kept and len(kept) < len(ids)  # the newest stays, old ones went
    sizes = [svc.results.get(i).nbytes for i in kept]
    assert sum(sizes) == svc.memory.total_bytes and min(sizes) > 50_000
    # an evicted result is recomputed from its id
    r = client.get(f"/api/v1/results/{ids[0]}.fap")
    assert r.status_code == 200 and r.text.startswith("2.1 ")
    assert svc.memory.total_bytes <= budget


def test_a_result_over_the_whole_budget_is_served_not_kept(make_client):
    client = make_client(memory_bytes=50_000)
    svc = client.app.state.service
    d = client.post("/api/v1/speak", json={**HELLO, "text": "你好。" * 30})
    assert d.status_code == 200
    assert svc.results.get(d.json()["id"]) is None and svc.memory.total_bytes == 0
    assert client.get(d.json()["textgrid_url"]).status_code == 200  # recomputed


def test_default_budget_is_documented():
    lim = Limits()
    assert lim.memory_bytes == 256 * 1024 * 1024
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    assert "256 MiB" in readme and "memory" in readme


@pytest.fixture
def fit_client(make_client, monkeypatch):
    """A server whose fitter gives the default mesh on the uploaded photo's pixels."""
    import dataclasses

    import cv2

    real_load = pipeline.load_face

    def on_photo(photo: str):
        img = np.ascontiguousarray(cv2.imread(photo)[:, :, ::-1])
        return dataclasses.replace(real_load(None), image=img)

    def fake_fit(photo, output, **kw):
        Path(output).write_text(json.dumps({"photo": str(photo)}))
        return on_photo(str(photo))

    def fake_load(spec=None):
        if spec is None:
            return real_load(None)
        return on_photo(json.loads(Path(spec).read_text())["photo"])

    monkeypatch.setattr(pipeline, "fit_face", fake_fit)
    monkeypatch.setattr(pipeline, "load_face", fake_load)
    return make_client


def test_uploads_are_not_kept_in_memory(fit_client):
    import cv2

    client = fit_client(fit_available=True, memory_bytes=4_000_000)
    svc = client.app.state.service
    # a 1,600 x 1,200 photo: 5.8 MB of pixels, over this server's memory budget
    rng = np.random.default_rng(0)
    img = rng.integers(0, 255, (1200, 1600, 3), dtype=np.uint8)
    ok, buf = cv2.imencode(".png", img)
    r = client.post("/api/v1/faces", files={"photo": ("p.png", buf.tobytes(), "image/png")})
    assert r.status_code == 201, r.text
    face_id = r.json()["face_id"]
    assert (r.json()["width"], r.json()["height"]) == (1600, 1200)
    assert svc.faces.get(face_id) is None and svc.memory.total_bytes <= 4_000_000
    assert (svc.uploads / f"{face_id}.png").exists()  # on disk, under its generated name
    # still served: from its files, each time
    p = client.get(f"/api/v1/face/photo?face_id={face_id}")
    assert p.status_code == 200
    back = cv2.imdecode(np.frombuffer(p.content, np.uint8), cv2.IMREAD_COLOR)
    assert back.shape == img.shape
    assert client.get(f"/api/v1/face?face_id={face_id}").json()["image_size"] == [1600, 1200]
    # a small face fits the budget and is kept, its size counted
    ok, small = cv2.imencode(".png", img[:100, :100])
    r = client.post("/api/v1/faces", files={"photo": ("s.png", small.tobytes(), "image/png")})
    small_id = r.json()["face_id"]
    assert svc.faces.get(small_id) is not None
    assert svc.memory.total_bytes >= 100 * 100 * 3
    assert not [p for p in svc.uploads.iterdir() if p.name.startswith(".tmp-")]


def test_large_photos_are_scaled_down_upright(fit_client):
    from PIL import Image

    client = fit_client(fit_available=True, max_face_pixels=1_000_000)
    svc = client.app.state.service
    # a 1,600 x 1,200 JPEG stored sideways: EXIF orientation 6 (turn 90 degrees to view)
    yy, xx = np.mgrid[0:1200, 0:1600]
    img = np.dstack([xx % 256, yy % 256, (xx + yy) % 256]).astype(np.uint8)
    im = Image.fromarray(img)
    exif = im.getexif()
    exif[0x0112] = 6
    import io

    buf = io.BytesIO()
    im.save(buf, "JPEG", quality=90, exif=exif)
    r = client.post("/api/v1/faces", files={"photo": ("p.jpg", buf.getvalue(), "image/jpeg")})
    assert r.status_code == 201, r.text
    d = r.json()
    assert (d["uploaded_width"], d["uploaded_height"]) == (1600, 1200)
    w, h = d["width"], d["height"]
    assert h > w and w * h <= 1_000_000 and w * h > 0.95 * 1_000_000  # upright, at the cap
    assert h / w == pytest.approx(1600 / 1200, rel=0.01)
    stored = Image.open(svc.uploads / f"{d['face_id']}.jpg")
    assert stored.size == (w, h) and 0x0112 not in stored.getexif()
    doc = client.get(f"/api/v1/face?face_id={d['face_id']}").json()
    assert doc["image_size"] == [w, h]
    # a photo under the cap is stored as uploaded
    ok_small = fit_client(fit_available=True).post(
        "/api/v1/faces", files={"photo": ("q.jpg", buf.getvalue(), "image/jpeg")}
    )
    assert (ok_small.json()["width"], ok_small.json()["height"]) == (1600, 1200)


def test_face_checks_decode_nothing(fit_client, monkeypatch):
    import cv2

    from ttvs.web.errors import ApiError

    client = fit_client(fit_available=True, memory_bytes=4_000_000)
    svc = client.app.state.service
    img = np.random.default_rng(1).integers(0, 255, (1200, 1600, 3), dtype=np.uint8)
    ok, buf = cv2.imencode(".png", img)
    face_id = client.post(
        "/api/v1/faces", files={"photo": ("p.png", buf.tobytes(), "image/png")}
    ).json()["face_id"]
    assert svc.faces.get(face_id) is None  # over an eighth of the budget: on disk only

    def no_decoding(*a, **k):
        raise AssertionError("the face was decoded")

    monkeypatch.setattr(pipeline, "load_face", no_decoding)
    svc.check_face(face_id)  # the /video and /results checks run on the event loop
    svc.check_face(None)
    with pytest.raises(ApiError, match="no face"):
        svc.check_face("0" * 24)
