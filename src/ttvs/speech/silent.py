"""The ``silent`` engine: a rule-based duration model, no audio.

Durations come from ``data/speech/durations.toml`` (measured on the fastspeech2 voice): an
initial's length depends on its manner of articulation (unaspirated stops shortest); a final's on
its spoken tone (after sandhi; 3 longest, 5 shortest) and position (lengthened before a word,
phrase or sentence boundary); pauses on the boundary strength. ``SpeechOptions.rate`` divides
every duration.

>>> from ttvs.speech.pinyin import syllable
>>> from ttvs.types import Break
>>> sp = SilentEngine().synthesize([syllable("ni3"), syllable("hao3", break_after=Break.SENTENCE)])
>>> [(p.label, round(p.end_s - p.start_s, 4)) for p in sp.timeline.phones]
[('sil', 0.17), ('n', 0.044), ('i', 0.157), ('h', 0.041), ('ao', 0.2432), ('sil', 0.17)]
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

from ttvs import resources
from ttvs.speech import sandhi
from ttvs.speech.engine import ENGINES, Capabilities, SpanBuilder, pause_after, pause_table
from ttvs.types import Break, Speech, SpeechOptions, Syllable

#: Ticks per second of the silent engine's timeline (1 us: far below any frame rate).
TICKS_PER_S = 1_000_000

_BREAK_KEY = {Break.WORD: "word", Break.PHRASE: "phrase", Break.SENTENCE: "sentence",
              Break.PARAGRAPH: "paragraph"}  # fmt: skip


@cache
def _tables() -> tuple[dict[str, float], dict[int, float], dict[int, float]]:
    """(initial -> s, tone -> s, break -> lengthening factor) from the data file."""
    data = resources.load_toml("speech/durations.toml")
    manner = data["initial_manner"]
    initial_s = {ini: float(data["initial_s"][m]) for ini, m in manner.items()}
    final_s = {int(t): float(v) for t, v in data["final_s"].items()}
    lengthen = {int(b): float(data["final_lengthening"][k]) for b, k in _BREAK_KEY.items()}
    lengthen[int(Break.NONE)] = 1.0
    return initial_s, final_s, lengthen


@ENGINES.register("silent")
class SilentEngine:
    """Timing only: ``Speech.audio`` is None. Fast (a dict look-up per phone)."""

    name = "silent"
    capabilities = Capabilities(makes_audio=False)
    sample_rate: int | None = None

    def synthesize(
        self, syllables: Sequence[Syllable], options: SpeechOptions | None = None
    ) -> Speech:
        """Syllables -> a timeline from the duration model."""
        options = options or SpeechOptions()
        initial_s, final_s, lengthen = _tables()
        pauses = pause_table()
        k = TICKS_PER_S / float(options.rate)
        b = SpanBuilder(TICKS_PER_S)
        b.pause(round(pauses["leading"] * k))
        last = len(syllables) - 1
        tones = sandhi.surface_tones(syllables)  # the tones as spoken set the lengths
        for i, s in enumerate(syllables):
            if s.initial:
                b.add("initial", i, round(initial_s.get(s.initial, 0.07) * k))
            brk = int(s.break_after) if i < last else int(Break.SENTENCE)
            b.add("final", i, round(final_s.get(tones[i], 0.16) * lengthen[brk] * k))
            if i < last:
                b.pause(round(pause_after(s.break_after) * k))
        b.pause(round(pauses["trailing"] * k))
        return Speech(timeline=b.timeline(syllables, self.name))
