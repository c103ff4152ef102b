"""OVR LipSync viseme weights: one CSV row per frame, the 15 visemes' weights summing to 1.

Header ``frame,t_s,sil,PP,FF,TH,DD,kk,CH,SS,nn,RR,aa,E,ih,oh,ou``. Each keyframe the face shows
(led, with holds) is a distribution over the 15 visemes (``data/export/ovr.toml``); between two
keyframes the weights blend linearly in time, so a closure's frame is PP and a transition is
shared, as the FAP track moves between the same keyframes.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from functools import cache

import numpy as np

from ttvs import resources, timebase
from ttvs.types import Keyframe

from .atomic import atomic_output
from .record import ExportInput


@cache
def ovr_table() -> tuple[tuple[str, ...], dict[str, np.ndarray]]:
    """The 15 OVR names and our viseme id -> weights ``(15,)`` summing to 1."""
    doc = resources.load_toml("export/ovr.toml")
    names = tuple(doc["visemes"])
    table = {}
    for vis, weights in doc["map"].items():
        row = np.zeros(len(names))
        for k, v in weights.items():
            row[names.index(k)] = float(v)
        row /= row.sum()
        row.flags.writeable = False
        table[vis] = row
    return names, table


def ovr_weights(keyframes: Sequence[Keyframe], n_frames: int, fps: float) -> np.ndarray:
    """Per-frame OVR weights, shape ``(n_frames, 15)``, each row summing to 1.

    Frames before the first keyframe (after the last) take its weights; with no keyframes
    every frame is ``sil``.
    """
    names, table = ovr_table()
    rest = table["REST"]
    if not keyframes:
        return np.tile(rest, (n_frames, 1))
    times = np.array([k.t_s for k in keyframes], dtype=np.float64)
    rows = np.array([table.get(k.viseme, rest) for k in keyframes])
    t = timebase.frame_times(n_frames, fps)
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
    j = np.minimum(i + 1, len(times) - 1)
    span = times[j] - times[i]
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(span > 0, (t - times[i]) / span, 0.0)
    w = np.clip(w, 0.0, 1.0)[:, None]
    out = (1.0 - w) * rows[i] + w * rows[j]
    return out / out.sum(axis=1, keepdims=True)


def write_ovr(path: str | os.PathLike[str], rec: ExportInput) -> None:
    """Write the OVR viseme weights of ``rec`` as CSV (atomically)."""
    names, _ = ovr_table()
    n = rec.track.n_frames
    weights = ovr_weights(rec.shown_keyframes, n, rec.track.fps)
    times = timebase.frame_times(n, rec.track.fps)
    # millionths, the rounding remainder on each row's largest weight: the file's rows sum to
    # exactly 1.000000 too
    micro = np.round(weights * 1e6).astype(np.int64)
    micro[np.arange(n), np.argmax(weights, axis=1)] += 1_000_000 - micro.sum(axis=1)
    with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(",".join(["frame", "t_s", *names]) + "\n")
        for k, (t, row) in enumerate(zip(times.tolist(), micro.tolist(), strict=True)):
            cells = ",".join(f"{v // 1_000_000}.{v % 1_000_000:06d}" for v in row)
            f.write(f"{k},{t:.6f},{cells}\n")
