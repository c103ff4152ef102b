"""The side view's articulator track as CSV: one row per frame (``--articulators OUT.csv``).

Header ``frame,t_s,jaw_open_mm,lip_aperture_mm,lip_protrusion_mm,lip_teeth_gap_mm,
tongue_tip_gap_mm,tongue_blade_gap_mm,tongue_dorsum_gap_mm,tongue_tip_curl,velum_open``;
``t_s = frame / fps`` to 1e-6 s, millimetres to 0.01 mm, curl and velum (0-1) to 0.001. The gap
columns (lip-teeth, tongue tip, blade, dorsum) are measured on the side view's drawn contours
(:func:`ttvs.kernel.sagittal.gaps`: the smallest distance between them, 0 = contact), not the
model's targets: the numbers say what the drawing shows.

>>> import tempfile, pathlib
>>> import numpy as np
>>> from ttvs.types import ArticulatorTrack
>>> p = pathlib.Path(tempfile.mkdtemp()) / "a.csv"
>>> write_articulators_csv(p, ArticulatorTrack(25.0, np.zeros((1, 12))))
>>> print(p.read_text().splitlines()[1])
0,0.000000,0.00,0.00,0.00,0.00,0.00,0.00,0.00,0.000,0.000
"""

from __future__ import annotations

import os

import numpy as np

from ttvs import timebase
from ttvs.kernel import sagittal
from ttvs.types import ARTICULATOR_COLUMNS, N_ARTICULATOR_CSV, ArticulatorTrack

from .atomic import atomic_output

#: The CSV's columns after ``frame,t_s``.
CSV_COLUMNS: tuple[str, ...] = ARTICULATOR_COLUMNS[:N_ARTICULATOR_CSV]
_CHUNK_FRAMES = 8192
_GAPS = [ARTICULATOR_COLUMNS.index(c) for c in sagittal.GAP_COLUMNS]


def write_articulators_csv(path: str | os.PathLike[str], track: ArticulatorTrack) -> None:
    """Write ``track``'s first :data:`CSV_COLUMNS` as CSV (atomically), gaps measured.

    Parameters
    ----------
    path : str or PathLike
    track : ArticulatorTrack
        ``values`` shape ``(n_frames, len(ARTICULATOR_COLUMNS))``.
    """
    values = np.array(track.values, dtype=np.float64)[:, :N_ARTICULATOR_CSV]
    if len(values):
        values[:, _GAPS] = sagittal.gaps(track.values)
    n = values.shape[0]
    times = timebase.frame_times(n, track.fps)
    row_fmt = "%d,%.6f" + ",%.2f" * 7 + ",%.3f,%.3f"
    with atomic_output(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(",".join(["frame", "t_s", *CSV_COLUMNS]) + "\n")
        for start in range(0, n, _CHUNK_FRAMES):
            stop = min(start + _CHUNK_FRAMES, n)
            block = np.round(values[start:stop], 3) + 0.0
            rows = np.column_stack([np.arange(start, stop), times[start:stop], block]).tolist()
            f.write("".join(row_fmt % tuple(r) + "\n" for r in rows))
