"""The FAP track as CSV: one row per frame, one column per animated FAP.

Header ``frame,t_s,FAP3,FAP4,...`` with the FAPs of ``track.mask`` (FAPs 1 and 2, the high-level
viseme and expression, are never written); ``t_s = frame / fps`` to 1e-6 s; values in FAP units to
0.01.

>>> import tempfile, pathlib
>>> import numpy as np
>>> from ttvs.types import FapTrack
>>> mask = np.zeros(68, bool); mask[[2, 4]] = True
>>> values = np.zeros((2, 68)); values[1, 2] = 12.346
>>> p = pathlib.Path(tempfile.mkdtemp()) / "t.csv"
>>> write_csv(p, FapTrack(25.0, values, mask))
>>> print(p.read_text(), end="")
frame,t_s,FAP3,FAP5
0,0.000000,0.00,0.00
1,0.040000,12.35,0.00
"""

from __future__ import annotations

import os

import numpy as np

from ttvs import timebase
from ttvs.types import N_FAPS, FapTrack

from .atomic import atomic_output

#: Frames formatted per chunk (bounds memory for very long tracks).
_CHUNK_FRAMES = 8192


def csv_columns(track: FapTrack) -> list[int]:
    """FAP numbers written as columns: the masked FAPs except 1 and 2, ascending."""
    mask = np.asarray(track.mask, dtype=bool)
    return [int(j) + 1 for j in np.flatnonzero(mask) if j >= 2]


def write_csv(path: str | os.PathLike[str], track: FapTrack) -> None:
    """Write ``track`` as CSV (atomically).

    Parameters
    ----------
    path : str or PathLike
        Output file.
    track : FapTrack
        ``values`` shape ``(n_frames, 68)``, ``mask`` shape ``(68,)``.
    """
    values = np.asarray(track.values, dtype=np.float64)
    if values.ndim != 2 or values.shape[1] != N_FAPS:
        raise ValueError(f"FapTrack values must have shape (n, {N_FAPS}), not {values.shape}")
    faps = csv_columns(track)
    cols = np.array(faps, dtype=np.intp) - 1
    n = values.shape[0]
    times = timebase.frame_times(n, track.fps)
    row_fmt = "%d,%.6f" + ",%.2f" * len(faps)
    with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(",".join(["frame", "t_s", *(f"FAP{k}" for k in faps)]) + "\n")
        for start in range(0, n, _CHUNK_FRAMES):
            stop = min(start + _CHUNK_FRAMES, n)
            # Rounding first and adding 0.0 turns -0.004 into "0.00" rather than "-0.00".
            block = np.round(values[start:stop][:, cols], 2) + 0.0
            rows = np.column_stack([np.arange(start, stop), times[start:stop], block]).tolist()
            f.write("".join(row_fmt % tuple(r) + "\n" for r in rows))
