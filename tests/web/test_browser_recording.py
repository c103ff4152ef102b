"""The page takes the user's recording with its text and plays the face on it (Chromium)."""

from __future__ import annotations

import soundfile as sf

from ttvs import pipeline, speech
from ttvs.types import SpeechOptions

from .test_browser import page, pytestmark, server, speak_and_watch  # noqa: F401 (fixtures)

TEXT = "你好，欢迎你。"


def test_page_speaks_a_recording(server, page, tmp_path):  # noqa: F811
    sp = speech.synthesize(
        pipeline.syllables(TEXT), engine="fastspeech2", options=SpeechOptions(rate=0.9)
    )
    rec = tmp_path / "my-voice.wav"
    sf.write(rec, sp.audio, sp.sample_rate, subtype="PCM_16")
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    page.fill("#text", TEXT)
    page.set_input_files("#recording", str(rec))
    obs = speak_and_watch(page, "#speak-recording")
    assert obs["error"] is None
    assert page.evaluate("window.ttvs.result.engine") == "aligned"
    n = page.evaluate("window.ttvs.result.syllables.length")
    assert n == len(pipeline.syllables(TEXT))
    conf = page.evaluate("window.ttvs.result.syllables.map(s => s.confidence)")
    assert all(0 <= c <= 1 for c in conf)
    assert max(obs["sums"]) - min(obs["sums"]) > 2.0, obs["sums"]  # the mouth moves
    # the page plays the recording itself: the result's WAV
    assert page.evaluate("window.ttvs.result.audio_url").endswith(".wav")
    assert not page.errors, page.errors


def test_page_says_when_the_recording_is_missing(server, page):  # noqa: F811
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready", timeout=30000)
    page.click("#speak-recording")
    page.wait_for_function("window.ttvs.error", timeout=10000)
    assert "recording" in page.text_content("#status")
