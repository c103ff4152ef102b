"""The one pinyin scheme: every stage's splitter agrees with it on every Mandarin syllable."""

from __future__ import annotations

import pytest

from ttvs.errors import InputError
from ttvs.kernel import pinyin as scheme
from ttvs.speech import pinyin as speech_pinyin
from ttvs.text.syllable import SYLLABLES, split_pinyin
from ttvs.viseme.classes import normalize_final, rules


def test_text_and_speech_splitters_agree_on_all_syllables():
    assert len(SYLLABLES) > 400
    for s in sorted(SYLLABLES):
        ini, fin = scheme.split(s)
        assert split_pinyin(s) == (ini, fin), s
        assert speech_pinyin.split(s) == (ini, fin), s
        assert ini == "" or ini in scheme.INITIALS, s
        assert fin in scheme.FINALS, s


def test_every_split_final_has_a_viseme_rule():
    finals = rules().finals
    for s in SYLLABLES:
        ini, fin = scheme.split(s)
        assert normalize_final(ini, fin) in finals, s


@pytest.mark.parametrize(
    ("initial", "written", "full"),
    [("d", "iu", "iou"), ("g", "ui", "uei"), ("l", "un", "uen"), ("j", "un", "vn"),
     ("q", "u", "v"), ("x", "uan", "van"), ("", "üe", "ve"), ("n", "ü", "v"), ("l", "ue", "ve")],
)  # fmt: skip
def test_written_finals_to_full_form(initial, written, full):
    assert scheme.full_final(initial, written) == full
    assert normalize_final(initial, written) == full


def test_speech_rejects_non_syllables():
    for bad in ("bue", "xyz", "iu", ""):
        with pytest.raises(InputError):
            speech_pinyin.split(bad)
    # the leniency of alignment files stays: syllabic nasals, ü spelled several ways
    assert speech_pinyin.split("ng") == ("", "en")
    assert speech_pinyin.split("lü") == speech_pinyin.split("lu:") == ("l", "v")
