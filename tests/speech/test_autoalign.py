"""Automatic alignment of a recording to its text (``--audio`` without ``--alignment``).

Accuracy is measured against recordings whose syllable times are known: the Crystal TTVS
speaker's utterance (its own syllable file), eSpeak NG and the neural voice at other rates and
pitches (their exact timelines), with silence, noise and resampling added. The targets are the
issue's: median absolute boundary error at most 40 ms, 90th percentile at most 100 ms.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

from ttvs import cli, pipeline, speech
from ttvs.errors import InputError, UsageError
from ttvs.kernel.audio import resample
from ttvs.speech import aligned, autoalign
from ttvs.types import SpeechOptions

pytestmark = pytest.mark.slow

MEDIAN_S, P90_S = 0.040, 0.100
TEXT = "请把那本红色的书放在桌子上。"


def _errors(got: np.ndarray, want: np.ndarray) -> tuple[float, float]:
    e = np.abs(np.asarray(got) - np.asarray(want)).ravel()
    return float(np.median(e)), float(np.percentile(e, 90))


def _noisy(audio: np.ndarray, snr_db: float, seed: int = 0) -> np.ndarray:
    power = np.mean(audio[np.abs(audio) > 0.01] ** 2)
    noise = np.random.default_rng(seed).normal(0, np.sqrt(power / 10 ** (snr_db / 10)), len(audio))
    return np.clip(audio + noise, -1, 1).astype(np.float32)


@pytest.fixture(scope="module")
def crystal(shared: Path):
    base = shared / "data" / "crystal-ttvs" / "demoPutonghua"
    audio, rate = aligned.read_audio(base.with_suffix(".wav"))
    ref = aligned.read_alignment(base.with_suffix(".txt"))
    sylls = pipeline.syllables(pinyin=" ".join(a.pinyin for a in ref))
    return audio, rate, sylls, np.array([[a.start_s, a.end_s] for a in ref])


def test_crystal_speaker_within_target(crystal):
    audio, rate, sylls, want = crystal
    res = autoalign.align(audio, rate, sylls)
    med, p90 = _errors(res.timeline.syllable_spans(), want)
    # the reference times themselves agree with the audio to within about 0.1 s (shared/README)
    assert med <= 0.020 and p90 <= 0.060, (med, p90)
    # its 0.3 s pauses between syllables (the text has none) become pause phones
    assert sum(p.kind == "pause" for p in res.timeline.phones) >= len(sylls)
    assert len(res.confidence) == len(sylls) and all(0 <= c <= 1 for c in res.confidence)


def test_crystal_speaker_in_noise(crystal):
    audio, rate, sylls, want = crystal
    res = autoalign.align(_noisy(audio, 10.0), rate, sylls)
    med, p90 = _errors(res.timeline.syllable_spans(), want)
    assert med <= MEDIAN_S and p90 <= P90_S, (med, p90)


@pytest.mark.parametrize(
    ("engine", "rate", "pitch"),
    [
        ("espeak", 0.7, 1.3),
        ("espeak", 1.3, 0.8),
        ("fastspeech2", 0.6, 1.2),
        ("fastspeech2", 1.6, 0.8),
    ],
)
def test_other_voices_and_rates(engine, rate, pitch):
    sylls = pipeline.syllables(TEXT)
    sp = speech.synthesize(sylls, engine=engine, options=SpeechOptions(rate=rate, pitch=pitch))
    res = autoalign.align(sp.audio, sp.sample_rate, sylls)
    med, p90 = _errors(res.timeline.syllable_spans(), sp.timeline.syllable_spans())
    assert med <= MEDIAN_S and p90 <= P90_S, (med, p90)


def test_silence_noise_resampling_and_an_unwritten_pause():
    """0.8 s of leading silence, a 0.5 s pause the text does not have, 10 dB of white noise and
    8 kHz: the pause becomes a pause phone and the boundaries stay within the target."""
    sylls = pipeline.syllables(TEXT)
    sp = speech.synthesize(sylls, engine="fastspeech2", options=SpeechOptions(rate=0.8))
    r = sp.sample_rate
    spans = np.asarray(sp.timeline.syllable_spans())
    cut = int(round(spans[6, 1] * r))  # after 色的 ... the 7th syllable
    gap = np.zeros(int(0.5 * r), np.float32)
    audio = np.concatenate(
        [np.zeros(int(0.8 * r), np.float32), sp.audio[:cut], gap, sp.audio[cut:]]
    )
    want = spans + 0.8
    want[7:] += 0.5
    audio8 = resample(_noisy(audio, 10.0), r, 8000)
    res = autoalign.align(audio8, 8000, sylls)
    got = np.asarray(res.timeline.syllable_spans())
    med, p90 = _errors(got, want)
    assert med <= MEDIAN_S and p90 <= P90_S, (med, p90)
    pauses = [p for p in res.timeline.phones if p.kind == "pause"]
    assert any(abs(p.start_s - want[6, 1]) < 0.1 and p.end_s - p.start_s > 0.3 for p in pauses)
    assert pauses[0].start_s == 0.0 and pauses[0].end_s > 0.6  # the leading silence


def test_wrong_text_and_music_are_refused(crystal):
    sylls = pipeline.syllables(TEXT)
    sp = speech.synthesize(sylls, engine="fastspeech2")
    with pytest.raises(InputError, match="does not seem to say this text"):
        autoalign.align(
            sp.audio, sp.sample_rate, pipeline.syllables("北京是中国的首都，也是城市。")
        )
    audio, rate, _, _ = crystal
    with pytest.raises(InputError, match="does not seem to say this text"):
        autoalign.align(audio, rate, pipeline.syllables(pinyin="ni3 hao3 huan1 ying2 ni3 lai2"))
    r = 16000
    t = np.arange(4 * r) / r
    music = sum(0.2 * np.sin(2 * np.pi * f * t) for f in (220, 277, 330, 440))
    music = (music * (0.5 + 0.5 * np.sign(np.sin(2 * np.pi * 2 * t)))).astype(np.float32)
    with pytest.raises(InputError):
        autoalign.align(music, r, sylls)
    with pytest.raises(InputError, match="speech"):
        autoalign.align(np.zeros(3 * r, np.float32), r, sylls)


def test_cli_fap_with_a_recording_alone(tmp_path, capsys):
    """The new user's command: a 24-bit stereo 44.1 kHz recording and its text, no alignment."""
    sylls = pipeline.syllables("你好，欢迎你。")
    sp = speech.synthesize(sylls, engine="fastspeech2", options=SpeechOptions(rate=1.2))
    st = resample(sp.audio, sp.sample_rate, 44100)
    rec = tmp_path / "rec.wav"
    sf.write(rec, np.stack([st, 0.5 * st], axis=1), 44100, subtype="PCM_24")
    out_json = tmp_path / "x.json"
    code = cli.main(["fap", "你好，欢迎你。", "--audio", str(rec), "-o", str(tmp_path / "x.fap"),
                     "--visemes", str(out_json)])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    doc = json.loads(out_json.read_text())
    assert doc["engine"] == "aligned"
    assert [s["pinyin"] for s in doc["syllables"]] == [s.pinyin for s in sylls]
    assert all(0.0 <= s["confidence"] <= 1.0 for s in doc["syllables"])
    med, _ = _errors(
        [[s["start_s"], s["end_s"]] for s in doc["syllables"]], sp.timeline.syllable_spans()
    )
    assert med <= MEDIAN_S
    assert abs(doc["duration_s"] - len(st) / 44100) < 1e-6
    # the document reads back (ttvs render takes it)
    assert pipeline.animation_from_file(out_json).track.n_frames > 0


def test_cli_mismatch_is_one_line(tmp_path, capsys):
    sp = speech.synthesize(pipeline.syllables(TEXT), engine="fastspeech2")
    rec = tmp_path / "rec.wav"
    sf.write(rec, sp.audio, sp.sample_rate)
    code = cli.main(["fap", "北京是中国的首都，也是城市。", "--audio", str(rec), "-o",
                     str(tmp_path / "x.fap")])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "does not seem to say this text" in err[0]
    assert not (tmp_path / "x.fap").exists()


def test_render_align_retimes_a_timeline_to_a_recording(tmp_path, crystal, shared):
    """``ttvs render T.json --audio REC --align``: the timeline's syllables on the recording."""
    _, _, _, want = crystal
    wav = shared / "data" / "crystal-ttvs" / "demoPutonghua.wav"
    tl = tmp_path / "t.json"
    pinyin = "zhei4 ge4 shi1 ge1 shi4 yi1 ge4 ce4 shi4"
    assert cli.main(["fap", "--pinyin", pinyin, "--engine", "silent", "-o",
                     str(tmp_path / "t.fap"), "--visemes", str(tl)]) == 0  # fmt: skip
    anim = pipeline.animation_from_file(tl, audio=wav, align=True)
    med, p90 = _errors(anim.speech.timeline.syllable_spans(), want)
    assert med <= 0.02 and p90 <= 0.06
    assert anim.speech.timeline.engine == "aligned"
    assert anim.track.duration_s <= anim.speech.timeline.duration_s
    with pytest.raises(UsageError, match="--audio"):
        pipeline.animation_from_file(tl, align=True)
