"""The learner's side view: a midsagittal drawing of one frame of an articulator track.

Drawn in millimetres (the :class:`~ttvs.types.ArticulatorTrack`'s units) in a head frame whose
origin is the upper incisors' edge, ``x`` toward the back of the head, ``y`` up; the face looks
left, as in most phonetics textbooks. Anti-aliased OpenCV polygons (``cv2.LINE_AA`` with 4
fractional bits), one call per part: ~1-2 ms a frame at 512 px.

Fixed parts (skull): head outline above the lips, nose, nasal cavity, hard palate with the alveolar
ridge, upper incisor, pharynx wall. Moving parts: the mandible, lower incisor and chin rotate about
the condyle by the jaw opening; the lips follow aperture, protrusion and the lower lip's distance to
the upper incisors; the velum swings between raised (against the pharynx wall) and lowered; the
tongue is a spline through its tip, blade, dorsum and root placed at the track's gaps from the
palate (so a gap of 0 draws contact).
"""

from __future__ import annotations

from functools import cache

import cv2
import numpy as np

from ttvs.types import ARTICULATOR_COLUMNS

_C = {name: i for i, name in enumerate(ARTICULATOR_COLUMNS)}

#: The drawing's window in mm (x0, y0, side): lips to pharynx, nose to larynx.
VIEW_MM = (-34.0, -50.0, 100.0)

_RGB = {
    "bg": (250, 250, 247),
    "skin": (240, 214, 192),
    "skin_edge": (150, 110, 90),
    "air": (255, 255, 255),
    "nasal": (226, 238, 250),
    "bone": (214, 200, 186),
    "tongue": (214, 92, 110),
    "tongue_edge": (140, 40, 60),
    "teeth": (255, 253, 240),
    "teeth_edge": (120, 120, 110),
    "lip": (222, 150, 140),
    "velum": (226, 150, 150),
    "arrow": (40, 110, 210),
    "label": (40, 40, 40),
}

_CONDYLE = np.array([78.0, 22.0])
# reference points on the roof of the mouth (mm): where the tip aims by place, the blade's target
_TIP_PLACES = np.array([[3.0, 4.5], [8.0, 11.0], [13.0, 15.0]])  # incisors, ridge, post-alveolar
_BLADE_REF = np.array([22.0, 19.5])
_HARD_BACK = np.array([32.0, 20.5])

# the palate's lower contour, front to back (upper incisor's lingual face -> end of hard palate)
_PALATE = np.array(
    [[1.0, 1.0], [3.0, 4.5], [5.5, 9.0], [8.0, 11.5], [11.0, 14.0], [15.0, 16.5], [22.0, 19.5],
     [30.0, 21.0], [38.0, 20.8], [44.0, 19.5]]
)  # fmt: skip
_UPPER_INCISOR = np.array(
    [[0.0, 0.0], [-2.2, 4.0], [-3.2, 10.0], [-3.0, 14.0], [1.5, 15.0], [4.5, 11.0], [2.8, 4.5],
     [1.0, 1.0]]
)  # fmt: skip
# at rest (jaw 0): the lower incisor, behind and just below the upper edge
_LOWER_INCISOR = np.array(
    [[0.8, -0.8], [-1.2, -5.0], [-1.6, -12.0], [1.0, -15.0], [4.8, -12.0], [4.5, -5.0],
     [2.4, -1.5]]
)  # fmt: skip
_MANDIBLE = np.array(  # outer surface of the chin and jaw, front to back (rest)
    [[-6.0, -13.0], [-9.0, -22.0], [-8.0, -30.0], [2.0, -36.0], [20.0, -38.0], [40.0, -40.0]]
)  # fmt: skip
_FLOOR = np.array([[5.0, -13.0], [14.0, -24.0], [30.0, -30.0], [46.0, -34.0]])  # mouth floor (rest)
_PHARYNX_X = 62.0


def _rot(pts: np.ndarray, angle: float) -> np.ndarray:
    """Rotate points (mm) about the condyle by ``angle`` rad (positive opens the jaw)."""
    c, s = np.cos(angle), np.sin(angle)
    d = pts - _CONDYLE
    # opening turns the chin down and slightly back: clockwise for a face looking left
    return _CONDYLE + np.stack([c * d[..., 0] - s * d[..., 1], s * d[..., 0] + c * d[..., 1]], -1)


def _jaw_angle(jaw_open_mm: float) -> float:
    # the incisor edge is ~80 mm from the condyle: the arc is nearly the vertical opening
    r = float(np.hypot(*(_LOWER_INCISOR[0] - _CONDYLE)))
    return float(jaw_open_mm) / r


def _spline(pts: np.ndarray, n: int = 8, closed: bool = False) -> np.ndarray:
    """A Catmull-Rom curve through ``pts`` (k, 2), ``n`` samples per segment (vectorized)."""
    p = np.asarray(pts, dtype=np.float64)
    if closed:
        p = np.concatenate([p[-1:], p, p[:2]])
    else:
        p = np.concatenate([2 * p[:1] - p[1:2], p, 2 * p[-1:] - p[-2:-1]])
    t = np.linspace(0.0, 1.0, n, endpoint=False)[:, None, None]
    p0, p1, p2, p3 = p[:-3], p[1:-2], p[2:-1], p[3:]
    c = 0.5 * (
        2 * p1
        + (-p0 + p2) * t
        + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t**2
        + (-p0 + 3 * p1 - 3 * p2 + p3) * t**3
    )
    out = c.transpose(1, 0, 2).reshape(-1, 2)
    return out if closed else np.concatenate([out, p[-2:-1]])


def _toward(a: np.ndarray, b: np.ndarray, dist: float) -> np.ndarray:
    d = b - a
    return a + d / max(float(np.hypot(*d)), 1e-9) * dist


def geometry(values: np.ndarray) -> dict[str, np.ndarray]:
    """The drawing's polygons (mm, head frame) for one row of an articulator track.

    Parameters
    ----------
    values : ndarray, shape (len(ARTICULATOR_COLUMNS),)

    Returns
    -------
    dict of name -> ndarray (k, 2)
        ``tongue``, ``velum``, ``upper_lip``, ``lower_lip``, ``lower_incisor``, ``mandible``, ...;
        ``tip``, ``blade``, ``dorsum`` are the tongue's control points (1, 2).
    """
    v = np.asarray(values, dtype=np.float64)
    ang = _jaw_angle(v[_C["jaw_open_mm"]])
    low_inc = _rot(_LOWER_INCISOR, ang)
    mand = _rot(_MANDIBLE, ang)
    floor = _rot(_FLOOR, ang)
    prot = v[_C["lip_protrusion_mm"]]
    # velum: from the end of the hard palate, raised against the pharynx wall or hanging down
    vel = float(np.clip(v[_C["velum_open"]], 0.0, 1.0))
    vtip = (1 - vel) * np.array([59.5, 25.0]) + vel * np.array([52.0, 5.0])
    vmid_lo = (1 - vel) * np.array([52.0, 19.5]) + vel * np.array([49.0, 12.5])
    vmid_hi = (1 - vel) * np.array([53.0, 26.0]) + vel * np.array([52.0, 18.0])
    velum = _spline(np.array([[44.0, 19.5], vmid_lo, vtip, vmid_hi, [44.0, 24.0]]), 6)
    # tongue control points at their gaps from the roof
    place = float(np.clip(v[_C["tongue_tip_place"]], 0.0, 2.0))
    k = min(int(place), 1)
    ref_tip = _TIP_PLACES[k] + (place - k) * (_TIP_PLACES[k + 1] - _TIP_PLACES[k])
    behind_lower = low_inc[5] + np.array([1.5, -1.0])  # where a lowered tip rests
    tip_gap = v[_C["tongue_tip_gap_mm"]]
    tip = _toward(ref_tip, behind_lower, min(tip_gap, float(np.hypot(*(behind_lower - ref_tip)))))
    blade = _toward(_BLADE_REF, np.array([26.0, -10.0]), v[_C["tongue_blade_gap_mm"]])
    back = float(np.clip(v[_C["tongue_dorsum_back"]], 0.0, 1.0))
    ref_d = (1 - back) * _HARD_BACK + back * vmid_lo
    dorsum = _toward(ref_d, np.array([36.0, -12.0]), v[_C["tongue_dorsum_gap_mm"]])
    root = np.array([48.0 + 9.0 * float(np.clip(v[_C["tongue_root_back"]], 0, 1)), -16.0])
    curl = float(np.clip(v[_C["tongue_tip_curl"]], 0.0, 1.0))
    # the tip's base: behind and below the apex when flat, below it when curled (tip up and back)
    tip_base = tip + (1 - curl) * np.array([5.0, -1.0]) + curl * np.array([3.5, -6.0])
    under_tip = tip + (1 - curl) * np.array([0.5, -3.5]) + curl * np.array([-1.5, -3.5])
    under2 = tip + (1 - curl) * np.array([4.0, -9.0]) + curl * np.array([2.0, -10.0])
    # keep the blade behind the tip base (no loops when the blade is far)
    blade = np.array([max(blade[0], tip_base[0] + 3.0), blade[1]])
    upper = np.array([tip, tip_base, blade, dorsum, root, [50.0, -30.0]])
    lower = np.array([floor[2], floor[1], under2, under_tip])
    tongue = np.concatenate([_spline(upper, 8), _spline(lower, 6)])
    # lips: the lower lip's top at its gap from the upper incisor's edge, the upper lip above it
    lt = v[_C["lip_teeth_gap_mm"]]
    ll = np.array([-0.55 * lt, -0.85 * lt]) - [prot, 0.0]
    ll[1] = max(ll[1], low_inc[0][1] - 1.5) if lt > 0.5 else ll[1]
    ul = np.array([min(ll[0] + prot, -3.5) - prot, ll[1] + v[_C["lip_aperture_mm"]]])
    upper_lip = _spline(
        np.array([[-13.0, 17.0], [-14.5 - prot, 9.0], ul + [-3.0, 1.5], ul, ul + [3.0, 1.0],
                  [-1.8, 8.0], [-2.2, 12.0]]), 6)  # fmt: skip
    lower_lip = _spline(
        np.array([ll + [3.5, -0.5], ll, ll + [-3.5, -2.0], ll + [-4.0 + 0.5 * prot, -7.5],
                  mand[0] + [0.0, -1.0], low_inc[2] + [-1.0, 0.0], low_inc[1] + [-0.8, 0.0]]),
        6,
    )  # fmt: skip
    return {
        "velum": velum,
        "tongue": tongue,
        "upper_lip": upper_lip,
        "lower_lip": lower_lip,
        "lower_incisor": low_inc,
        "mandible": mand,
        "floor": floor,
        "under": np.array([under2, under_tip]),
        "tip": tip[None],
        "blade": blade[None],
        "dorsum": dorsum[None],
    }


@cache
def _static(size: int) -> tuple[np.ndarray, float, np.ndarray]:
    """The parts that never move (skull, nose, nasal cavity, palate, upper incisor), drawn once."""
    img = np.empty((size, size, 3), np.uint8)
    img[:] = _RGB["bg"]
    scale = size / VIEW_MM[2]
    off = np.array([-VIEW_MM[0], VIEW_MM[1] + VIEW_MM[2]])
    return img, scale, off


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
        _, self._scale, self._off = _static(self.size)

    def _px(self, pts_mm: np.ndarray) -> np.ndarray:
        p = (np.asarray(pts_mm, dtype=np.float64) + [self._off[0], 0.0]) * [1.0, -1.0]
        p[:, 1] += self._off[1]
        return np.round(p * self._scale * 16.0).astype(np.int32)  # 4 fractional bits

    def _fill(self, img, pts, rgb, edge=None, thick=1):
        p = [self._px(pts)]
        cv2.fillPoly(img, p, rgb, cv2.LINE_AA, 4)
        if edge is not None:
            w = max(1, round(thick * self.size / 400))
            cv2.polylines(img, p, True, edge, w, cv2.LINE_AA, 4)

    def _line(self, img, pts, rgb, thick=1.0, closed=False):
        w = max(1, round(thick * self.size / 400))
        cv2.polylines(img, [self._px(pts)], closed, rgb, w, cv2.LINE_AA, 4)

    def frame(self, values: np.ndarray) -> np.ndarray:
        """One RGB frame, uint8 ``(size, size, 3)``, of one articulator row."""
        g = geometry(values)
        v = np.asarray(values, dtype=np.float64)
        img = np.empty((self.size, self.size, 3), np.uint8)
        img[:] = _RGB["bg"]
        mand = g["mandible"]
        # the head: forehead, nose, upper lip region, then down the jaw, neck and back
        head = np.concatenate(
            [
                _spline(
                    np.array(
                        [
                            [-8.0, 60.0],
                            [-13.0, 44.0],
                            [-22.0, 36.0],
                            [-31.0, 27.0],
                            [-26.0, 20.0],
                            [-13.0, 17.0],
                        ]
                    ),
                    6,
                ),  # fmt: skip
                [[-4.0, 12.0], [-4.0, -8.0]],
                _spline(np.concatenate([mand, [[44.0, -52.0], [40.0, -75.0]]]), 6),
                [[100.0, -75.0], [100.0, 60.0]],
            ]
        )
        self._fill(img, head, _RGB["skin"], _RGB["skin_edge"], 1.5)
        # air spaces: nasal cavity (above the palate) and the vocal tract
        nasal = _spline(
            np.array([[-14.0, 24.0], [-6.0, 33.0], [15.0, 40.0], [42.0, 38.0], [58.0, 33.0],
                      [62.0, 25.0], [50.0, 25.0], [40.0, 24.5], [20.0, 24.0], [0.0, 22.0]]),
            6, closed=True,
        )  # fmt: skip
        self._fill(img, nasal, _RGB["nasal"], _RGB["skin_edge"], 1.0)
        lo = g["lower_incisor"]
        ul, ll = g["upper_lip"][3 * 6], g["lower_lip"][6]
        tract = np.concatenate(
            [[ul, [-2.0, 2.0]], _PALATE, g["velum"][: len(g["velum"]) // 2],
             [[_PHARYNX_X, 25.0], [_PHARYNX_X, -72.0], [44.0, -72.0]], g["floor"][::-1],
             [lo[4], lo[5], lo[0], lo[1], ll]]
        )  # fmt: skip
        self._fill(img, tract, _RGB["air"])
        self._line(img, np.array([[_PHARYNX_X, 27.0], [_PHARYNX_X, -72.0]]), _RGB["skin_edge"], 2)
        # palate bone (a band above the contour) and the velum
        bone = np.concatenate([_PALATE[2:], _PALATE[2:][::-1] + [0.0, 3.5]])
        self._fill(img, bone, _RGB["bone"], _RGB["skin_edge"], 1.0)
        self._fill(img, g["velum"], _RGB["velum"], _RGB["skin_edge"], 1.0)
        # the floor of the mouth under the tongue (soft tissue, not air)
        fl = g["floor"]
        sub = np.concatenate([[lo[5], lo[4]], fl, [[50.0, -30.0]], g["under"]])
        self._fill(img, sub, _RGB["skin"])
        # tongue, teeth, lips
        self._fill(img, g["tongue"], _RGB["tongue"], _RGB["tongue_edge"], 1.5)
        self._fill(img, _UPPER_INCISOR, _RGB["teeth"], _RGB["teeth_edge"], 1.0)
        self._fill(img, lo, _RGB["teeth"], _RGB["teeth_edge"], 1.0)
        self._fill(img, g["upper_lip"], _RGB["lip"], _RGB["skin_edge"], 1.0)
        self._fill(img, g["lower_lip"], _RGB["lip"], _RGB["skin_edge"], 1.0)
        if v[_C["velum_open"]] > 0.5:  # air through the nose
            path = _spline(np.array([[56.0, -10.0], [57.0, 10.0], [56.0, 30.0], [40.0, 33.0],
                                     [10.0, 32.0], [-12.0, 27.0], [-24.0, 22.0]]), 6)  # fmt: skip
            self._line(img, path, _RGB["arrow"], 2.0)
            head_pts = np.array([path[-1], path[-1] + [4.0, 4.0], path[-1] + [5.0, -2.0]])
            self._fill(img, head_pts, _RGB["arrow"])
        if self.labels:
            self._label(img, g)
        return img

    def _label(self, img, g) -> None:
        fs = self.size / 1400
        th = max(1, round(self.size / 600))
        for text, at in (
            ("nasal cavity", (2.0, 31.0)),
            ("hard palate", (14.0, 27.5)),
            ("alveolar ridge", (-30.0, 4.0)),
            ("velum", (40.0, 9.0)),
            ("tongue", (18.0, -18.0)),
            ("pharynx", (64.0, -5.0)),
            ("lips", (-36.0, -12.0)),
            ("jaw", (-4.0, -44.0)),
        ):
            p = self._px(np.array([at]))[0] // 16
            cv2.putText(img, text, (int(p[0]), int(p[1])), cv2.FONT_HERSHEY_SIMPLEX, fs,
                        _RGB["label"], th, cv2.LINE_AA)  # fmt: skip


def side_frames(values: np.ndarray, size: int = 512, *, labels: bool = False):
    """Yield one RGB frame, uint8 ``(size, size, 3)``, per row of ``values``."""
    view = SideView(size, labels=labels)
    for row in values:
        yield view.frame(row)
