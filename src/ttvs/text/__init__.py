"""ttvs.text: the text front end -- Chinese text (or pinyin) -> :class:`~ttvs.types.Syllable` s.

Public API (the pipeline and the CLI use only these):

- :func:`analyze` -- text -> syllables: normalization, punctuation -> breaks, polyphone-aware
  hanzi -> pinyin, initial/final split. Latin letters and other scripts are skipped with a
  logging warning (see :mod:`ttvs.text.frontend`).
- :func:`parse_pinyin` -- pinyin input mode (``ni3 hao3``, ``lv4``/``lü4``/``lu:4``).
- :func:`per_char_pinyin` -- one token per non-space character, no normalization.
- :func:`format_pinyin` -- syllables as one printable line; :func:`tone_marks` ni3 -> nǐ.
- :data:`SYLLABLES`, :func:`split_pinyin` -- the Mandarin syllable inventory and its split.
- :data:`MAX_TEXT_CHARS` -- the input length limit.
"""

from ttvs.text.frontend import (
    MAX_TEXT_CHARS,
    analyze,
    format_pinyin,
    per_char_pinyin,
    tone_marks,
)
from ttvs.text.normalize import normalize
from ttvs.text.pinyin_input import parse_pinyin
from ttvs.text.syllable import SYLLABLES, split_pinyin

__all__ = [
    "MAX_TEXT_CHARS",
    "SYLLABLES",
    "analyze",
    "format_pinyin",
    "normalize",
    "parse_pinyin",
    "per_char_pinyin",
    "split_pinyin",
    "tone_marks",
]
