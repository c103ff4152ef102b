"""Framings: which square of the photo the video shows, computed from the face's feature points.

- ``portrait`` (the default): head and shoulders; the face (hairline FDP 11.1 to chin 2.1) fills
  :data:`PORTRAIT_FACE_FRACTION` of the frame height, tightened when needed so that the mouth
  (MW0) is at least :data:`MIN_MOUTH_FRACTION` of the frame width (100 px at 512 px); the face's
  vertical centre sits at :data:`PORTRAIT_CENTER_Y` of the frame, its midline in the middle.
- ``photo``: the whole photo as the face was fitted (``face.crop``, what ttvs showed before
  framings existed).
- ``mouth``: a lower-face close-up for lip-readers: ``MOUTH_SIDE_MW`` mouth widths square, the
  mouth at ``MOUTH_CENTER_Y`` from the top (nose tip to below the chin).

Distances are measured in the face's own axes (x along the eye line), so a tilted photo gets the
framing it would get upright; the square itself stays aligned with the photo. A square that fits
in the photo is shifted inside it; one larger than the photo is centred on the face and the
renderer repeats the photo's edge pixels around it. Everything is deterministic (integer pixels,
no randomness).
"""

from __future__ import annotations

import numpy as np

from ttvs.types import Face

__all__ = ["FRAMINGS", "DEFAULT_FRAMING", "framing_crop"]

#: The framings, the default first.
FRAMINGS: tuple[str, ...] = ("portrait", "photo", "mouth")
DEFAULT_FRAMING = "portrait"

#: portrait: hairline-to-chin height over the frame height (the issue asks for 55-65 %)
PORTRAIT_FACE_FRACTION = 0.62
#: portrait: the mouth width MW0 at least this share of the frame (100 px at 512 px, with margin)
MIN_MOUTH_FRACTION = 101.0 / 512.0
#: portrait: where the face's vertical centre (halfway hairline-chin) sits, from the top
PORTRAIT_CENTER_Y = 0.47
#: mouth: side of the square in mouth widths, and the mouth centre's height from the top
MOUTH_SIDE_MW = 2.6
MOUTH_CENTER_Y = 0.42


def _point(face: Face, label: str) -> np.ndarray:
    return np.asarray(face.vertices[face.feature_points[label]], dtype=np.float64)


def framing_crop(face: Face, framing: str = DEFAULT_FRAMING) -> tuple[int, int, int]:
    """The square ``(x, y, side)`` in photo pixels that a framing shows.

    Parameters
    ----------
    face : Face
        The face (neutral mesh with FDP labels 2.1, 2.2, 2.3, 3.5, 3.6 and, for ``portrait``,
        11.1; without 11.1 the hairline is estimated 0.55 chin-to-eyes above the eyes).
    framing : str
        One of :data:`FRAMINGS`.

    Returns
    -------
    tuple of int
        Top-left corner and side, photo pixels; the square may reach past the photo's edges only
        when it is larger than the photo.

    Raises
    ------
    ValueError
        An unknown framing.
    """
    if framing not in FRAMINGS:
        raise ValueError(f"unknown framing {framing!r}; choose one of: {', '.join(FRAMINGS)}")
    if framing == "photo":
        if face.crop and int(face.crop[2]) > 0:
            return int(face.crop[0]), int(face.crop[1]), int(face.crop[2])
        h, w = face.image.shape[:2]
        side = min(w, h)
        return (w - side) // 2, (h - side) // 2, side
    axes = face.axes  # columns: the face's x and y in image coordinates
    mw = float(face.fapu["MW0"])
    mouth = 0.5 * (_point(face, "2.2") + _point(face, "2.3"))
    if framing == "mouth":
        side = MOUTH_SIDE_MW * mw
        centre_f = axes.T @ mouth + (0.0, (0.5 - MOUTH_CENTER_Y) * side)
    else:
        eyes = 0.5 * (_point(face, "3.5") + _point(face, "3.6"))
        chin = axes.T @ _point(face, "2.1")
        eyes_f = axes.T @ eyes
        if "11.1" in face.feature_points:
            top_y = float((axes.T @ _point(face, "11.1"))[1])
        else:  # the hairline is about as far above the eyes as half the eyes-to-chin distance
            top_y = float(eyes_f[1] - 0.55 * (chin[1] - eyes_f[1]))
        face_h = max(float(chin[1]) - top_y, 1.0)
        side = min(face_h / PORTRAIT_FACE_FRACTION, mw / MIN_MOUTH_FRACTION)
        # the midline: eyes, mouth and chin (a slightly turned head keeps its features centred)
        mid_x = float(np.mean([eyes_f[0], (axes.T @ mouth)[0], chin[0]]))
        centre_f = np.array(
            [mid_x, 0.5 * (top_y + float(chin[1])) + (0.5 - PORTRAIT_CENTER_Y) * side]
        )
    centre = axes @ centre_f
    side_px = max(int(round(side)), 16)
    h, w = face.image.shape[:2]

    def place(c: float, size: int) -> int:
        corner = int(round(c - side_px / 2.0))
        if side_px <= size:  # inside the photo: shift rather than pad
            return min(max(corner, 0), size - side_px)
        return corner  # larger than the photo: centred, the edge pixels repeated

    return place(float(centre[0]), w), place(float(centre[1]), h), side_px
