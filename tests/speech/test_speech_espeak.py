"""The espeak engine: our pinyin in, a timeline that matches its audio out."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
from speech_helpers import assert_timeline_ok, span_rms

from ttvs import speech, text
from ttvs.speech import espeak
from ttvs.speech.pinyin import syllable
from ttvs.types import Break, SpeechOptions


def test_paragraph_timeline(espeak_paragraph):
    sp = espeak_paragraph
    assert sp.sample_rate == 22050 and sp.timeline.engine == "espeak"
    assert_timeline_ok(sp)


def test_pauses_quiet_finals_loud(espeak_paragraph):
    sp = espeak_paragraph
    finals = [span_rms(sp, p) for p in sp.timeline.phones if p.kind == "final"]
    pauses = [span_rms(sp, p) for p in sp.timeline.phones if p.kind == "pause"]
    assert len(pauses) >= 4
    assert max(pauses) < 0.1 * float(np.median(finals))
    assert min(finals) > 0.02


def test_polyphones_follow_our_pinyin():
    # 银行行长: eSpeak's own reading of the hanzi gets 行 wrong; we send the pinyin we resolved
    sy = [syllable(p, break_after=Break.WORD) for p in ("yin2", "hang2", "hang2", "zhang3")]
    ini, fin = zip(*[espeak.mnemonics(s, s.tone) for s in sy], strict=True)
    assert fin[1] == fin[2] == "'A35N" and ini[3] == "ts."
    other = espeak.mnemonics(syllable("xing2"), 2)
    assert other == ("S;", "'i35N")


def test_timeline_initials_match_events(sylls):
    sp = speech.synthesize(sylls("是不是"), engine="espeak")
    assert_timeline_ok(sp)
    # 不 before 是 (tone 4) -> bu2 in the voice; the timeline keeps bu4
    assert [s.pinyin for s in sp.timeline.syllables] == ["shi4", "bu4", "shi4"]
    assert speech.surface_tones(sp.timeline.syllables) == [4, 5, 4]
    ini = [p for p in sp.timeline.phones if p.kind == "initial"]
    assert [p.label for p in ini] == ["sh", "b", "sh"]
    assert all(0.01 < p.end_s - p.start_s < 0.2 for p in ini)


def test_rate_makes_it_faster(sylls):
    sy = sylls("今天天气很好，我们一起去公园散步吧。")
    base = speech.synthesize(sy, engine="espeak").timeline.duration_s
    fast = speech.synthesize(sy, engine="espeak", options=SpeechOptions(rate=2.0))
    assert_timeline_ok(fast)
    assert fast.timeline.duration_s < 0.7 * base


def test_every_mandarin_syllable_has_espeak_phonemes():
    for py in text.SYLLABLES:
        for tone in (1, 3, 5):
            for s in text.parse_pinyin(f"{py}{tone}"):
                ini, fin = espeak.mnemonics(s, tone)
                assert fin and "'" in fin, s


def test_every_final_is_spoken():
    """Each final of the table makes one eSpeak word with audible phonemes."""
    finals = sorted({s.final for py in text.SYLLABLES for s in text.parse_pinyin(f"{py}1")})
    sy = []
    for f in finals:
        py_ = next(p for p in text.SYLLABLES if text.parse_pinyin(f"{p}1")[0].final == f)
        sy.append(syllable(f"{py_}1", break_after=Break.PHRASE))
    sp = speech.synthesize(sy, engine="espeak")
    assert_timeline_ok(sp)
    fin = [p for p in sp.timeline.phones if p.kind == "final"]
    assert all(span_rms(sp, p) > 0.01 for p in fin)


def test_long_phrase_without_punctuation():
    base = "jin1 tian1 tian1 qi4 hen3 hao3 wo3 men5 yi4 qi3 qu4 gong1 yuan2 wan2 ba5".split()
    sy = [syllable(base[i % len(base)], break_after=Break.WORD) for i in range(200)]
    sp = speech.synthesize(sy, engine="espeak")  # eSpeak alone would split it its own way
    assert_timeline_ok(sp)
    assert max(len(r) for r in espeak.split_phrases(sy)) <= espeak.MAX_PHRASE


def test_same_text_same_bytes_whatever_came_before():
    """eSpeak NG's wavegen keeps pitch-flutter and gain statics between calls (a few samples
    more or less each time); the engine resets them, so a text gives the same bytes after any
    other text, in this process and in a fresh one."""
    sy = text.analyze("你好，世界。今天天气很好。")
    first = speech.synthesize(sy, engine="espeak")
    speech.synthesize(text.analyze("不怕风，山上有八百个标兵。"), engine="espeak")
    again = speech.synthesize(sy, engine="espeak")
    assert again.audio.tobytes() == first.audio.tobytes()
    assert again.timeline == first.timeline
    code = (
        "import sys, hashlib; from ttvs import speech, text; from ttvs.types import SpeechOptions;"
        "before = sys.argv[1:] and speech.synthesize(text.analyze(sys.argv[1]), engine='espeak',"
        " options=SpeechOptions(rate=1.4, pitch=1.3));"
        "a = speech.synthesize(text.analyze('你好，世界。今天天气很好。'), engine='espeak').audio;"
        "sys.stdout.write(hashlib.sha256(a.tobytes()).hexdigest())"
    )
    fresh = [
        subprocess.run(
            [sys.executable, "-c", code, *before], capture_output=True, text=True, check=True
        ).stdout
        for before in ([], ["八百标兵奔北坡，炮兵并排北边跑。"])
    ]
    assert fresh[0] == fresh[1] and len(fresh[0]) == 64


def test_a_second_engine_shares_the_one_initialized_library():
    """espeak_Initialize once per process: a second call (a second engine instance, as a test
    that clears the engine cache makes) left dangling phoneme pointers: garbage phoneme names,
    "espeak: No envelope", longer audio and once a crashed test worker."""
    sy = text.analyze("你好，世界。今天天气很好。")
    first = speech.get_engine("espeak")
    ref = first.synthesize(sy)
    other = espeak.EspeakEngine()
    assert other._lib is first._lib and espeak._library.cache_info().currsize == 1
    assert other.synthesize(sy).audio.tobytes() == ref.audio.tobytes()
    del other
    assert first.synthesize(sy).audio.tobytes() == ref.audio.tobytes()
