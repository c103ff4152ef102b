"""Results: one computed utterance, and the payload the page reads (track, display)."""

from __future__ import annotations

import base64
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ttvs import pipeline
from ttvs.types import VISEME_FAPS

#: Eyelid FAPs (19-22) sent to the page beside the 28 viseme FAPs.
EYELID_FAPS = (19, 20, 21, 22)


@dataclass(eq=False)
class Result:
    """One computed utterance: the pipeline's animation and its JSON payload."""

    id: str
    body: dict
    anim: pipeline.Animation
    payload: dict
    files: dict[str, Path] = field(default_factory=dict)


def encode_track(track: Any, faps: tuple[int, ...] | None = None) -> dict:
    """The FAP track as the page needs it: chosen columns, base64 float32, row-major.

    >>> from ttvs.types import FapTrack
    >>> t = FapTrack(fps=25.0, values=np.zeros((3, 68)), mask=np.zeros(68, bool))
    >>> d = encode_track(t, (3, 5))
    >>> d["shape"], d["faps"], len(base64.b64decode(d["data"]))
    ([3, 2], [3, 5], 24)
    """
    if faps is None:  # the 28 viseme FAPs, the eyelids, and whatever else the track animates
        animated = (int(j) + 1 for j in np.flatnonzero(np.asarray(track.mask, dtype=bool)))
        faps = tuple(sorted(set(VISEME_FAPS) | set(EYELID_FAPS) | set(animated)))
    cols = np.asarray(faps, dtype=np.intp) - 1
    vals = np.ascontiguousarray(np.asarray(track.values, dtype=np.float64)[:, cols], dtype="<f4")
    return {
        "fps": float(track.fps),
        "n_frames": int(vals.shape[0]),
        "faps": [int(f) for f in faps],
        "encoding": "float32-le-base64",
        "shape": [int(vals.shape[0]), int(vals.shape[1])],
        "data": base64.b64encode(vals.tobytes()).decode("ascii"),
    }


def display_dict(anim: Any) -> dict:
    """Syllables, phones and keyframes with their times, as the page draws them."""
    tl = anim.speech.timeline
    by_syllable: dict[int, list[str]] = {}
    for k in anim.keyframes:  # one pass: per-syllable scans are quadratic on long texts
        if k.syllable is not None:
            by_syllable.setdefault(k.syllable, []).append(k.viseme)
    sylls = []
    for i, s in enumerate(tl.syllables):
        try:
            start_s, end_s = tl.syllable_span(i)
        except IndexError:
            continue
        visemes = by_syllable.get(i, [])
        sylls.append(
            {
                "index": i,
                "text": s.text,
                "pinyin": s.pinyin,
                "pinyin_marks": pipeline.tone_marks(s.pinyin),
                "initial": s.initial,
                "final": s.final,
                "tone": int(s.tone),
                "start_s": round(float(start_s), 4),
                "end_s": round(float(end_s), 4),
                "visemes": visemes,
            }
        )
    phones = [
        {
            "kind": p.kind,
            "label": p.label,
            "start_s": round(float(p.start_s), 4),
            "end_s": round(float(p.end_s), 4),
            "syllable": p.syllable,
        }
        for p in tl.phones
    ]
    kfs = [
        {"t_s": round(float(k.t_s), 4), "viseme": k.viseme, "part": k.part, "syllable": k.syllable}
        for k in anim.keyframes
    ]
    return {
        "duration_s": float(tl.duration_s),
        "engine": tl.engine,
        "syllables": sylls,
        "phones": phones,
        "keyframes": kfs,
    }
