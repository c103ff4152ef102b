"""The learner's side view: a midsagittal drawing of one frame of an articulator track.

The model (contours in mm, head frame: origin at the upper incisor's edge, ``x`` toward the back,
``y`` up, the face looking left) is :mod:`ttvs.kernel.sagittal`, shared with the CSV's measured
gaps and copied by the web page (app.js, checked point by point by a browser test). This module
only draws it: anti-aliased OpenCV polygons (``cv2.LINE_AA``, 4 fractional bits), the parts that
never move (skull, nose, nasal cavity, hard palate, upper incisor, pharynx wall) in one cached
layer, the moving ones (mandible and chin, lower incisor, mouth floor, tongue, velum, lips) per
frame; the tongue is drawn under the palate and the velum, so a contact reads as contact.
"""

from __future__ import annotations

from functools import cache

import cv2
import numpy as np

from ttvs.kernel.sagittal import (
    HEAD_TOP,
    NASAL_CAVITY,
    NOSE_AIR,
    PALATE_TOP,
    PHARYNX_X,
    ROOF,
    UPPER_INCISOR,
    VIEW_MM,
    geometry,
    spline,
)
from ttvs.types import ARTICULATOR_COLUMNS

__all__ = ["VIEW_MM", "SideView", "geometry", "side_frames"]

_VELUM = ARTICULATOR_COLUMNS.index("velum_open")

_RGB = {
    "bg": (250, 250, 247),
    "skin": (240, 214, 192),
    "skin_edge": (150, 110, 90),
    "air": (255, 255, 255),
    "nasal": (226, 238, 250),
    "bone": (222, 208, 190),
    "gum": (232, 170, 165),
    "tongue": (214, 92, 110),
    "tongue_edge": (140, 40, 60),
    "teeth": (255, 253, 240),
    "teeth_edge": (120, 120, 110),
    "lip": (218, 138, 130),
    "velum": (226, 150, 150),
    "arrow": (40, 110, 210),
    "label": (40, 40, 40),
}
#: the roof from the gum line back (the bone band's lower edge)
_BONE = np.concatenate([ROOF[18:], PALATE_TOP[::-1]])
#: labels: text, where its baseline starts (mm), and the point a thin leader line goes to (or
#: None: the text sits on its part); the lines start in the free space in front of the face
LABELS = (
    ("nasal cavity", (2.0, 31.5), None),
    ("alveolar ridge", (-33.0, 9.0), (6.4, 10.8)),
    ("hard palate", (-33.0, 14.0), (22.0, 20.0)),
    ("velum", (40.0, 43.0), (52.0, 21.5)),
    ("tongue", (24.0, -6.0), None),
    ("teeth", (-33.0, -1.0), (0.2, 2.5)),
    ("lips", (-33.0, 4.0), (-9.0, 9.0)),  # inside the upper lip for every shape
    ("jaw", (-33.0, -40.0), (-8.0, -34.0)),
    ("pharynx", (50.0, -44.0), None),
)


@cache
def _transform(size: int) -> tuple[float, np.ndarray]:
    """px per mm and the mm offset of the window's top-left corner."""
    return size / VIEW_MM[2], np.array([-VIEW_MM[0], VIEW_MM[1] + VIEW_MM[2]])


class SideView:
    """Draws frames of an articulator track at ``size`` px square.

    Parameters
    ----------
    size : int
        Output width and height in px.
    labels : bool
        Name the parts (for a learner's sheet).
    """

    def __init__(self, size: int = 512, *, labels: bool = False):
        self.size = int(size)
        self.labels = labels
        self._scale, self._off = _transform(self.size)
        self._base = self._static()

    def _px(self, pts_mm: np.ndarray) -> np.ndarray:
        p = np.asarray(pts_mm, dtype=np.float64)
        p = np.stack([p[:, 0] + self._off[0], self._off[1] - p[:, 1]], axis=1)
        return np.round(p * self._scale * 16.0).astype(np.int32)  # 4 fractional bits

    def _width(self, thick: float) -> int:
        return max(1, round(thick * self.size / 400))

    def _fill(self, img, pts, rgb, edge=None, thick=1.0):
        p = [self._px(pts)]
        cv2.fillPoly(img, p, rgb, cv2.LINE_AA, 4)
        if edge is not None:
            cv2.polylines(img, p, True, edge, self._width(thick), cv2.LINE_AA, 4)

    def _line(self, img, pts, rgb, thick=1.0, closed=False):
        cv2.polylines(img, [self._px(pts)], closed, rgb, self._width(thick), cv2.LINE_AA, 4)

    def _static(self) -> np.ndarray:
        """The layer that never moves: background, the head above the mouth, the nasal cavity."""
        img = np.empty((self.size, self.size, 3), np.uint8)
        img[:] = _RGB["bg"]
        top = np.concatenate([HEAD_TOP, [[-4.0, 12.0], [-4.0, 6.0], [100.0, 6.0], [100.0, 60.0]]])
        self._fill(img, top, _RGB["skin"])
        self._line(img, HEAD_TOP, _RGB["skin_edge"], 1.5)
        self._fill(img, NASAL_CAVITY, _RGB["nasal"], _RGB["skin_edge"], 1.0)
        img.flags.writeable = False
        return img

    def frame(self, values: np.ndarray) -> np.ndarray:
        """One RGB frame, uint8 ``(size, size, 3)``, of one articulator row."""
        g = geometry(values)
        img = self._base.copy()
        mand, lo, fl = g["mandible"], g["lower_incisor"], g["floor"]
        # the head below the nose: the upper lip's skin, the chin, the neck (moves with the jaw)
        chin = np.concatenate(
            [[[-12.5, 17.0], [-4.0, 12.0], [-4.0, -8.0]],
             spline(np.concatenate([mand, [[50.0, -52.0], [46.0, -75.0]]]), 6),
             [[100.0, -75.0], [100.0, 8.0], [-4.0, 8.0]]]
        )  # fmt: skip
        self._fill(img, chin, _RGB["skin"])
        self._line(img, spline(np.concatenate([mand, [[50.0, -52.0], [46.0, -75.0]]]), 6),
                   _RGB["skin_edge"], 1.5)  # fmt: skip
        # the air of the mouth and the pharynx (the tongue, palate and velum are drawn over it)
        n_lo = len(lo) // 8  # samples per control point of the lower incisor's outline
        # its front follows the lips' inner surfaces and the incisors' labial faces
        tract = np.concatenate(
            [g["upper_inner"], [[-0.9, 3.0], [0.0, 0.0]], ROOF, [[PHARYNX_X, 26.0],
             [PHARYNX_X, -52.0], [50.0, -52.0]], fl[::-1], lo[6 * n_lo : 7 * n_lo + 1][::-1],
             lo[: n_lo + 1], g["lower_inner"]]
        )  # fmt: skip
        self._fill(img, tract, _RGB["air"])
        self._line(img, np.array([[PHARYNX_X, 27.0], [PHARYNX_X, -72.0]]), _RGB["skin_edge"], 2)
        self._fill(img, g["epiglottis"], _RGB["skin"], _RGB["skin_edge"], 1.0)
        self._fill(img, g["tongue"], _RGB["tongue"])
        self._line(img, g["tongue_surface"], _RGB["tongue_edge"], 1.5)
        self._fill(img, _BONE, _RGB["bone"], _RGB["skin_edge"], 1.0)
        self._fill(img, g["velum"], _RGB["velum"], _RGB["skin_edge"], 1.0)
        self._fill(img, UPPER_INCISOR, _RGB["teeth"], _RGB["teeth_edge"], 1.0)
        self._fill(img, lo, _RGB["teeth"], _RGB["teeth_edge"], 1.0)
        # the lips: skin-coloured sections joining the face, outlined where they are free, the
        # red a crescent along the outline from the vermilion border round the free edge
        self._fill(img, g["upper_lip"], _RGB["skin"])
        self._fill(img, g["lower_lip"], _RGB["skin"])
        self._fill(img, g["upper_red"], _RGB["lip"])
        self._fill(img, g["lower_red"], _RGB["lip"])
        self._line(img, g["upper_edge"], _RGB["skin_edge"], 1.0)
        self._line(img, g["lower_edge"], _RGB["skin_edge"], 1.0)
        if float(np.asarray(values)[_VELUM]) > 0.5:  # air through the nose
            self._line(img, NOSE_AIR, _RGB["arrow"], 2.0)
            e = NOSE_AIR[-1]
            self._fill(img, np.array([e, e + [4.0, 4.0], e + [5.0, -2.0]]), _RGB["arrow"])
        if self.labels:
            self._label(img)
        return img

    def _label(self, img) -> None:
        fs = self.size / 1400
        th = max(1, round(self.size / 600))
        for text, at, to in LABELS:
            p = self._px(np.array([at]))[0] // 16
            if to is not None:  # from the end of the text (its width in px) to the part
                w_px = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, fs, th)[0][0]
                start = np.array([at[0] + (w_px + 3) / self._scale, at[1] + 0.8])
                self._line(img, np.array([start, to]), _RGB["label"], 0.5)
            cv2.putText(img, text, (int(p[0]), int(p[1])), cv2.FONT_HERSHEY_SIMPLEX, fs,
                        _RGB["label"], th, cv2.LINE_AA)  # fmt: skip


def side_frames(values: np.ndarray, size: int = 512, *, labels: bool = False):
    """Yield one RGB frame, uint8 ``(size, size, 3)``, per row of ``values``."""
    view = SideView(size, labels=labels)
    for row in values:
        yield view.frame(row)
