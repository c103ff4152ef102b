"""Rhubarb Lip Sync mouth cues: JSON (``metadata``, ``mouthCues``) or TSV, by extension.

Rhubarb's shapes A-F plus G, H and X (``data/export/rhubarb.toml``). Each keyframe the face shows
(led, with holds) owns the time from the midpoint with its predecessor to the midpoint with its
successor; neighbours with the same shape merge. Times are rounded to Rhubarb's 0.01 s, the cues
are contiguous and cover ``[0, duration]``. The TSV holds Rhubarb's ``start<TAB>shape`` lines,
the last at the end of the utterance with X.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from functools import cache
from pathlib import Path

import numpy as np

from ttvs import resources
from ttvs.errors import OutputError
from ttvs.types import Keyframe

from .atomic import atomic_output
from .record import ExportInput


@cache
def rhubarb_table() -> tuple[dict[str, str], float]:
    """Our viseme id -> Rhubarb shape letter, and Rhubarb's time precision (s)."""
    doc = resources.load_toml("export/rhubarb.toml")
    return dict(doc["map"]), float(doc["precision_s"])


def mouth_cues(keyframes: Sequence[Keyframe], duration_s: float) -> list[tuple[float, float, str]]:
    """Contiguous ``(start_s, end_s, shape)`` cues over ``[0, duration_s]`` (0.01 s steps)."""
    table, step = rhubarb_table()
    dur = round(max(duration_s, 0.0) / step) * step
    if not keyframes or dur <= 0:
        return [(0.0, round(dur, 2), "X")]
    times = np.array([k.t_s for k in keyframes], dtype=np.float64)
    shapes = [table.get(k.viseme, "X") for k in keyframes]
    bounds = np.concatenate([[0.0], (times[1:] + times[:-1]) / 2, [dur]])
    bounds = np.clip(np.round(bounds / step) * step, 0.0, dur)
    cues: list[tuple[float, float, str]] = []
    for start, end, shape in zip(bounds[:-1].tolist(), bounds[1:].tolist(), shapes, strict=True):
        if end - start < step / 2:  # shorter than Rhubarb can say
            continue
        if cues and cues[-1][2] == shape:
            cues[-1] = (cues[-1][0], end, shape)
        elif cues:
            cues.append((cues[-1][1], end, shape))
        else:
            cues.append((0.0, end, shape))
    if not cues:
        return [(0.0, round(dur, 2), "X")]
    cues[-1] = (cues[-1][0], dur, cues[-1][2])
    return [(round(a, 2), round(b, 2), s) for a, b, s in cues]


def write_rhubarb(path: str | os.PathLike[str], rec: ExportInput) -> None:
    """Write Rhubarb mouth cues: ``.json`` or ``.tsv`` by the extension of ``path``."""
    cues = mouth_cues(rec.shown_keyframes, rec.duration_s)
    suffix = Path(path).suffix.lower()
    if suffix == ".tsv":
        lines = [f"{a:.2f}\t{s}\n" for a, _, s in cues]
        if cues[-1][2] != "X":
            lines.append(f"{cues[-1][1]:.2f}\tX\n")
        text = "".join(lines)
    elif suffix == ".json":
        sound = json.dumps(rec.sound_file or "", ensure_ascii=False)
        rows = ",\n".join(
            f'    {{ "start": {a:.2f}, "end": {b:.2f}, "value": "{s}" }}' for a, b, s in cues
        )
        text = (
            "{\n"
            '  "metadata": {\n'
            f'    "soundFile": {sound},\n'
            f'    "duration": {cues[-1][1]:.2f}\n'
            "  },\n"
            '  "mouthCues": [\n'
            f"{rows}\n"
            "  ]\n"
            "}\n"
        )
    else:
        raise OutputError(f"{os.fspath(path)!r}: Rhubarb cues are written as .json or .tsv")
    with atomic_output(path) as tmp:
        Path(tmp).write_text(text, encoding="utf-8", newline="\n")
