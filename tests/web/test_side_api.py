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
