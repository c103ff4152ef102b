"""The aligned engine: a user's recording plus TextGrid / JSON / Crystal timing."""

from __future__ import annotations

import json

import numpy as np
import pytest
import soundfile as sf
from speech_helpers import assert_timeline_ok

from ttvs import speech, text
from ttvs.errors import DataFileError, InputError, UsageError
from ttvs.speech import aligned
from ttvs.speech.pinyin import split
from ttvs.types import SpeechOptions

CRYSTAL_TEXT = "这个是个是一个测试"


@pytest.fixture(scope="module")
def crystal(shared):
    d = shared / "data" / "crystal-ttvs"
    return SpeechOptions(
        audio_path=str(d / "demoPutonghua.wav"), alignment_path=str(d / "demoPutonghua.txt")
    )


def test_crystal_demo_with_its_text(crystal):
    sp = speech.synthesize(text.analyze(CRYSTAL_TEXT), engine="aligned", options=crystal)
    assert_timeline_ok(sp, edges=False)  # the recording starts with speech
    assert sp.sample_rate == 16000 and sp.timeline.engine == "aligned"
    assert sp.timeline.duration_s == pytest.approx(5.49, abs=0.01)
    # the file's timing: syllable k starts after the pauses and durations before it
    rows = [ln.split() for ln in open(crystal.alignment_path, encoding="utf-8")
            if ln.strip() and not ln.startswith("#")]  # fmt: skip
    t = 0.0
    for k, r in enumerate(rows):
        t += float(r[1])
        start, end = sp.timeline.syllable_span(k)
        assert start == pytest.approx(t, abs=1 / 16000)
        t += float(r[2])
        assert end == pytest.approx(t, abs=1 / 16000)
    # text pinyin (dictionary tones, 这 = zhe4) is kept, alignment's zhei matched as a variant
    assert sp.timeline.syllables[0].pinyin == "zhe4"


def test_crystal_demo_without_text_uses_its_pinyin(crystal):
    sp = speech.synthesize((), engine="aligned", options=crystal)
    assert_timeline_ok(sp, edges=False)
    assert [s.pinyin for s in sp.timeline.syllables] == [
        "zhei4", "ge4", "shi1", "ge1", "shi4", "yi1", "ge4", "ce4", "shi4"]  # fmt: skip
    assert sp.timeline.syllables[0].break_after >= 2  # a 0.3 s pause follows: a phrase break


def test_crystal_onsets_follow_the_audio_energy(crystal):
    sp = speech.synthesize((), engine="aligned", options=crystal)
    env = np.abs(sp.audio)
    loud = np.percentile(env, 99)
    for p in sp.timeline.phones:
        if p.kind == "final":
            seg = env[round(p.start_s * 16000) : round(p.end_s * 16000)]
            assert seg.max() > 0.2 * loud


def write_wav(path, seconds=2.0, rate=22050):
    t = np.arange(int(seconds * rate)) / rate
    sf.write(path, (0.3 * np.sin(2 * np.pi * 220 * t)).astype(np.float32), rate)
    return path


def write_textgrid(path, sylls, phones=None, names=("words", "phones"), end=2.0):
    from praatio import textgrid

    tg = textgrid.Textgrid()
    tg.addTier(textgrid.IntervalTier(names[0], sylls, 0, end))
    if phones:
        tg.addTier(textgrid.IntervalTier(names[1], phones, 0, end))
    tg.save(str(path), format="long_textgrid", includeBlankSpaces=True)
    return path


def test_textgrid_from_praatio(tmp_path):
    wav = write_wav(tmp_path / "rec.wav")
    sylls = [(0.2, 0.5, "ni3"), (0.5, 0.9, "hao3"), (1.2, 1.6, "shi4"), (1.6, 1.9, "jie4")]
    phones = [(0.2, 0.28, "n"), (0.28, 0.5, "i3"), (0.5, 0.62, "h"), (0.62, 0.9, "ao3"),
              (1.2, 1.3, "sh"), (1.3, 1.6, "iii4"), (1.6, 1.7, "j"), (1.7, 1.9, "ie4")]  # fmt: skip
    # tier names that do not say what they are: the engine finds the pinyin tier by its labels
    grid = write_textgrid(tmp_path / "rec.TextGrid", sylls, phones, names=("B", "A"))
    opts = SpeechOptions(audio_path=str(wav), alignment_path=str(grid))
    sp = speech.synthesize(text.analyze("你好，世界"), engine="aligned", options=opts)
    assert_timeline_ok(sp)
    assert sp.sample_rate == 22050 and sp.timeline.duration_s == 2.0
    ph = [(p.kind, p.label, round(p.start_s, 4), round(p.end_s, 4)) for p in sp.timeline.phones]
    assert ph == [
        ("pause", "sil", 0.0, 0.2),
        ("initial", "n", 0.2, 0.28), ("final", "i", 0.28, 0.5),
        ("initial", "h", 0.5, 0.62), ("final", "ao", 0.62, 0.9),
        ("pause", "sil", 0.9, 1.2),
        ("initial", "sh", 1.2, 1.3), ("final", "-i", 1.3, 1.6),
        ("initial", "j", 1.6, 1.7), ("final", "ie", 1.7, 1.9),
        ("pause", "sil", 1.9, 2.0),
    ]  # fmt: skip


def test_textgrid_without_phone_tier_uses_split_rule(tmp_path):
    wav = write_wav(tmp_path / "rec.wav")
    grid = write_textgrid(tmp_path / "s.TextGrid", [(0.1, 0.5, "ba1"), (0.5, 0.9, "a1")])
    opts = SpeechOptions(audio_path=str(wav), alignment_path=str(grid))
    sp = speech.synthesize(text.parse_pinyin("ba1 a1"), engine="aligned", options=opts)
    assert_timeline_ok(sp)
    ini = next(p for p in sp.timeline.phones if p.kind == "initial")
    share = (ini.end_s - ini.start_s) / 0.4
    assert share == pytest.approx(aligned.initial_share(sp.timeline.syllables[0]), abs=1e-3)
    assert 0.1 < share <= aligned.MAX_INITIAL_SHARE


def test_mismatching_textgrid_names_the_syllable(tmp_path):
    wav = write_wav(tmp_path / "rec.wav")
    grid = write_textgrid(tmp_path / "bad.TextGrid", [(0.1, 0.5, "ni3"), (0.5, 0.9, "hao3")])
    opts = SpeechOptions(audio_path=str(wav), alignment_path=str(grid))
    with pytest.raises(InputError, match=r"syllable 2 is 'hao3'.*'men5'"):
        speech.synthesize(text.analyze("你们"), engine="aligned", options=opts)
    with pytest.raises(InputError, match="2 syllables, the text 3"):
        speech.synthesize(text.analyze("你好吗"), engine="aligned", options=opts)


def test_json_timeline_round_trip(tmp_path, sylls):
    src = speech.synthesize(sylls("今天天气很好"), engine="silent")
    doc = {
        "syllables": [
            {"text": s.text, "pinyin": s.pinyin, "start_s": a, "end_s": b}
            for k, s in enumerate(src.timeline.syllables)
            for a, b in [src.timeline.syllable_span(k)]
        ],
        "phones": [
            {"kind": p.kind, "label": p.label, "start_s": p.start_s, "end_s": p.end_s}
            for p in src.timeline.phones
        ],
    }
    path = tmp_path / "t.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    wav = write_wav(tmp_path / "rec.wav", seconds=src.timeline.duration_s, rate=16000)
    opts = SpeechOptions(audio_path=str(wav), alignment_path=str(path))
    sp = speech.synthesize(src.timeline.syllables, engine="aligned", options=opts)
    assert_timeline_ok(sp)
    for a, b in zip(src.timeline.phones, sp.timeline.phones, strict=True):
        assert (a.kind, a.label, a.syllable) == (b.kind, b.label, b.syllable)
        assert b.start_s == pytest.approx(a.start_s, abs=1 / 16000)


def test_missing_and_non_audio_files(tmp_path, crystal):
    align = crystal.alignment_path
    opts = SpeechOptions(audio_path=str(tmp_path / "nope.wav"), alignment_path=align)
    with pytest.raises(InputError, match="audio file not found"):
        speech.synthesize((), engine="aligned", options=opts)
    junk = tmp_path / "junk.wav"
    junk.write_text("this is not audio")
    opts = SpeechOptions(audio_path=str(junk), alignment_path=crystal.alignment_path)
    with pytest.raises(InputError, match="not a readable audio file") as info:
        speech.synthesize((), engine="aligned", options=opts)
    assert "\n" not in str(info.value)
    with pytest.raises(UsageError, match="--audio"):
        speech.synthesize((), engine="aligned", options=SpeechOptions(audio_path=str(junk)))


def test_broken_alignment_files(tmp_path, crystal):
    bad = tmp_path / "bad.txt"
    bad.write_text("zhei 0.0 abc 1 4\n", encoding="utf-8")
    opts = SpeechOptions(audio_path=crystal.audio_path, alignment_path=str(bad))
    with pytest.raises(DataFileError, match=r"bad.txt \(1\)"):
        speech.synthesize((), engine="aligned", options=opts)
    grid = write_textgrid(tmp_path / "x.TextGrid", [(0.1, 0.5, "hello"), (0.5, 0.9, "world")])
    opts = SpeechOptions(audio_path=crystal.audio_path, alignment_path=str(grid))
    with pytest.raises(DataFileError, match="no interval tier of pinyin"):
        speech.synthesize((), engine="aligned", options=opts)
    late = write_textgrid(tmp_path / "late.TextGrid", [(9.0, 9.5, "ni3")], end=10.0)
    opts = SpeechOptions(audio_path=crystal.audio_path, alignment_path=str(late))
    with pytest.raises(InputError, match="after the end of the audio"):
        speech.synthesize((), engine="aligned", options=opts)


def test_pinyin_split_agrees_with_the_text_stage():
    for py in text.SYLLABLES:
        s = text.parse_pinyin(f"{py}1")[0]
        assert split(py) == (s.initial, s.final), py
