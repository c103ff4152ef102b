"""``POST /api/v1/speak/recording``: a user's recording and its text, aligned on the server."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
import soundfile as sf

from ttvs import pipeline, speech
from ttvs.types import SpeechOptions

pytestmark = pytest.mark.slow
URL = "/api/v1/speak/recording"
TEXT = "你好，欢迎你。"


@pytest.fixture(scope="module")
def recording() -> tuple[bytes, np.ndarray]:
    """A 24-bit WAV of the neural voice at 1.2x and its syllable spans."""
    sp = speech.synthesize(
        pipeline.syllables(TEXT), engine="fastspeech2", options=SpeechOptions(rate=1.2)
    )
    buf = io.BytesIO()
    sf.write(buf, sp.audio, sp.sample_rate, format="WAV", subtype="PCM_24")
    return buf.getvalue(), np.asarray(sp.timeline.syllable_spans())


def _post(client, audio: bytes, request: dict | str, name: str = "rec.wav"):
    req = request if isinstance(request, str) else json.dumps(request)
    return client.post(URL, files={"audio": (name, audio, "audio/wav")}, data={"request": req})


def test_recording_is_aligned_and_played(client, recording):
    audio, spans = recording
    r = _post(client, audio, {"text": TEXT, "fps": 30})
    assert r.status_code == 200, r.text
    d = r.json()
    assert d["engine"] == "aligned" and d["fps"] == 30
    got = np.array([[s["start_s"], s["end_s"]] for s in d["syllables"]])
    assert np.median(np.abs(got - spans)) <= 0.04
    assert all(0 <= s["confidence"] <= 1 for s in d["syllables"])
    # the result's WAV is the recording (its rate and length), downloadable like any result
    wav = (
        client.get(d["urls"]["wav"])
        if "urls" in d
        else client.get(f"/api/v1/results/{d['id']}.wav")
    )
    assert wav.status_code == 200
    back, rate = sf.read(io.BytesIO(wav.content))
    assert rate == 24000 and abs(len(back) - round(d["duration_s"] * rate)) <= 1
    # the same upload again is the cached result
    again = _post(client, audio, {"text": TEXT, "fps": 30}).json()
    assert again["id"] == d["id"]


def test_recording_errors_are_4xx(client, recording):
    audio, _ = recording
    r = _post(client, audio, {"text": "北京是首都。"})
    assert r.status_code == 422 and "does not seem to say this text" in r.json()["error"]
    r = _post(client, b"not audio at all" * 10, {"text": TEXT})
    assert r.status_code == 415
    r = _post(client, audio, "{not json")
    assert r.status_code == 422
    r = _post(client, audio, {"text": TEXT, "alpha": 0.9})
    assert r.status_code == 422 and "alpha" in r.json()["error"]
    r = client.post(URL, json={"text": TEXT})
    assert r.status_code == 415
    # a request-wide error reads like /speak's, once (it was "request: request: Value error, ...")
    r = _post(client, audio, {})
    assert r.status_code == 422
    assert r.json()["error"] == "request: give exactly one of 'text' or 'pinyin'", r.json()


def test_recording_limits(make_client, recording):
    audio, _ = recording
    small = make_client(max_recording_bytes=1000)
    assert _post(small, audio, {"text": TEXT}).status_code == 413
    short = make_client(max_recording_s=0.5)
    r = _post(short, audio, {"text": TEXT})
    assert r.status_code == 413 and "limit is 0.5 s" in r.json()["error"]
