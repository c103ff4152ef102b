"""The /speak answers carry the side view's articulator track (issue 13 item 3)."""

from __future__ import annotations

import base64
import json

import numpy as np

from ttvs import pipeline
from ttvs.types import ARTICULATOR_COLUMNS

HELLO = {"pinyin": "ni3 hao3 ma1", "engine": "silent"}


def _decode(a: dict) -> np.ndarray:
    assert a["encoding"] == "float32-le-base64"
    return np.frombuffer(base64.b64decode(a["data"]), "<f4").reshape(a["shape"])


def test_speak_carries_the_articulators(client):
    d = client.post("/api/v1/speak", json={**HELLO, "fps": 30}).json()
    a = d["articulators"]
    assert a["columns"] == list(ARTICULATOR_COLUMNS) and a["fps"] == 30.0
    assert a["n_frames"] == d["track"]["n_frames"]  # one row per FAP frame: the same instants
    sp = pipeline.speak(pinyin=HELLO["pinyin"], engine="silent")
    anim = pipeline.animate(sp, pipeline.AnimationParams(fps=30))
    np.testing.assert_array_equal(_decode(a), anim.articulators.values)
    # compact: 48 bytes a frame (base64: 64), a third of the FAP matrix's
    assert len(a["data"]) <= 64 * a["n_frames"] + 4 < len(d["track"]["data"]) / 2


def test_stream_lines_carry_the_articulators(client):
    r = client.post("/api/v1/speak/stream", json={**HELLO, "pinyin": "ni3 hao3 。 ma1 ma1"})
    lines = [json.loads(x) for x in r.text.splitlines() if x.strip()]
    chunks = [c for c in lines if "index" in c]
    assert chunks
    for c in chunks:
        assert _decode(c["articulators"]).shape == (c["track"]["n_frames"], 12)


def test_video_takes_the_view(client, tmp_path):
    # the CLI's --view had no counterpart in the API: /video and results/{id}.mp4 showed the
    # face only, and the page's MP4 download too, whatever view the page showed (QA)
    import av

    def frames(data: bytes) -> list[np.ndarray]:
        p = tmp_path / "v.mp4"
        p.write_bytes(data)
        with av.open(str(p)) as c:
            return [f.to_ndarray(format="rgb24").astype(int) for f in c.decode(video=0)]

    body = {**HELLO, "size": 128}
    sp = pipeline.speak(pinyin=HELLO["pinyin"], engine="silent")
    anim = pipeline.animate(sp, pipeline.AnimationParams())
    face = pipeline.load_face()
    r = client.post("/api/v1/video", json={**body, "view": "both"})
    assert r.status_code == 200, r.text
    got = frames(r.content)
    want = list(pipeline.view_frames(anim, face, size=128, view="both"))
    assert got[0].shape == (128, 256, 3) and len(got) == len(want)
    for k in (0, len(got) // 2):  # through H.264: close, not equal
        assert np.abs(got[k] - want[k]).mean() < 4.0, k
    rid = client.post("/api/v1/speak", json=HELLO).json()["id"]
    v = client.get(f"/api/v1/results/{rid}.mp4?view=side")
    assert v.status_code == 200
    side = frames(v.content)
    want = list(pipeline.view_frames(anim, face, size=512, view="side"))
    assert side[0].shape == (512, 512, 3)
    assert np.abs(side[len(side) // 2] - want[len(side) // 2]).mean() < 4.0
    # the front video is another file, and a bad view is a 422 naming the field
    front = client.get(f"/api/v1/results/{rid}.mp4")
    assert front.content != v.content
    r = client.get(f"/api/v1/results/{rid}.mp4?view=top")
    assert r.status_code == 422 and "view" in r.json()["error"]
    r = client.post("/api/v1/video", json={**body, "view": "top"})
    assert r.status_code == 422 and "view" in r.json()["error"]
