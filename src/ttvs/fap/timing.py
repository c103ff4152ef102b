"""Visual timing of the improved mode: a visual lead, and closure/contact holds that no frame rate
loses (the paper's timing is the identity: ``--paper`` skips this module).

Three rules, applied to the coarticulated keyframes before :func:`ttvs.fap.interpolate` (the
speech engine's timeline is never changed: it describes the audio):

1. **Lead.** Articulation anticipates the acoustics: every keyframe moves ``lead_s`` earlier,
   except the utterance's first keyframe at ``t <= 0`` and its final REST at ``duration_s``.
2. **Earlier rounding.** The first keyframe of a syllable whose shape is rounded
   (``[anticipation] rounding`` in ``data/timing.toml``) moves ``rounding_ms`` earlier still,
   never closer than ``min_gap_ms`` to the keyframe before it.
3. **Holds.** A closure (``I_bpm``) or contact (``I_f``) keyframe becomes two keyframes with the
   same target, at the hold's start and end. The hold ends at the release, the end of the engine's
   initial phone, and starts at the phone's start or earlier, to last ``min_ms`` (the lips close
   before the burst); both move by the lead. It is then widened to contain ``frames`` frame
   instants at ``fps`` whatever the phase, as many as fit within ``min_ms`` (:func:`frames_for`:
   two at 25 and 30 fps, one at 12.5 and 15 fps, where two would make the closure swallow the
   vowel between two closures); the pair (or single frame) nearest the hold is chosen,
   with the hold's edges a microsecond outside the frame instants so that interpolation returns
   the target exactly there. Other keyframes that a hold overlaps are moved out of it (to
   ``min_gap_ms`` from it) or, with no room, dropped; overlapping holds of one viseme merge.

Formula 5 and the interpolations are untouched; only keyframe times change (and a hold adds one
keyframe), so a track of this module's keyframes is still exactly the paper's interpolation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np

from ttvs import resources, timebase
from ttvs.errors import UsageError
from ttvs.types import Keyframe, Timeline

#: Hold edges sit this far outside the frame instants they must cover (seconds): float rounding
#: must never put a covered frame on a transition.
_EDGE_S = 1e-6


@dataclass(frozen=True)
class HoldRule:
    """How long one viseme's target is held (see module docstring, rule 3)."""

    min_s: float  #: shortest hold, seconds
    frames: int  #: frame instants the hold contains, at frame rates where they fit in ``min_s``
    keep_faps: tuple[int, ...]  #: FAPs formula 5 does not pull for this viseme


@dataclass(frozen=True)
class TimingRules:
    """The numbers of ``data/timing.toml``."""

    lead_ms: float  #: default global lead
    rounding_s: float
    rounding: frozenset[str]
    min_gap_s: float
    holds: Mapping[str, HoldRule]

    def keep(self) -> dict[str, tuple[int, ...]]:
        """Viseme -> FAPs not pulled by formula 5 in the improved mode (``coarticulate(keep=)``)."""
        return {vid: h.keep_faps for vid, h in self.holds.items()}


@cache
def timing_rules() -> TimingRules:
    """The visual timing rules (cached)."""
    d = resources.load_toml("timing.toml")
    holds = {
        vid: HoldRule(
            min_s=float(h["min_ms"]) / 1000.0,
            frames=int(h["frames"]),
            keep_faps=tuple(int(f) for f in h["keep_faps"]),
        )
        for vid, h in d["holds"].items()
    }
    return TimingRules(
        lead_ms=float(d["lead"]["default_ms"]),
        rounding_s=float(d["anticipation"]["rounding_ms"]) / 1000.0,
        rounding=frozenset(d["anticipation"]["rounding"]),
        min_gap_s=float(d["gaps"]["min_gap_ms"]) / 1000.0,
        holds=holds,
    )


def _initial_spans(timeline: Timeline) -> dict[int, tuple[float, float]]:
    """Syllable index -> (start_s, end_s) of its timed initial phone."""
    return {
        p.syllable: (p.start_s, p.end_s)
        for p in timeline.phones
        if p.kind == "initial" and p.syllable is not None and p.end_s > p.start_s
    }


def cover_frames(a: float, b: float, fps: float, frames: int) -> tuple[float, float]:
    """The smallest widening of ``[a, b]`` that contains ``frames`` consecutive frame instants.

    Returns ``(a', b')`` with ``a' <= a``, ``b' >= b``; the covered instants (frames 0, 1, ...:
    none before the track's start) are at least ``1e-6`` s inside. Among equally small widenings
    the earlier one wins (anticipation).

    Examples
    --------
    >>> [round(x, 6) for x in cover_frames(0.05, 0.07, 25.0, 2)]  # frames at 0.04 and 0.08
    [0.039999, 0.080001]
    >>> [round(x, 6) for x in cover_frames(0.03, 0.09, 25.0, 1)]  # already holds 0.04 and 0.08
    [0.03, 0.09]
    """
    if frames <= 0:
        return a, b
    lo = max(timebase.seconds_to_frame(a, fps) - frames, 0)  # no frames before the track's first
    hi = timebase.seconds_to_frame(b, fps) + 1
    best: tuple[float, float] | None = None
    for k in range(lo, hi + 1):
        t0 = float(timebase.frame_to_seconds(k, fps)) - _EDGE_S
        t1 = float(timebase.frame_to_seconds(k + frames - 1, fps)) + _EDGE_S
        cand = (min(a, t0), max(b, t1))
        if best is None or cand[1] - cand[0] < best[1] - best[0] - 1e-12:
            best = cand
    assert best is not None
    return best


def frames_for(rule: HoldRule, fps: float) -> int:
    """Frame instants a hold covers at ``fps``: ``rule.frames``, or as many as fit in ``min_ms``.

    Two closed frames at 25 fps are 40 ms apart, well inside a natural closure; at 12.5 fps they
    would be 80 ms apart and make the closure swallow the vowels between closures, so one.

    >>> r = HoldRule(min_s=0.06, frames=2, keep_faps=())
    >>> [frames_for(r, fps) for fps in (12.5, 15.0, 25.0, 30.0, 60.0)]
    [1, 1, 2, 2, 2]
    """
    fit = int(math.floor(rule.min_s * fps + 1e-9)) + 1
    return max(1, min(rule.frames, fit))


def visual_timing(
    keyframes: Sequence[Keyframe],
    timeline: Timeline,
    fps: float,
    *,
    lead_ms: float | None = None,
    rules: TimingRules | None = None,
) -> tuple[Keyframe, ...]:
    """Retime coarticulated keyframes: lead, earlier rounding, frame-proof holds.

    Parameters
    ----------
    keyframes : sequence of Keyframe
        In strictly increasing time, at the engine's timing (as :func:`ttvs.fap.coarticulate`
        returns them).
    timeline : Timeline
        The engine's timeline they were placed on (for the initials' phone spans).
    fps : float
        Frame rate of the track the keyframes will be sampled at (holds cover its frames).
    lead_ms : float, optional
        Visual lead in milliseconds, ``>= 0``; default ``[lead] default_ms`` of the rules.
    rules : TimingRules, optional
        Default :func:`timing_rules`.

    Returns
    -------
    tuple of Keyframe
        Strictly increasing times; same targets (``faps`` arrays shared), a hold as two keyframes.

    Examples
    --------
    >>> import numpy as np
    >>> from ttvs.types import Phone, Syllable, Timeline
    >>> tl = Timeline((Syllable("妈", "ma1", "m", "a", 1),),
    ...               (Phone("initial", "m", 0.0, 0.02, 0), Phone("final", "a", 0.02, 0.3, 0)),
    ...               0.3, "test")
    >>> kf = [Keyframe(0.01, "I_bpm", "initial", 0, np.zeros(28)),
    ...       Keyframe(0.146, "F_a", "final", 0, np.ones(28)),
    ...       Keyframe(0.3, "REST", "rest", None, np.zeros(28))]
    >>> [(round(k.t_s, 3), k.viseme) for k in visual_timing(kf, tl, 25.0, lead_ms=0)]
    [(-0.04, 'I_bpm'), (0.04, 'I_bpm'), (0.146, 'F_a'), (0.3, 'REST')]
    """
    rules = rules or timing_rules()
    lead_ms = rules.lead_ms if lead_ms is None else float(lead_ms)
    if not (math.isfinite(lead_ms) and lead_ms >= 0.0):
        raise UsageError(f"lead_ms={lead_ms:g} must be a non-negative number")
    kfs = tuple(keyframes)
    if not kfs:
        return kfs
    lead = lead_ms / 1000.0
    gap = rules.min_gap_s
    spans = _initial_spans(timeline)
    end = float(timeline.duration_s)
    n = len(kfs)

    # 1-2: times of the soft (movable) keyframes; the boundary rests are fixed
    soft = np.array([k.t_s for k in kfs], dtype=np.float64)
    fixed = np.zeros(n, dtype=bool)
    for i, k in enumerate(kfs):
        if (i == 0 and k.t_s <= 0.0) or (i == n - 1 and k.part == "rest" and k.t_s >= end):
            fixed[i] = True  # the utterance's boundary rests stay where they are
            continue
        soft[i] = k.t_s - lead
        first_of_syllable = k.syllable is not None and (i == 0 or kfs[i - 1].syllable != k.syllable)
        if first_of_syllable and k.viseme in rules.rounding and rules.rounding_s > 0:
            soft[i] -= rules.rounding_s

    # 3: hold intervals
    holds: dict[int, tuple[float, float]] = {}
    for i, k in enumerate(kfs):
        rule = rules.holds.get(k.viseme)
        if rule is None or fixed[i]:
            continue
        span = spans.get(k.syllable) if k.part == "initial" and k.syllable is not None else None
        if span is None:  # no timed initial (carved from the final): centre on the keyframe
            s, e = k.t_s - rule.min_s / 2, k.t_s + rule.min_s / 2
        else:
            s, e = span
        a, b = min(s, e - rule.min_s) - lead, e - lead
        holds[i] = cover_frames(a, b, fps, frames_for(rule, fps))

    # overlapping holds (in sequence order): one viseme's merge, what lies between is not shown;
    # different targets (f then b) each get their side of the overlap
    skip: set[int] = set()
    cur: int | None = None
    for q in sorted(holds):
        if cur is None:
            cur = q
            continue
        (a0, b0), (a1, b1) = holds[cur], holds[q]
        if b0 + gap <= a1:
            cur = q
            continue
        if kfs[cur].viseme == kfs[q].viseme:
            holds[cur] = (a0, max(b0, b1))
            del holds[q]
            skip.update(j for j in range(cur + 1, q + 1) if not fixed[j])
        else:
            mid = 0.5 * (b0 + a1)
            holds[cur] = (a0, max(a0 + _EDGE_S, mid - 0.5 * gap))
            holds[q] = (min(b1 - _EDGE_S, mid + 0.5 * gap), b1)
            cur = q

    # lay out: fixed points (holds' edges, boundary rests) in order, soft keyframes between them
    times: list[float] = []
    out: list[Keyframe] = []
    last_fixed = -math.inf

    # the next fixed point after each keyframe (one reverse pass: long texts stay linear)
    next_fixed = np.full(n, math.inf)
    nxt = math.inf
    for j in range(n - 1, -1, -1):
        next_fixed[j] = nxt
        if j in skip:
            continue
        if j in holds:
            nxt = holds[j][0]
        elif fixed[j]:
            nxt = kfs[j].t_s

    def emit(t: float, k: Keyframe) -> None:
        if times and t <= times[-1]:
            return
        times.append(t)
        out.append(k if t == k.t_s else _at(k, t))

    for i, k in enumerate(kfs):
        if i in skip:
            continue
        if i in holds:
            a, b = holds[i]
            if times and a <= times[-1]:  # a soft keyframe crept in: pull it back out
                while times and times[-1] >= a - gap and times[-1] > last_fixed:
                    times.pop()
                    out.pop()
                a = max(a, (times[-1] if times else -math.inf) + _EDGE_S)
            emit(a, k)
            emit(b, k)
            last_fixed = b
            continue
        if fixed[i]:
            while times and times[-1] >= k.t_s and times[-1] > last_fixed:
                times.pop()
                out.pop()
            emit(k.t_s, k)
            last_fixed = k.t_s
            continue
        lo = (times[-1] if times else -math.inf) + gap
        hi = float(next_fixed[i]) - gap
        t = float(soft[i])
        if t < lo:
            t = lo
        if t > hi:
            t = hi
        if t < lo:  # no room between two holds: the target is not shown
            continue
        emit(t, k)
    return tuple(out)


def _at(k: Keyframe, t_s: float) -> Keyframe:
    return Keyframe(t_s=t_s, viseme=k.viseme, part=k.part, syllable=k.syllable, faps=k.faps)
