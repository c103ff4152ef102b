"""The ``aligned`` engine: the user's own recording plus its timing.

``SpeechOptions.audio_path`` is a WAV/FLAC/OGG file (read with soundfile, mixed to mono, returned
as-is at its own sample rate). ``SpeechOptions.alignment_path`` is one of

* a Praat **TextGrid** (Praat, Montreal Forced Aligner): the syllable tier is the interval tier
  whose labels look most like pinyin syllables (tier names do not matter); empty, ``sil``, ``sp``
  intervals are pauses. Another interval tier with more intervals is taken as a phone tier: a
  syllable containing two or more of its intervals has its initial end where the first ends.
* our **JSON** timeline (``ttvs fap --visemes``): ``"syllables": [{"pinyin", "start_s",
  "end_s"}, ...]`` and optionally ``"phones": [{"kind", "label", "start_s", "end_s"}]``, whose
  initials give the initial/final split.
* a **Crystal TTVS** syllable file (``pinyin pause_before_s duration_s word_flag tone ...`` per
  line, ``#`` comments): syllable ``k`` starts after the previous one's end plus its pause.

**Split rule** for syllables without an initial time: the initial takes the share the ``silent``
duration model gives it (``initial_s / (initial_s + final_s[tone])``), at most 35 % of the
syllable; zero-initial syllables are all final.

**Matching:** the alignment's syllables must match the text's, in order, by toneless pinyin
(colloquial doublets such as zhe/zhei in ``data/speech/variants.toml`` count as equal); the
first mismatch is reported. With **no syllables** (empty text) the alignment's own pinyin defines
them, with a phrase boundary where a pause of 0.2 s or more follows.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from ttvs import resources, timebase
from ttvs.errors import DataFileError, InputError, UsageError
from ttvs.kernel import jsonio
from ttvs.kernel.audio import read_audio
from ttvs.speech import pinyin as py
from ttvs.speech.engine import ENGINES, Capabilities, SpanBuilder
from ttvs.types import Break, Speech, SpeechOptions, Syllable

log = logging.getLogger(__name__)

#: Labels that mean silence in alignment tiers.
SILENCE_LABELS = frozenset({"", "sil", "sp", "spn", "pau", "<sil>", "<eps>", "#", "silence", "_"})

#: Longest share of a syllable its initial gets under the split rule.
MAX_INITIAL_SHARE = 0.35

#: A pause at least this long after a syllable becomes a PHRASE boundary when the alignment
#: defines the syllables.
PHRASE_PAUSE_S = 0.2


@dataclass(frozen=True)
class AlignedSyllable:
    """One timed syllable read from an alignment file."""

    pinyin: str  #: as written (tone digit optional)
    start_s: float
    end_s: float
    initial_end_s: float | None = None  #: end of the initial, when the file says


# -- alignment readers --------------------------------------------------------------------------


def _looks_like_pinyin(label: str) -> bool:
    try:
        toneless, _ = py.split_tone(label)
        py.split(toneless)
    except (InputError, IndexError):
        return False
    return True


def read_textgrid(path: Path) -> list[AlignedSyllable]:
    """Syllables (and initial ends from a phone tier) from a Praat TextGrid."""
    from praatio import textgrid
    from praatio.data_classes.interval_tier import IntervalTier

    try:
        tg = textgrid.openTextgrid(str(path), includeEmptyIntervals=False, reportingMode="silence")
    except Exception as exc:  # praatio raises a zoo of types for broken files
        raise DataFileError(path, f"not a readable TextGrid: {exc}") from None
    tiers = [t for t in tg.tiers if isinstance(t, IntervalTier)]
    scored = []
    for t in tiers:
        labels = [
            e.label.strip() for e in t.entries if e.label.strip().lower() not in SILENCE_LABELS
        ]
        if labels:
            frac = sum(_looks_like_pinyin(x) for x in labels) / len(labels)
            scored.append((frac, -len(labels), t))
    if not scored or max(s[0] for s in scored) < 0.8:
        raise DataFileError(path, "no interval tier of pinyin syllables (like 'ni3', 'hao3')")
    scored.sort(key=lambda s: (s[0], s[1]), reverse=True)
    syl_tier = scored[0][2]
    entries = [e for e in syl_tier.entries if e.label.strip().lower() not in SILENCE_LABELS]
    phone_tiers = [t for t in tiers if t is not syl_tier and len(t.entries) > len(entries)]
    phones = phone_tiers[0].entries if phone_tiers else []
    out = []
    for e in entries:
        inside = [p for p in phones if p.start >= e.start - 1e-3 and p.end <= e.end + 1e-3]
        ini_end = inside[0].end if len(inside) >= 2 else None
        out.append(AlignedSyllable(e.label.strip(), float(e.start), float(e.end), ini_end))
    return out


def read_json(path: Path, text: str) -> list[AlignedSyllable]:
    """Syllables from our own timeline JSON (``ttvs fap --visemes``)."""
    try:
        doc = jsonio.loads(text)
        rows = doc["syllables"]
        phones = doc.get("phones", [])
        initials = [
            (float(p["start_s"]), float(p["end_s"])) for p in phones if p.get("kind") == "initial"
        ]
        out = []
        for n, r in enumerate(rows):
            s0, s1 = float(r["start_s"]), float(r["end_s"])
            if not (math.isfinite(s0) and math.isfinite(s1)) or s0 < 0 or s1 <= s0:
                raise DataFileError(path, f"bad times start_s={s0!r} end_s={s1!r}", f"syllable {n}")
            ini = next((e for s, e in initials if abs(s - s0) < 1e-6 and e <= s1 + 1e-9), None)
            out.append(AlignedSyllable(str(r["pinyin"]), s0, s1, ini))
    except (ValueError, KeyError, TypeError, AttributeError, OverflowError) as exc:
        raise DataFileError(path, f"not a ttvs timeline JSON ({str(exc)[:80]})") from None
    return out


def read_crystal(path: Path, text: str) -> list[AlignedSyllable]:
    """Syllables from a Crystal TTVS file: ``pinyin pause_before_s duration_s flag tone ...``."""
    out = []
    t = 0.0
    for n, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        cols = line.split()
        try:
            pause, dur = float(cols[1]), float(cols[2])
            tone = int(cols[4]) if len(cols) > 4 else 5
        except (IndexError, ValueError):
            raise DataFileError(path, "expected 'pinyin pause_s duration_s flag tone'", n) from None
        if not (math.isfinite(pause) and math.isfinite(dur)) or pause < 0 or dur <= 0:
            raise DataFileError(path, f"bad pause {cols[1]} / duration {cols[2]}", n)
        toneless, _ = py.split_tone(cols[0])
        t += pause
        out.append(AlignedSyllable(f"{toneless}{tone if 1 <= tone <= 5 else 5}", t, t + dur))
        t += dur
    return out


def read_alignment(path: str | Path) -> list[AlignedSyllable]:
    """Any supported alignment file, recognized by its content."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"alignment file not found: {p}")
    raw = p.read_bytes()
    try:
        text = raw.decode("utf-8-sig") if not raw.startswith((b"\xff\xfe", b"\xfe\xff")) else ""
    except UnicodeDecodeError:
        raise DataFileError(p, "not a text file (TextGrid, JSON or Crystal .txt)") from None
    if not text or "ooTextFile" in text[:200]:
        sylls = read_textgrid(p)
    elif text.lstrip().startswith("{"):
        sylls = read_json(p, text)
    else:
        sylls = read_crystal(p, text)
    if not sylls:
        raise DataFileError(p, "no syllables in the alignment")
    return sylls


# -- matching and timeline ----------------------------------------------------------------------


@cache
def _variant_key() -> dict[str, str]:
    key = {}
    for group in resources.load_toml("speech/variants.toml")["classes"]:
        for spelling in group:
            key[spelling] = group[0]
    return key


def _same(a: str, b: str) -> bool:
    ka, kb = py.normalize(a).rstrip("12345"), py.normalize(b).rstrip("12345")
    k = _variant_key()
    return k.get(ka, ka) == k.get(kb, kb)


def match(syllables: Sequence[Syllable], aligned: Sequence[AlignedSyllable], path: str) -> None:
    """Raise :class:`InputError` at the first syllable that does not match the alignment."""
    for k, (s, a) in enumerate(zip(syllables, aligned, strict=False)):
        if not _same(s.pinyin, a.pinyin):
            raise InputError(
                f"{path}: syllable {k + 1} is {a.pinyin!r} in the alignment but {s.pinyin!r} "
                f"({s.text}) in the text"
            )
    if len(syllables) != len(aligned):
        raise InputError(
            f"{path}: the alignment has {len(aligned)} syllables, the text {len(syllables)}"
        )


def syllables_from_alignment(aligned: Sequence[AlignedSyllable]) -> tuple[Syllable, ...]:
    """Syllables defined by the alignment's pinyin (used when the text is empty)."""
    out = []
    for k, a in enumerate(aligned):
        nxt = aligned[k + 1].start_s if k + 1 < len(aligned) else None
        brk = (
            Break.SENTENCE
            if nxt is None
            else (Break.PHRASE if nxt - a.end_s >= PHRASE_PAUSE_S else Break.WORD)
        )
        try:
            out.append(py.syllable(a.pinyin, break_after=brk))
        except InputError as exc:
            raise InputError(f"alignment syllable {k + 1}: {exc}") from None
    return tuple(out)


@cache
def _rule_shares() -> tuple[dict[str, float], dict[int, float]]:
    data = resources.load_toml("speech/durations.toml")
    ini = {i: float(data["initial_s"][m]) for i, m in data["initial_manner"].items()}
    fin = {int(t): float(v) for t, v in data["final_s"].items()}
    return ini, fin


def initial_share(s: Syllable) -> float:
    """Fraction of a syllable its initial gets under the split rule (0 for zero initials).

    >>> from ttvs.speech.pinyin import syllable
    >>> round(initial_share(syllable("ba1")), 3), initial_share(syllable("a1"))
    (0.169, 0.0)
    """
    if not s.initial:
        return 0.0
    ini, fin = _rule_shares()
    a = ini.get(s.initial, 0.07)
    return min(MAX_INITIAL_SHARE, a / (a + fin.get(s.tone, 0.16)))


@ENGINES.register("aligned")
class AlignedEngine:
    """Timing from an alignment file, audio from the user's recording (any sample rate)."""

    name = "aligned"
    capabilities = Capabilities(needs_text=False, reads_files=True)
    sample_rate: int | None = None  #: the recording's

    def synthesize(
        self, syllables: Sequence[Syllable], options: SpeechOptions | None = None
    ) -> Speech:
        """Read ``options.audio_path`` and ``options.alignment_path``; see the module docstring."""
        options = options or SpeechOptions()
        if not options.audio_path:
            raise UsageError("the aligned engine needs --audio FILE (and the text, or --alignment)")
        if not options.alignment_path and not syllables:
            raise UsageError(
                "--audio without --alignment needs the text the recording says "
                "(or give --alignment FILE)"
            )
        audio, rate = read_audio(options.audio_path)
        if not options.alignment_path:
            return self._auto(syllables, audio, rate)
        aligned = read_alignment(options.alignment_path)
        if not syllables:
            syllables = syllables_from_alignment(aligned)
        else:
            match(syllables, aligned, str(options.alignment_path))
        n_audio = len(audio)
        duration_s = float(timebase.samples_to_seconds(n_audio, rate))
        if aligned[0].start_s >= duration_s:
            raise InputError(
                f"{options.alignment_path}: the alignment starts at {aligned[0].start_s:g} s, "
                f"after the end of the audio ({duration_s:.3f} s)"
            )
        if aligned[-1].end_s > duration_s + 0.05:
            log.warning("alignment ends at %.3f s, audio at %.3f s: clipped", aligned[-1].end_s,
                        duration_s)  # fmt: skip
        spans = SpanBuilder(rate)
        t = 0  # samples placed so far
        smp = lambda x: min(n_audio, max(0, timebase.seconds_to_samples(x, rate)))  # noqa: E731
        for i, (s, a) in enumerate(zip(syllables, aligned, strict=True)):
            start, end = max(t, smp(a.start_s)), smp(a.end_s)
            end = max(end, start)
            spans.pause(start - t)
            if s.initial:
                if a.initial_end_s is not None:
                    cut = min(max(smp(a.initial_end_s), start), end)
                else:
                    cut = start + int(round((end - start) * initial_share(s)))
                spans.add("initial", i, cut - start)
                start = cut
            spans.add("final", i, end - start)
            t = end
        spans.pause(n_audio - t)
        return Speech(spans.timeline(syllables, self.name), audio, rate)

    def _auto(self, syllables: Sequence[Syllable], audio: np.ndarray, rate: int) -> Speech:
        """No alignment file: align the recording to the text (see :mod:`.autoalign`)."""
        from ttvs.speech import autoalign

        result = autoalign.align(audio, rate, syllables)
        tl = dataclasses.replace(result.timeline, confidence=result.confidence)
        return Speech(tl, audio, rate)
