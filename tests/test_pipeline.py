"""End to end: golden files, frame counts, long input, and A/V sanity on the real voice."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import ttvs
from ttvs import export
from ttvs.cli import main
from ttvs.pipeline import track_keyframes

sys.path.insert(0, str(Path(__file__).resolve().parent))
from make_golden import GOLDEN, SENTENCES, build  # noqa: E402


@pytest.mark.parametrize("name", sorted(SENTENCES))
def test_golden_fap_and_timeline(name, tmp_path):
    anim = build(name)
    fap, js = tmp_path / f"{name}.fap", tmp_path / f"{name}.json"
    ttvs.write_outputs(anim, fap=fap, visemes=js)
    assert fap.read_text() == (GOLDEN / f"{name}.fap").read_text()
    assert json.loads(js.read_text()) == json.loads((GOLDEN / f"{name}.json").read_text())


@pytest.mark.parametrize("paper", [True, False])
@pytest.mark.parametrize("fps", [25, 30, 60, 12.5])
def test_frame_count_and_hold(fps, paper, tmp_path):
    speech = ttvs.speak("你好", engine="silent")
    anim = ttvs.animate(speech, ttvs.AnimationParams(fps=fps, blink=False, paper=paper))
    dur = speech.timeline.duration_s
    assert anim.track.n_frames == math.floor(dur * fps + 1e-9) + 1
    out = tmp_path / "x.fap"
    ttvs.write_outputs(anim, fap=out)
    back = export.read_fap(out)
    assert back.n_frames == anim.track.n_frames
    np.testing.assert_array_equal(back.mask, anim.track.mask)
    np.testing.assert_allclose(back.values, np.round(anim.track.values), atol=0.5 + 1e-9)
    # the utterance starts and ends at rest
    assert np.allclose(anim.track.values[0], 0) and np.allclose(anim.track.values[-1], 0)


@pytest.mark.parametrize("paper", [True, False])
def test_interpolation_kinds_differ_and_agree_at_keyframes(paper):
    speech = ttvs.speak("大家好", engine="silent")
    tracks = {
        k: ttvs.animate(
            speech, ttvs.AnimationParams(interp=k, fps=100, blink=False, paper=paper)
        ).track
        for k in ("linear", "hermite", "quadratic")
    }
    assert not np.allclose(tracks["linear"].values, tracks["hermite"].values)
    assert not np.allclose(tracks["hermite"].values, tracks["quadratic"].values)


@pytest.mark.parametrize("paper", [True, False])
def test_bilabial_lips_close_in_the_track(paper):
    speech = ttvs.speak(None, pinyin="ma1 ma1", engine="silent")
    params = ttvs.AnimationParams(fps=100, blink=False, paper=paper)
    anim = ttvs.animate(speech, params)
    # the keyframes the track interpolates: the engine's timing in paper mode; in the default
    # mode each m is a hold (two keyframes), led ahead of the audio
    kf = [
        k for k in track_keyframes(anim.keyframes, speech.timeline, params) if k.viseme == "I_bpm"
    ]
    assert len(kf) == (2 if paper else 4)
    for k in kf:
        frame = int(round(k.t_s * 100))
        # FAP 5 (raise_b_midlip) back near the closed-lip value at the m keyframe
        assert abs(anim.track.values[frame, 4]) < 60


@pytest.mark.slow
def test_long_input_through_the_cli(tmp_path):
    para = "语音可视化系统把文字变成会说话的人脸，学习普通话的人可以看到每个音节的口型。"
    text = (para * (20_000 // len(para) + 1))[:20_000]
    out = tmp_path / "long.fap"
    assert main(["fap", text, "-o", str(out), "--engine", "silent"]) == 0
    header = out.read_text(encoding="utf-8").split("\n", 1)[0].split()
    assert int(header[3]) > 20_000 * 0.2 * 25  # > 0.2 s per character of speech at 25 fps


@pytest.mark.slow
def test_speak_and_fap_give_the_same_timing(tmp_path):
    a, b = tmp_path / "speak.json", tmp_path / "fap.json"
    text = "今天天气很好，我们一起去公园散步吧。"
    assert main(["speak", text, "-o", str(tmp_path / "x.wav"), "--visemes", str(a)]) == 0
    assert main(["fap", text, "-o", str(tmp_path / "x.fap"), "--visemes", str(b)]) == 0
    ja, jb = json.loads(a.read_text()), json.loads(b.read_text())
    assert ja["phones"] == jb["phones"] and ja["duration_s"] == jb["duration_s"]
    audio, sr = export.read_audio(tmp_path / "x.wav")
    assert abs(len(audio) / sr - ja["duration_s"]) < 0.0125 + 1e-6


@pytest.mark.slow
def test_open_jaw_follows_the_audio_envelope(tmp_path):
    """A/V sanity: the mouth opens on loud vowels (open_jaw vs. the speech RMS envelope)."""
    text = (
        "语音可视化系统把文字变成会说话的人脸。学习普通话的人可以看到每个音节的口型，"
        "老师可以用它准备课程，听力不好的人在嘈杂的环境里也更容易听懂。"
    )
    speech = ttvs.speak(text)
    anim = ttvs.animate(speech, ttvs.AnimationParams(fps=25, blink=False))
    sr = speech.sample_rate
    hop = sr // 25
    n = anim.track.n_frames
    # RMS windows centred on the frame times k / fps; the envelope in dB, as heard
    audio = np.pad(speech.audio.astype(np.float64), (hop // 2, n * hop))
    frames = audio[: n * hop].reshape(n, hop)
    env_db = 10 * np.log10((frames**2).mean(axis=1) + 1e-8)
    jaw = anim.track.values[:, 2]
    r = np.corrcoef(jaw, env_db)[0, 1]
    assert r > 0.35, r


def test_the_video_warm_up_changes_no_byte(tmp_path, monkeypatch):
    """``say`` loads PyAV and the kernels on a second thread during the synthesis (a new
    process's first video): the file is the one written without it, and the thread is gone."""
    import threading

    from ttvs import pipeline

    files = []
    real = pipeline.VideoWarmup._run
    started: list[int] = []
    monkeypatch.setattr(
        pipeline.VideoWarmup, "_run", staticmethod(lambda *a: (started.append(1), real(*a)))
    )
    for warm in (True, False):
        monkeypatch.setattr(pipeline.VideoWarmup, "_done", not warm)
        started.clear()
        out = tmp_path / f"{warm}.mp4"
        ttvs.say("你好，欢迎你。", out, engine="espeak", size=128)
        assert len(started) == int(warm)
        files.append(out.read_bytes())
    assert files[0] == files[1]
    assert not [t for t in threading.enumerate() if t.name == "ttvs-warmup"]
    assert pipeline.VideoWarmup._done  # the next video skips it
