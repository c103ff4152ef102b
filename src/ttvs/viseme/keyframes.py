"""Timeline -> viseme keyframes (spec section 4).

Placement rules (fractions from ``[placement]`` in ``viseme_rules.toml``; spans are the speech
engine's phone spans ``[start_s, end_s]``, ``d = end_s - start_s``):

- **initial**: one keyframe at ``start_s + 0.5 d`` (the middle of the initial: closure or
  constriction peak). An initial that the engine did not time separately takes the first 20 % of
  the final's span, and the final's keyframes go into the remaining 80 %.
- **single-shape final**: one keyframe at ``start_s + 0.45 d`` (the target is reached a little
  before the middle and then held toward the next transition). A ``-i`` final holds its
  initial's unrounded shape: the same placement, with the initial's vector.
- **two-shape final** (compound, e.g. ``ian`` = F_i + F_ai): the span is split; the first shape (the
  medial glide) takes the shorter share ``g = 0.35`` (``in``, ``ing``, ``ong``, whose first shape is
  the main vowel, take 0.65). Keyframes at ``start_s + 0.5 g d`` and
  ``start_s + g d + 0.45 (1 - g) d``.
- **hidden final** (``de``, ``fu``, neutral-tone particles): no final keyframe.
- **pause** phone: a ``REST`` keyframe 0.12 s after its start and another 0.12 s before its end
  (one at the middle when the pause is shorter than 0.36 s), so the mouth closes soon after
  speech stops and stays closed. If the utterance starts with a pause, its first REST is at t = 0.
- **end**: a ``REST`` at ``t = duration_s`` (the mouth returns to neutral when speech ends; when
  the utterance ends with a pause, that pause's last REST is this one).

Keyframes come out in strictly increasing time; zero-length phones are skipped.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping

import numpy as np

from ttvs.types import Keyframe, Timeline
from ttvs.viseme.classes import normalize_final, rules, viseme_sequence

logger = logging.getLogger(__name__)

REST = "REST"


def keyframes(timeline: Timeline, table: Mapping[str, np.ndarray]) -> tuple[Keyframe, ...]:
    """Viseme keyframes for a timed utterance.

    Parameters
    ----------
    timeline : Timeline
        Syllables and their contiguous timed phones (initial / final / pause).
    table : Mapping[str, ndarray]
        Viseme id -> FAP vector of shape ``(28,)`` (see :func:`ttvs.viseme.load_visemes`).

    Returns
    -------
    tuple of Keyframe
        In strictly increasing ``t_s``; ``faps`` are the table's vectors (shared, read-only).

    Examples
    --------
    >>> from ttvs.types import Phone, Syllable, Timeline
    >>> from ttvs.viseme import load_visemes
    >>> tl = Timeline((Syllable("大", "da4", "d", "a", 4),),
    ...               (Phone("initial", "d", 0.0, 0.1, 0), Phone("final", "a", 0.1, 0.3, 0)),
    ...               0.3, "test")
    >>> [(round(k.t_s, 3), k.viseme, k.part) for k in keyframes(tl, load_visemes())]
    [(0.05, 'I_dtn', 'initial'), (0.19, 'F_a', 'final'), (0.3, 'REST', 'rest')]
    """
    r = rules()
    p = r.placement
    times: list[float] = []
    ids: list[str] = []
    parts: list[str] = []
    sylls: list[int | None] = []

    def add(t: float, vid: str, part: str, syl: int | None) -> None:
        if times and t <= times[-1]:
            logger.debug("dropping keyframe %s at %.4f s: not after %.4f s", vid, t, times[-1])
            return
        times.append(t)
        ids.append(vid)
        parts.append(part)
        sylls.append(syl)

    phones = [ph for ph in timeline.phones if ph.end_s > ph.start_s]
    timed_initial: set[int] = set()
    last = len(phones) - 1
    for n, ph in enumerate(phones):
        s, e = ph.start_s, ph.end_s
        d = e - s
        if ph.kind == "pause":
            ramp = min(p.rest_ramp_s, d / 2)
            first = s if n == 0 else s + ramp
            second = e if n == last else e - ramp
            if n != 0 and n != last and d < 3 * p.rest_ramp_s:
                # too short to close, hold and reopen: one REST in the middle
                first = second = s + d / 2
            add(first, REST, "rest", None)
            if second > first:
                add(second, REST, "rest", None)
            continue
        if ph.syllable is None:
            logger.warning("phone %r at %.3f s has no syllable; ignored", ph.label, s)
            continue
        syl = timeline.syllables[ph.syllable]
        seq = viseme_sequence(syl.initial, syl.final, syl.tone)
        init = [v for v, part in seq if part == "initial"]
        fin = [v for v, part in seq if part == "final"]
        if ph.kind == "initial":
            if init:
                add(s + p.initial * d, init[0], "initial", ph.syllable)
                timed_initial.add(ph.syllable)
            continue
        # a final phone
        if init and ph.syllable not in timed_initial:
            # the engine gave no initial span: carve one out of the final's start
            cut = s + p.missing_initial * d
            add(s + p.initial * (cut - s), init[0], "initial", ph.syllable)
            s, d = cut, e - cut
        if len(fin) == 1:
            add(s + p.final * d, fin[0], "final", ph.syllable)
        elif len(fin) == 2:
            g = r.first_share(normalize_final(syl.initial, syl.final))
            add(s + p.first_at * g * d, fin[0], "final", ph.syllable)
            add(s + g * d + p.second_at * (1 - g) * d, fin[1], "final", ph.syllable)
    end = float(timeline.duration_s)
    if not times or end > times[-1]:
        add(end, REST, "rest", None)
    return tuple(
        Keyframe(t_s=t, viseme=v, part=pt, syllable=sy, faps=table[v])  # type: ignore[arg-type]
        for t, v, pt, sy in zip(times, ids, parts, sylls, strict=True)
    )
