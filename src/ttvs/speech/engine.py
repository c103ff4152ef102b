"""The speech-engine interface, the engine registry, and the timeline builder all engines share.

Every engine turns syllables into a :class:`~ttvs.types.Speech` whose timeline is contiguous from
0 to ``duration_s``. Engines count time in integer *ticks* (audio samples, or microseconds for the
``silent`` engine) and convert to seconds once, through :mod:`ttvs.timebase`, so boundaries never
drift and the last one equals the audio length exactly.

>>> from ttvs.types import Syllable
>>> b = SpanBuilder(rate=1000)
>>> b.pause(150)
>>> b.add("initial", 0, 40); b.add("final", 0, 200)
>>> b.pause(0); b.pause(250)
>>> tl = b.timeline((Syllable("你", "ni3", "n", "i", 3),), engine="demo")
>>> [(p.label, p.start_s, p.end_s) for p in tl.phones]
[('sil', 0.0, 0.15), ('n', 0.15, 0.19), ('i', 0.19, 0.39), ('sil', 0.39, 0.64)]
>>> tl.duration_s
0.64
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ttvs import resources, timebase
from ttvs.errors import EngineError, RangeError
from ttvs.registry import Registry
from ttvs.types import Break, Phone, PhoneKind, Speech, SpeechOptions, Syllable, Timeline

log = logging.getLogger(__name__)

#: Label of every pause phone.
PAUSE_LABEL = "sil"

#: Accepted range of ``SpeechOptions.rate``, ``.pitch`` and ``.energy`` (factors).
OPTION_RANGE = (0.25, 4.0)


@dataclass(frozen=True)
class Capabilities:
    """What an engine can do and needs, declared by the engine instead of being inferred from
    its name by the callers (CLI, pipeline, web).

    >>> Capabilities().server_safe, Capabilities(reads_files=True).server_safe
    (True, False)
    """

    makes_audio: bool = True  #: returns audio (``silent`` gives timing only)
    needs_text: bool = True  #: needs syllables (``aligned`` can take them from its alignment)
    reads_files: bool = False  #: reads user files by path (``SpeechOptions.audio_path``, ...)

    @property
    def server_safe(self) -> bool:
        """May be offered to remote clients (it reads no files by path)."""
        return not self.reads_files


class Engine(Protocol):
    """What a speech engine offers. Instances are created once and reused (models stay loaded)."""

    name: str
    sample_rate: int | None
    capabilities: Capabilities

    def synthesize(self, syllables: Sequence[Syllable], options: SpeechOptions) -> Speech:
        """Syllables -> audio and the timeline that describes it."""
        ...


#: Engine classes by name; ``ENGINES.get(name)()`` builds one.
ENGINES: Registry[type] = Registry("speech engine")


def capabilities(name: str) -> Capabilities:
    """The declared :class:`Capabilities` of the engine called ``name`` (without building it).

    >>> capabilities("silent").makes_audio, capabilities("aligned").server_safe
    (False, False)
    """
    return getattr(ENGINES.get(name), "capabilities", Capabilities())


def pause_table() -> dict[str, float]:
    """Pause durations in seconds from ``data/speech/durations.toml`` (``[pause_s]``)."""
    return resources.load_toml("speech/durations.toml")["pause_s"]


def pause_after(brk: Break) -> float:
    """Seconds of silence a boundary of strength ``brk`` gets at speaking rate 1.

    >>> pause_after(Break.WORD), pause_after(Break.SENTENCE) > pause_after(Break.PHRASE) > 0
    (0.0, True)
    """
    table = pause_table()
    return {
        Break.NONE: 0.0,
        Break.WORD: 0.0,
        Break.PHRASE: table["phrase"],
        Break.SENTENCE: table["sentence"],
        Break.PARAGRAPH: table["paragraph"],
    }[Break(brk)]


def check_options(options: SpeechOptions) -> None:
    """Raise :class:`UsageError` when rate, pitch or energy is outside :data:`OPTION_RANGE`."""
    lo, hi = OPTION_RANGE
    for name in ("rate", "pitch", "energy"):
        value = getattr(options, name)
        if not (isinstance(value, int | float) and lo <= value <= hi):
            raise RangeError(name, value, f"a number from {lo:g} to {hi:g}")


class SpanBuilder:
    """Collects contiguous phone spans in integer ticks and turns them into a :class:`Timeline`.

    Parameters
    ----------
    rate : int
        Ticks per second (the audio sample rate, or 1_000_000 for a tick of 1 us).

    Notes
    -----
    ``add`` with the same kind and syllable as the last span extends it (a model's zero-initial
    ``^`` and the final that follows become one final). ``pause`` merges with a preceding pause and
    ignores zero lengths, so adjacent silences become one pause phone.
    """

    def __init__(self, rate: int) -> None:
        self.rate = int(rate)
        self._kinds: list[str] = []
        self._sylls: list[int | None] = []
        self._lens: list[int] = []

    @property
    def total(self) -> int:
        """Ticks collected so far."""
        return sum(self._lens)

    def add(self, kind: PhoneKind, syllable: int, n: int) -> None:
        """Append ``n >= 0`` ticks of syllable ``syllable``'s initial or final."""
        n = max(int(n), 0)
        if self._kinds and self._kinds[-1] == kind and self._sylls[-1] == syllable:
            self._lens[-1] += n
            return
        self._kinds.append(kind)
        self._sylls.append(syllable)
        self._lens.append(n)

    def pause(self, n: int) -> None:
        """Append ``n`` ticks of silence (merged into a preceding pause; nothing if ``n <= 0``)."""
        n = int(n)
        if n <= 0:
            return
        if self._kinds and self._kinds[-1] == "pause":
            self._lens[-1] += n
            return
        self._kinds.append("pause")
        self._sylls.append(None)
        self._lens.append(n)

    def extend_last(self, n: int) -> None:
        """Give ``n`` more ticks to the last span (a tiny break absorbed by the final before it)."""
        if n <= 0:
            return
        if not self._lens:
            self.pause(n)
        else:
            self._lens[-1] += int(n)

    def _fix_empty(self) -> None:
        """Give every zero-length initial/final a third of a neighbour (models may predict 0
        frames for a phone at fast rates; the timeline must still show it).

        >>> b = SpanBuilder(1000); b.pause(300); b.add("initial", 0, 0); b.add("final", 0, 90)
        >>> b._fix_empty(); b._lens
        [300, 30, 60]
        """
        lens = self._lens
        for i, (kind, n) in enumerate(zip(self._kinds, lens, strict=True)):
            if kind == "pause" or n > 0:
                continue
            cands = [j for j in (i - 1, i + 1) if 0 <= j < len(lens)]
            if not cands:
                continue
            # prefer a phone of the same syllable, then any phone, then a pause
            syl = self._sylls[i]
            j = max(
                cands,
                key=lambda k: (self._sylls[k] == syl, self._kinds[k] != "pause", lens[k]),
            )
            share = lens[j] // 3
            lens[j] -= share
            lens[i] += share

    def timeline(self, syllables: Sequence[Syllable], engine: str) -> Timeline:
        """The collected spans as a :class:`Timeline` (seconds via :mod:`ttvs.timebase`)."""
        self._fix_empty()
        phones: list[Phone] = []
        t = 0
        start_s = 0.0
        for kind, syl, n in zip(self._kinds, self._sylls, self._lens, strict=True):
            t += n
            end_s = float(timebase.samples_to_seconds(t, self.rate))
            if kind == "pause":
                label = PAUSE_LABEL
            else:
                s = syllables[syl]
                label = s.initial if kind == "initial" else s.final
            phones.append(Phone(kind, label, start_s, end_s, syl))  # type: ignore[arg-type]
            start_s = end_s
        return Timeline(
            syllables=tuple(syllables), phones=tuple(phones), duration_s=start_s, engine=engine
        )


def check_timeline(tl: Timeline, n_samples: int | None = None, rate: int | None = None) -> None:
    """Raise :class:`EngineError` if ``tl`` breaks the timeline invariants (a bug, not bad input).

    Contiguous from 0, in order, one final per syllable, an initial iff the syllable has one, and
    (with audio) ``duration_s == n_samples / rate``.
    """
    if not tl.phones:
        raise EngineError(f"{tl.engine}: empty timeline")
    prev = 0.0
    finals = [0] * len(tl.syllables)
    initials = [0] * len(tl.syllables)
    for p in tl.phones:
        if p.start_s != prev or p.end_s < p.start_s:
            raise EngineError(f"{tl.engine}: phones not contiguous at {p.start_s:.4f} s")
        prev = p.end_s
        if p.kind == "final":
            finals[p.syllable] += 1
        elif p.kind == "initial":
            initials[p.syllable] += 1
    if prev != tl.duration_s:
        raise EngineError(f"{tl.engine}: phones end at {prev} s, duration is {tl.duration_s} s")
    for i, s in enumerate(tl.syllables):
        if finals[i] != 1 or initials[i] != (1 if s.initial else 0):
            raise EngineError(f"{tl.engine}: syllable {i} ({s.pinyin}) has a broken phone set")
    if n_samples is not None and rate:
        want = float(timebase.samples_to_seconds(n_samples, rate))
        if abs(want - tl.duration_s) > 1e-9:
            raise EngineError(f"{tl.engine}: timeline {tl.duration_s} s but audio {want} s")


class AudioBuffer:
    """A growing float32 buffer: amortized doubling, trimmed in place at the end, so a long
    text costs its output plus one piece, not two copies of the output.

    >>> b = AudioBuffer(4); b.append(np.ones(3, np.float32)); b.append(3); b.result().tolist()
    [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
    """

    def __init__(self, capacity: int = 1 << 16) -> None:
        self.data = np.zeros(max(int(capacity), 1), dtype=np.float32)
        self.n = 0

    def append(self, x: np.ndarray | int) -> None:
        """Append samples, or ``x`` zeros when ``x`` is an int."""
        m = int(x) if isinstance(x, int) else len(x)
        if self.n + m > len(self.data):
            self.data.resize(max(2 * len(self.data), self.n + m), refcheck=False)
        self.data[self.n : self.n + m] = 0.0 if isinstance(x, int) else x
        self.n += m

    def result(self) -> np.ndarray:
        """The samples, shape ``(n,)``; the buffer is not usable afterwards."""
        self.data.resize(self.n, refcheck=False)
        return self.data
