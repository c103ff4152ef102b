"""ARKit blendshapes as a Live Link Face CSV: one row per frame, 52 shapes 0-1, 9 rotations.

The layout of Epic's Live Link Face takes: ``Timecode`` (``HH:MM:SS:FF.mmm`` at the track's frame
rate, ``mmm`` the thousandths of a frame), ``BlendShapeCount`` (61: 52 shapes + 9 rotations),
the 52 ARKit shapes under Live Link Face's names and order, then ``HeadYaw, HeadPitch, HeadRoll,
LeftEyeYaw, ... RightEyeRoll`` in radians. Each shape is a clipped linear function of the FAP
track, from ``data/export/arkit.toml`` (weights and their measurements documented there).
"""

from __future__ import annotations

import os
from functools import cache

import numpy as np

from ttvs import resources, timebase
from ttvs.types import N_FAPS, FapTrack

from .atomic import atomic_output
from .record import ExportInput


def _linear(terms: dict) -> tuple[np.ndarray, float]:
    """``{FAP number: coefficient, "bias": b}`` -> (coefficients ``(68,)``, bias)."""
    coef = np.zeros(N_FAPS)
    for fap, c in terms.items():
        if fap != "bias":
            coef[int(fap) - 1] = float(c)
    return coef, float(terms.get("bias", 0.0))


@cache
def arkit_table() -> tuple[tuple[str, ...], tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]:
    """``(shapes, rotations, W, bias, R)``: shape = clip(values @ W + bias, 0, 1),
    rotation_rad = values @ R; ``W`` (68, 52), ``bias`` (52,), ``R`` (68, 9), read-only.
    (The ``[products]`` shapes are :func:`arkit_products`.)"""
    doc = resources.load_toml("export/arkit.toml")
    shapes, rots = tuple(doc["blendshapes"]), tuple(doc["rotations"])
    w = np.zeros((N_FAPS, len(shapes)))
    bias = np.zeros(len(shapes))
    r = np.zeros((N_FAPS, len(rots)))
    for table, names, mat in ((doc["weights"], shapes, w), (doc["rotation_weights"], rots, r)):
        for name, terms in table.items():
            k = names.index(name)  # a name outside the columns is a data error: ValueError
            mat[:, k], b = _linear(terms)
            if mat is w:
                bias[k] = b
    for a in (w, bias, r):
        a.flags.writeable = False
    return shapes, rots, w, bias, r


@cache
def arkit_products() -> tuple[tuple[int, tuple[tuple[np.ndarray, float], ...]], ...]:
    """``(shape column, ((coef (68,), bias), ...))``: a shape that is a product of clipped terms."""
    doc = resources.load_toml("export/arkit.toml")
    shapes = tuple(doc["blendshapes"])
    return tuple(
        (shapes.index(name), tuple(_linear(t) for t in terms))
        for name, terms in doc.get("products", {}).items()
    )


def arkit_values(track: FapTrack) -> tuple[np.ndarray, np.ndarray]:
    """The blendshape weights ``(n_frames, 52)`` in [0, 1] and rotations ``(n_frames, 9)`` rad."""
    _, _, w, bias, r = arkit_table()
    values = np.asarray(track.values, dtype=np.float64)
    shapes = np.clip(values @ w + bias, 0.0, 1.0)
    for k, terms in arkit_products():
        shapes[:, k] = np.prod([np.clip(values @ c + b, 0.0, 1.0) for c, b in terms], axis=0)
    return shapes, values @ r


def timecodes(n: int, fps: float) -> list[str]:
    """``HH:MM:SS:FF.mmm`` of frames ``0..n-1`` (Live Link Face's timecode column).

    >>> timecodes(3, 25.0)[2], timecodes(26, 25.0)[25]
    ('00:00:00:02.000', '00:00:01:00.000')
    """
    t = timebase.frame_times(n, fps)
    whole_s = np.floor(t + 1e-9)
    frac = (t - whole_s) * fps
    ff = np.floor(frac + 1e-6)
    sub = np.clip(np.round((frac - ff) * 1000), 0, 999)
    s = whole_s.astype(np.int64)
    return [
        f"{h:02d}:{m:02d}:{sec:02d}:{f:02d}.{u:03d}"
        for h, m, sec, f, u in zip(
            (s // 3600).tolist(),
            (s // 60 % 60).tolist(),
            (s % 60).tolist(),
            ff.astype(int).tolist(),
            sub.astype(int).tolist(),
            strict=True,
        )
    ]


def write_arkit(path: str | os.PathLike[str], rec: ExportInput) -> None:
    """Write ``rec.track`` as a Live Link Face CSV (atomically)."""
    shapes, rots, _, _, _ = arkit_table()
    weights, angles = arkit_values(rec.track)
    n = weights.shape[0]
    count = len(shapes) + len(rots)
    tcs = timecodes(n, rec.track.fps)
    body = np.round(np.column_stack([weights, angles]), 6) + 0.0  # no "-0.000000"
    with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(",".join(["Timecode", "BlendShapeCount", *shapes, *rots]) + "\n")
        for tc, row in zip(tcs, body.tolist(), strict=True):
            f.write(f"{tc},{count}," + ",".join(f"{v:.6f}" for v in row) + "\n")
