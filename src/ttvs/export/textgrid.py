"""A Praat TextGrid of the timeline: syllables, phones and visemes.

Three interval tiers covering ``[0, duration_s]``:

- ``syllables``: one interval per syllable (its initial's start to its final's end), labelled with
  the pinyin (``ni3``); pauses are the empty intervals between them.
- ``phones``: one interval per phone, labelled with the initial or final (``n``, ``i``); pauses
  are labelled ``sil``.
- ``visemes``: one interval per keyframe, from its time to the next keyframe's time, labelled with
  the viseme id; the first one starts at 0 and the last one ends at ``duration_s`` (the track holds
  its first and last keyframes there). Keyframes at the same instant keep only the last one.

With the motion stage's gestures, a fourth tier, ``gestures``, is a point tier (gestures overlap:
a nod, a brow raise and a blink can share an instant): one point at the middle of each gesture,
marked ``kind [label] amount`` (``nod 2.31``, ``gaze_shift away 5.2``, ``expression joy:1``).

Written in Praat's long text format by this module (praatio's writer is quadratic in the number
of intervals, minutes for a long text); the tests read the files back with praatio.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path

from ttvs.types import Gesture, Keyframe, Timeline

from .atomic import atomic_output

#: Tier names, in order.
TIERS = ("syllables", "phones", "visemes")
#: The point tier of the motion gestures (written when there are any).
GESTURE_TIER = "gestures"
#: Label of pause phones.
PAUSE_LABEL = "sil"
#: Intervals shorter than this (s) are dropped: praatio and Praat reject empty intervals.
_MIN_INTERVAL_S = 1e-6


def _intervals(raw: Iterable[tuple[float, float, str]], duration_s: float) -> list:
    """Clip to ``[0, duration_s]``, start none before the previous end, drop empty ones."""
    out: list[tuple[float, float, str]] = []
    last_end = 0.0
    for start, end, label in raw:
        start = max(float(start), last_end, 0.0)
        end = min(float(end), duration_s)
        if end - start >= _MIN_INTERVAL_S:
            out.append((start, end, label))
            last_end = end
    return out


def _viseme_intervals(keyframes: Sequence[Keyframe], duration_s: float) -> list:
    kfs = sorted(keyframes, key=lambda k: k.t_s)
    raw = []
    for i, k in enumerate(kfs):
        start = 0.0 if i == 0 else k.t_s
        end = kfs[i + 1].t_s if i + 1 < len(kfs) else duration_s
        raw.append((start, end, k.viseme))
    return _intervals(raw, duration_s)


def _fill(entries: list, duration_s: float) -> list:
    """Cover ``[0, duration_s]``: empty intervals in the gaps (Praat's interval tiers have none)."""
    out, t = [], 0.0
    for start, end, label in entries:
        if start - t >= _MIN_INTERVAL_S:
            out.append((t, start, ""))
        out.append((start, end, label))
        t = end
    if duration_s - t >= _MIN_INTERVAL_S or not out:
        out.append((t, duration_s, ""))
    return out


def _num(x: float) -> str:
    return repr(float(x)) if x != int(x) else str(int(x))


def _quote(text: str) -> str:
    return '"' + text.replace('"', '""') + '"'


def _long_form(tiers: Sequence[tuple[str, list]], duration_s: float) -> str:
    xmax = _num(duration_s)
    lines = [
        'File type = "ooTextFile"',
        'Object class = "TextGrid"',
        "",
        "xmin = 0 ",
        f"xmax = {xmax} ",
        "tiers? <exists> ",
        f"size = {len(tiers)} ",
        "item []: ",
    ]
    for n, (name, entries) in enumerate(tiers, 1):
        if name == GESTURE_TIER:
            lines += [
                f"    item [{n}]:",
                '        class = "TextTier" ',
                f"        name = {_quote(name)} ",
                "        xmin = 0 ",
                f"        xmax = {xmax} ",
                f"        points: size = {len(entries)} ",
            ]
            for k, (t, label) in enumerate(entries, 1):
                lines += [
                    f"        points [{k}]:",
                    f"            number = {_num(t)} ",
                    f"            mark = {_quote(label)} ",
                ]
            continue
        lines += [
            f"    item [{n}]:",
            '        class = "IntervalTier" ',
            f"        name = {_quote(name)} ",
            "        xmin = 0 ",
            f"        xmax = {xmax} ",
            f"        intervals: size = {len(entries)} ",
        ]
        for k, (start, end, label) in enumerate(entries, 1):
            lines += [
                f"        intervals [{k}]:",
                f"            xmin = {_num(start)} ",
                f"            xmax = {_num(end)} ",
                f"            text = {_quote(label)} ",
            ]
    return "\n".join(lines) + "\n"


def _gesture_points(gestures: Sequence[Gesture], duration_s: float) -> list:
    pts = []
    for g in gestures:
        t = min(max(0.5 * (g.start_s + g.end_s), 0.0), duration_s)
        words = (
            [g.kind, g.label, f"{g.amount:.3g}"] if g.kind != "expression" else [g.kind, g.label]
        )
        pts.append((round(t, 6), " ".join(w for w in words if w)))
    return sorted(pts, key=lambda p: p[0])


def write_textgrid(
    path: str | os.PathLike[str],
    timeline: Timeline,
    keyframes: Sequence[Keyframe],
    gestures: Sequence[Gesture] = (),
) -> None:
    """Write the timeline and keyframes as a long-format Praat TextGrid (UTF-8, atomically).

    Parameters
    ----------
    path : str or PathLike
        Output ``.TextGrid`` file.
    timeline : Timeline
        Syllables and phones covering ``[0, timeline.duration_s]``.
    keyframes : sequence of Keyframe
        The keyframes (any order; sorted by time here).
    gestures : sequence of Gesture
        The motion stage's gestures; when there are any, a ``gestures`` point tier is added.
    """
    duration_s = float(timeline.duration_s)
    syl = _intervals(
        ((*timeline.syllable_span(i), s.pinyin) for i, s in enumerate(timeline.syllables)),
        duration_s,
    )
    phones = _intervals(
        (
            (p.start_s, p.end_s, PAUSE_LABEL if p.kind == "pause" else p.label)
            for p in timeline.phones
        ),
        duration_s,
    )
    vis = _viseme_intervals(keyframes, duration_s)
    tiers = [
        (name, _fill(e, duration_s)) for name, e in zip(TIERS, (syl, phones, vis), strict=True)
    ]
    if gestures:
        tiers.append((GESTURE_TIER, _gesture_points(gestures, duration_s)))
    with atomic_output(path) as tmp:
        Path(tmp).write_text(_long_form(tiers, duration_s), encoding="utf-8")
