"""The learner's side view model: midsagittal contours of one articulator row, and its gaps.

Shared by the drawing (:mod:`ttvs.render.side`, and app.js's copy for the web page) and the
articulator CSV (:mod:`ttvs.export.articulators_csv`), whose gap columns are measured on these
contours: what the learner sees is what the numbers say.

Millimetres for an average adult in a head frame whose origin is the upper incisor's edge, ``x``
toward the back of the head, ``y`` up; the face looks left, as in most phonetics textbooks.

Fixed (skull): the roof of the mouth (:data:`ROOF`: the upper incisor's lingual face, the alveolar
ridge, the post-alveolar slope and the hard palate), the upper incisor, the pharynx wall. Moving:
the mandible, lower incisor, chin and mouth floor rotate about the condyle by the jaw opening
(the condyle gliding forward); the velum swings between raised (against the pharynx wall) and
lowered (a rounded uvula); the lips follow aperture, protrusion and the lower lip's distance to
the upper incisor, each in profile with its vermilion border and a rounded red down (up) to the
stomion, the lower lip riding on the jaw; the tongue is one closed smooth contour (a centripetal
Catmull-Rom spline) through its tip, blade, dorsum, root and its base on the mouth floor. The
tip is a rounded apex: a circle kept at the tip's gap from the roof, pointing into it, turned up
and back by the curl (retroflex) or resting against the lower incisor's lingual face (a large
gap). The tip, blade and dorsum are placed at their gaps from points OF the drawn roof and
velum, along the contour's normal, so a gap of 0 is drawn as contact and measured as contact.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from ttvs.types import ARTICULATOR_COLUMNS

_C = {name: i for i, name in enumerate(ARTICULATOR_COLUMNS)}

#: The drawing's window in mm (x0, y0, side): lips to pharynx, nose to larynx.
VIEW_MM = (-34.0, -50.0, 100.0)
CONDYLE = np.array([78.0, 22.0])
PHARYNX_X = 62.0


@cache
def _basis(n: int) -> tuple[np.ndarray, ...]:
    """Per sample of a segment, (n, 1, 1): the Hermite weights (p1, m1, p2, m2), then t, t^2,
    t^3 (computed once per ``n``: the side view evaluates nine curves a frame)."""
    t = np.linspace(0.0, 1.0, n, endpoint=False)[:, None, None]
    return (2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2,
            t, t**2, t**3)  # fmt: skip


def spline(pts, n: int = 8, closed: bool = False, centripetal: bool = False) -> np.ndarray:
    """A Catmull-Rom curve through ``pts`` (k, 2), ``n`` samples per segment (vectorized).

    Open curves end on the last point; closed ones have ``k * n`` samples. ``centripetal``
    sizes each point's tangent by the square roots of its neighbours' distances (Yuksel et al.
    2011): no cusp or loop where the points are unevenly spaced (a tongue tip 2 mm across
    beside a blade 15 mm long), where the uniform curve overshoots.
    """
    p = np.asarray(pts, dtype=np.float64)
    if closed:
        p = np.concatenate([p[-1:], p, p[:2]])
    else:
        p = np.concatenate([2 * p[:1] - p[1:2], p, 2 * p[-1:] - p[-2:-1]])
    p0, p1, p2, p3 = p[:-3], p[1:-2], p[2:-1], p[3:]
    w = _basis(n)
    if centripetal:
        d = np.maximum(np.hypot(*(p[1:] - p[:-1]).T), 1e-9) ** 0.5  # (k + 2,)
        d01, d12, d23 = d[:-2, None], d[1:-1, None], d[2:, None]
        m1 = (p2 - p1) + d12 * ((p1 - p0) / d01 - (p2 - p0) / (d01 + d12))
        m2 = (p2 - p1) + d12 * ((p3 - p2) / d23 - (p3 - p1) / (d12 + d23))
        c = w[0] * p1 + w[1] * m1 + w[2] * p2 + w[3] * m2
    else:
        c = 0.5 * (
            2 * p1
            + (-p0 + p2) * w[4]
            + (2 * p0 - 5 * p1 + 4 * p2 - p3) * w[5]
            + (-p0 + 3 * p1 - 3 * p2 + p3) * w[6]
        )
    out = c.transpose(1, 0, 2).reshape(-1, 2)
    return out if closed else np.concatenate([out, p[-2:-1]])


def _normals(curve: np.ndarray) -> np.ndarray:
    """Unit normals of a polyline traced front to back: (t_y, -t_x), i.e. below a roof."""
    d = np.gradient(curve, axis=0)
    d /= np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)[:, None]
    return np.stack([d[:, 1], -d[:, 0]], axis=1)


# --- the skull ------------------------------------------------------------------------------
#: control points of the roof of the mouth, front to back: the upper incisor's lingual face from
#: its edge, the gum, the alveolar ridge, the post-alveolar slope, the hard palate's dome
ROOF_CONTROL = np.array(
    [[0.6, 0.3], [2.0, 2.6], [3.9, 5.8], [5.2, 8.6], [6.4, 10.8], [8.6, 12.3], [11.6, 14.4],
     [15.5, 17.4], [21.0, 19.6], [28.0, 20.7], [35.0, 20.6], [41.0, 19.8], [44.0, 19.2]]
)  # fmt: skip
#: the drawn roof (the same polyline is drawn and measured)
ROOF = spline(ROOF_CONTROL, 6)
_ROOF_N = _normals(ROOF)
#: where the gum meets the tooth (the roof's first points are enamel)
_GUM_AT = 3
#: the tip's targets by place (0 incisors, 1 alveolar ridge, 2 post-alveolar): roof indices
_TIP_AT = np.array([int(np.argmin(np.hypot(*(ROOF - p).T))) for p in
                    ([2.9, 4.2], [7.4, 11.6], [12.8, 15.3])])  # fmt: skip
#: the blade's target: the front of the hard palate (alveolo-palatal)
_BLADE_AT = int(np.argmin(np.hypot(*(ROOF - [18.5, 18.6]).T)))
#: the dorsum's front target (tongue_dorsum_back 0): the back of the hard palate
_DORSUM_HARD_AT = int(np.argmin(np.hypot(*(ROOF - [33.0, 20.7]).T)))
#: the upper incisor: edge, labial face, cervical line, lingual face (closed)
UPPER_INCISOR = spline(
    np.array([[0.0, 0.0], [-0.9, 3.0], [-1.3, 6.5], [-1.1, 10.0], [1.5, 11.6], [4.6, 9.4],
              [3.9, 5.8], [2.0, 2.6], [0.6, 0.3]]), 4, closed=True,
)  # fmt: skip
#: the palate's bone and gum: above the roof from the gum line back, about 4 mm thick
PALATE_TOP = np.array(
    [[4.6, 9.4], [3.0, 13.5], [6.0, 17.0], [14.0, 21.5], [24.0, 24.0], [34.0, 24.5], [44.0, 23.4]]
)  # fmt: skip
NASAL_CAVITY = spline(
    np.array([[-14.0, 24.0], [-6.0, 33.0], [15.0, 40.0], [42.0, 38.0], [58.0, 33.0],
              [61.0, 27.5], [50.0, 26.5], [40.0, 26.2], [22.0, 25.8], [6.0, 23.0]]),
    6, closed=True,
)  # fmt: skip
HEAD_TOP = spline(
    np.array([[-8.0, 60.0], [-13.0, 44.0], [-22.0, 36.0], [-31.0, 27.0], [-27.5, 20.5],
              [-12.5, 17.0]]), 6,
)  # fmt: skip
NOSE_AIR = spline(
    np.array([[56.0, -10.0], [57.0, 10.0], [56.0, 30.0], [40.0, 33.0], [10.0, 32.0],
              [-12.0, 27.0], [-24.0, 22.0]]), 6,
)  # fmt: skip

# --- the jaw (at rest: jaw 0) ---------------------------------------------------------------
LOWER_INCISOR = np.array(  # edge, labial face, cervical, lingual face (closed, spline)
    [[1.4, -0.6], [0.5, -3.5], [0.1, -7.0], [0.6, -10.5], [3.4, -11.6], [6.0, -10.0],
     [5.0, -6.0], [3.0, -2.0]]
)  # fmt: skip
#: the chin's skin outline, front to back: labiomental fold, chin, under the jaw
MANDIBLE = np.array(
    [[-8.8, -13.5], [-11.5, -22.0], [-10.5, -29.5], [-3.0, -35.5], [12.0, -38.5], [32.0, -40.5],
     [44.0, -44.0]]
)  # fmt: skip
#: the mouth floor under the tongue, front to back (behind the lower incisor, to the hyoid)
FLOOR = np.array([[6.5, -12.5], [12.0, -21.0], [28.0, -27.5], [43.0, -27.0]])
#: the epiglottis at rest, from the vallecula up (closed)
EPIGLOTTIS = np.array(
    [[44.0, -28.0], [48.0, -21.0], [51.0, -14.5], [53.0, -13.5], [52.5, -16.0], [50.0, -24.0],
     [48.5, -31.0]]
)  # fmt: skip


def rotate_jaw(pts: np.ndarray, jaw_open_mm: float) -> np.ndarray:
    """Points of the jaw at rest (mm) rotated about the condyle to open ``jaw_open_mm`` at the
    incisors (the incisor's edge is ~80 mm from the condyle: the arc is nearly vertical), the
    condyle gliding forward as it opens (:data:`JAW_GLIDE`)."""
    r = float(np.hypot(*(LOWER_INCISOR[0] - CONDYLE)))
    ang = float(jaw_open_mm) / r
    c, s = np.cos(ang), np.sin(ang)
    d = np.asarray(pts, dtype=np.float64) - CONDYLE
    # opening turns the chin down and back: clockwise for a face looking left
    x = CONDYLE[0] + c * d[..., 0] - s * d[..., 1] - JAW_GLIDE * float(jaw_open_mm)
    return np.stack([x, CONDYLE[1] + s * d[..., 0] + c * d[..., 1]], -1)


#: mm the condyle glides forward per mm of opening: rotation alone swings the chin back
#: 5 mm for a's 14 mm (the incisor 21 degrees behind vertical); with the glide the incisor
#: drops about 10 degrees behind vertical, as in speech
JAW_GLIDE = 0.2


#: the tip's rounded apex: its radius (mm) and how far the full curl turns it up and back (rad)
_APEX_MM = 2.0
_APEX_SPAN_RAD = np.radians(65.0)
_CURL_RAD = 1.3
#: a curled tip is blunter: its apex radius grows by this fraction at full curl
_CURL_APEX = 0.6
#: and its upper side leaves the apex this much sooner (rad, negative) at full curl
_CURL_SPAN_RAD = np.radians(-30.0)
#: the point of the jaw (at rest) the lower lip rides on: in front of the lower incisor's edge
_LIP_CARRY = np.array([-2.5, -2.0])


def _turn(d: np.ndarray, ang: float) -> np.ndarray:
    """``d`` (2,) turned by ``ang`` rad (counter-clockwise: from the lips toward the nose)."""
    c, s = np.cos(ang), np.sin(ang)
    return np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])


#: the tongue's smooth surface bulges toward the roof between its control points: (mm, and
#: mm per mm of gap) for the blade and the dorsum (measured on the centripetal contour: with
#: none, the blade's drawn gaps came out 0.1-0.5 mm and the dorsum's 1.0-1.5 mm short for g)
_BULGE_BLADE = (0.1, 0.0)
_BULGE_DORSUM = (0.5, 0.1)


def _lowered(gap_mm: float, bulge: tuple[float, float]) -> float:
    """How far below the roof to put the blade / dorsum control point for a drawn gap of
    ``gap_mm``: 0 stays contact; from 0.7 mm on (a fricative's channel) the bulge is added."""
    g = max(0.0, float(gap_mm))
    return g + bulge[0] * min(1.0, g / 0.7) + bulge[1] * g


def geometry(values: np.ndarray) -> dict[str, np.ndarray]:
    """The drawing's contours (mm, head frame) for one row of an articulator track.

    Parameters
    ----------
    values : ndarray, shape (len(ARTICULATOR_COLUMNS),)

    Returns
    -------
    dict of name -> ndarray (k, 2)
        Closed outlines ``tongue``, ``velum``, ``upper_lip``, ``lower_lip``, ``lower_incisor``;
        open ``mandible`` (the chin's skin), ``floor``, ``velum_oral`` (the velum's oral
        surface); the tongue's parts ``tongue_tip``, ``tongue_blade``, ``tongue_dorsum`` (runs
        of the ``tongue`` contour) and control points ``tip``, ``blade``, ``dorsum`` (1, 2).
    """
    v = np.asarray(values, dtype=np.float64)
    jaw = v[_C["jaw_open_mm"]]
    low_inc = spline(rotate_jaw(LOWER_INCISOR, jaw), 4, closed=True)
    low_ctrl = rotate_jaw(LOWER_INCISOR, jaw)
    mand = rotate_jaw(MANDIBLE, jaw)
    floor = rotate_jaw(FLOOR, jaw)
    prot = v[_C["lip_protrusion_mm"]]
    # velum: from the end of the hard palate, raised against the pharynx wall or hanging down
    # (its free end, the uvula, rounded: 7 mm across)
    vel = float(np.clip(v[_C["velum_open"]], 0.0, 1.0))
    mix = lambda a, b: (1 - vel) * np.array(a) + vel * np.array(b)  # noqa: E731
    v_lo, v_tip, v_hi = (
        mix([52.0, 20.0], [48.8, 11.5]),
        mix([60.2, 25.6], [52.6, 4.8]),
        mix([54.0, 26.2], [55.8, 12.2]),
    )
    root_pt = np.array([44.0, 19.2])
    velum = spline(np.array([root_pt, v_lo, v_tip, v_hi, [44.0, 23.4]]), 6)
    velum_oral = spline(np.array([[40.0, 20.2], root_pt, v_lo, v_tip, v_hi]), 6)[6:19]
    # tongue tip: at its gap below the roof at its place, or (a large gap) down behind the
    # lower incisor
    place = float(np.clip(v[_C["tongue_tip_place"]], 0.0, 2.0))
    k = min(int(place), 1)
    # (floor(x + 0.5), not round(): the page's Math.round rounds halves the same way)
    i_tip = int(np.floor(_TIP_AT[k] + (place - k) * (_TIP_AT[k + 1] - _TIP_AT[k]) + 0.5))
    tip_gap = max(0.0, float(v[_C["tongue_tip_gap_mm"]]))
    curl = float(np.clip(v[_C["tongue_tip_curl"]], 0.0, 1.0))
    # the tip is a rounded apex: a circle of radius _APEX_MM kept at its gap from the roof along
    # the roof's normal; the apex points into the roof, and curled (retroflex) turns up and back
    # about the circle, so the curl keeps the gap and the tip behind the ridge stays smooth
    n_roof = _ROOF_N[i_tip]
    d_raised = _turn(-n_roof, -_CURL_RAD * curl)
    # (a curled contact presses 0.3 mm into the roof: its apex circle is drawn as contact;
    # a curled gap is widened by what the domed roof behind the ridge takes: measured 0.06-0.15
    # mm at curl 0.8)
    g_tip = min(tip_gap, 3.0)
    g_tip += curl * (
        min(1.0, g_tip / 0.7) * (0.11 + 0.03 * g_tip) - 0.3 * max(0.0, 1 - g_tip / 0.3)
    )
    apex = _APEX_MM * (1.0 + _CURL_APEX * curl)
    near = ROOF[i_tip] + n_roof * g_tip + (n_roof + d_raised) * apex
    # beyond 3 mm the tip goes down to rest against the lower incisor's lingual face, there
    # from 6 mm, pointing forward and down into it
    # (a curled tip stays up: er's, 4 mm off the roof, is raised and curled, not half down)
    down = float(np.clip((tip_gap - 3.0) / 3.0, 0.0, 1.0)) * (1.0 - curl)
    face = low_ctrl[6] - low_ctrl[5]  # the lingual face, upward
    face_n = np.array([face[1], -face[0]]) / np.hypot(*face)  # its normal, into the mouth
    # (low on the face, near the gum: the tongue's front then meets the floor without a notch)
    behind_lower = low_ctrl[6] + 0.4 * (low_ctrl[5] - low_ctrl[6]) + face_n * 0.3
    tip = near + down * (behind_lower - near)
    d = (1 - down) * d_raised - down * face_n
    d /= np.hypot(*d)
    up_side = np.array([d[1], -d[0]])  # across the apex, toward the blade
    centre = tip - d * apex
    # the rounded end spans the apex +-_APEX_SPAN_RAD; the underside leaves it along its tangent
    ca, sa = np.cos(_APEX_SPAN_RAD), np.sin(_APEX_SPAN_RAD)
    # (curled, the upper side leaves the apex sooner, heading back to the blade: the hollow
    # behind a retroflex tip stays shallow, not a V behind a knob)
    span = _APEX_SPAN_RAD + _CURL_SPAN_RAD * curl
    over_tip = centre + apex * (np.cos(span) * d + np.sin(span) * up_side)
    under_tip = centre + apex * (ca * d - sa * up_side)
    blade = ROOF[_BLADE_AT] + _ROOF_N[_BLADE_AT] * _lowered(
        v[_C["tongue_blade_gap_mm"]], _BULGE_BLADE
    )
    # the dorsum: along the back of the hard palate and the velum's oral surface
    back = float(np.clip(v[_C["tongue_dorsum_back"]], 0.0, 1.0))
    upper_back = np.concatenate([ROOF[_DORSUM_HARD_AT:-1], velum_oral[1:]])
    ub_n = _normals(upper_back)
    j = int(np.floor(back * (len(upper_back) - 1) * 0.72 + 0.5))
    dorsum = upper_back[j] + ub_n[j] * _lowered(v[_C["tongue_dorsum_gap_mm"]], _BULGE_DORSUM)
    root_back = float(np.clip(v[_C["tongue_root_back"]], 0.0, 1.0))
    root = np.array([45.0 + 9.0 * root_back, -5.0])
    root_low = np.array([45.0 + 5.0 * root_back, -18.0])
    blade = np.array([max(blade[0], over_tip[0] + 3.5), blade[1]])
    # the tongue's base: on the mouth floor, from behind the lower incisor (a raised tip
    # lifts the underside off the floor's front: the sublingual space) to the vallecula
    base_front = low_ctrl[5] + [1.2, -1.8] + (1.0 - down) * np.array([2.5, -3.5])
    # the underside runs back along the apex's axis to the floor (raised), or straight down the
    # lower incisor to the floor (lowered)
    flank = under_tip - 4.0 * (sa * d + ca * up_side)
    # (no further back than a third of the way to the floor: a long underside, the jaw wide open
    # under a raised tip, stays one smooth curve)
    third = under_tip + (base_front - under_tip) / 3.0
    under2 = np.array([min(max(flank[0], base_front[0] + 0.5), max(third[0], flank[0])),
                       max(flank[1], base_front[1] + 2.0)])  # fmt: skip
    under2 = under2 + down * (0.5 * (under_tip + base_front) - under2)
    ctrl = np.array(
        [tip, over_tip, blade, dorsum, root, root_low, floor[3], floor[2], floor[1], base_front,
         under2, under_tip]
    )  # fmt: skip
    n_seg = 8
    tongue = spline(ctrl, n_seg, closed=True, centripetal=True)
    # lips: the lower lip rides on the jaw (its inner top at its gap from the upper incisor's
    # edge, toward where the jaw carries it: in front of the lower incisor's edge; f: touching
    # the incisor), its stomion 5 mm in front; the upper lip's edge above it by the aperture
    lt = max(0.0, float(v[_C["lip_teeth_gap_mm"]]))
    # (near the incisor, below 3 mm, the lip comes up and forward to it, as f's lip does)
    carry = rotate_jaw(_LIP_CARRY, jaw)
    s_carry = float(np.clip((lt - 3.0) / 5.0, 0.0, 1.0))
    towards = (1 - s_carry) * np.array([-0.8, -0.6]) + s_carry * carry / np.hypot(*carry)
    # protruded, the lower lip everts: forward and a little up, its red furthest
    l_in = lt * towards / np.hypot(*towards) + [-0.5 * prot, 0.2 * prot]
    l_top = l_in + [-4.5 - 0.3 * prot, -0.8]
    ap = max(0.0, float(v[_C["lip_aperture_mm"]]))
    # closed, the lips meet; open, the upper lip's edge hangs from the maxilla (x -10 mm)
    w = float(np.exp(-ap / 3.0))
    # (its edge rises no higher than 3 mm above the incisor's: the lip cannot fold over it)
    u_low = np.array([w * l_top[0] + (1 - w) * (-10.0 - prot), min(l_top[1] + ap, 3.0)])
    lab = rotate_jaw(np.array([[0.2, -4.0], [0.3, -9.5], [-1.5, -12.5]]), jaw)
    # each lip's profile: the skin, the vermilion border (the lip's most forward point) and the
    # red's rounded front down (up) to the stomion; protruded, the red pushes forward most
    ls = u_low + [-3.3 - 0.2 * prot, 6.5]
    nose = np.array([-12.5, 17.0])  # subnasale
    # behind its edge the upper lip's underside lies on the lower lip, then rises along the
    # upper incisor's labial face
    upper_ctrl = np.array(
        [nose, 0.5 * (nose + ls) + [1.2, 0.0], ls, u_low + [-2.9 - 0.2 * prot, 3.0], u_low,
         u_low + [3.0, 0.6], [min(-2.2, u_low[0] + 6.5), u_low[1] + 2.0],
         [-1.6, max(u_low[1] + 4.5, 4.5)], [-1.7, 10.5], [-3.5, 15.0]]
    )  # fmt: skip
    upper_lip = spline(upper_ctrl, 6, closed=True, centripetal=True)
    lower_ctrl = np.array(
        [l_top, l_top + [-2.8 - 0.2 * prot, -2.8], l_top + [-2.4 - 0.2 * prot, -6.5],
         mand[0] + [0.4, 0.4], lab[2] + [-1.0, 0.0], lab[1] + [-0.9, 0.0], lab[0] + [-0.9, 0.0],
         l_in, l_in + [-2.0, 0.4]]
    )  # fmt: skip
    lower_lip = spline(lower_ctrl, 6, closed=True, centripetal=True)
    # the red (vermilion): a crescent from the border round the free edge to the wet line
    # behind it (the outline's own run), back inside the lip along a curve ~4 mm deep
    run = upper_lip[2 * 6 : 5 * 6 + 1]
    inner = spline(np.array([run[-1], u_low + [1.2, 3.0], ls + [2.3, -1.0], run[0]]), 4)
    upper_red = np.concatenate([run, inner[1:-1]])
    run = np.concatenate([lower_lip[8 * 6 :], lower_lip[: 2 * 6 + 1]])
    inner = spline(np.array([run[-1], l_top + [1.0 - 0.3 * prot, -3.5], run[0]]), 4)
    lower_red = np.concatenate([run, inner[1:-1]])
    m = len(ctrl) * n_seg
    return {
        "velum": velum,
        "velum_oral": velum_oral,
        "tongue": tongue,
        # the parts of the tongue's contour each gap is measured from (its samples per segment)
        "tongue_tip": np.concatenate([tongue[m - 2 * n_seg :], tongue[: n_seg + 1]]),
        "tongue_blade": tongue[n_seg + n_seg // 2 : 2 * n_seg + n_seg // 2 + 1],
        "tongue_dorsum": tongue[2 * n_seg + n_seg // 2 : 5 * n_seg + 1],
        "upper_lip": upper_lip,
        "lower_lip": lower_lip,
        "upper_red": upper_red,
        "lower_red": lower_red,
        # the lips' visible outlines (the rest of each outline joins the face or the gum):
        # the upper from the nose to the incisor, the lower from the incisor to the chin's fold
        "upper_edge": upper_lip[: 7 * 6 + 1],
        "lower_edge": np.concatenate([lower_lip[6 * 6 :], lower_lip[: 3 * 6 + 1]]),
        "epiglottis": spline(EPIGLOTTIS + [4.0 * (root_back - 0.5), 0.0], 4, closed=True),
        # the tongue's outline: its free surface, from the underside to the vallecula (its base
        # on the mouth floor is not outlined: the tongue grows from it)
        "tongue_surface": np.concatenate([tongue[10 * n_seg :], tongue[: 6 * n_seg + 1]]),
        "lower_incisor": low_inc,
        "mandible": mand,
        "floor": floor,
        "tip": tip[None],
        "blade": blade[None],
        "dorsum": dorsum[None],
        "u_low": u_low[None],
        "l_top": l_top[None],
        # the lips' inner surfaces, from the mouth's edge to the teeth / from the teeth back
        "upper_inner": upper_lip[4 * 6 : 7 * 6 + 1],
        "lower_inner": np.concatenate([lower_lip[6 * 6 :], lower_lip[:1]]),
    }


# --- gaps measured on the drawing -----------------------------------------------------------
#: The CSV's gap columns measured here, in :data:`~ttvs.types.ARTICULATOR_COLUMNS` order.
GAP_COLUMNS = ("lip_teeth_gap_mm", "tongue_tip_gap_mm", "tongue_blade_gap_mm",
               "tongue_dorsum_gap_mm")  # fmt: skip
#: the roof the tip is measured to: the upper incisor's lingual face, the ridge, post-alveolar
_ROOF_FRONT = ROOF[: _TIP_AT[2] + 8]
#: the hard palate (the blade's): from behind the ridge to the velum
_HARD = ROOF[_TIP_AT[1] :]


def _cross(a0, a1, b0, b1) -> bool:
    """Do any segment of polyline a and any of polyline b intersect? (vectorized)"""
    d1 = a1 - a0  # (n, 2)
    d2 = b1 - b0  # (m, 2)
    den = d1[:, None, 0] * d2[None, :, 1] - d1[:, None, 1] * d2[None, :, 0]
    w = b0[None, :, :] - a0[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (w[..., 0] * d2[None, :, 1] - w[..., 1] * d2[None, :, 0]) / den
        u = (w[..., 0] * d1[:, None, 1] - w[..., 1] * d1[:, None, 0]) / den
    return bool(np.any((den != 0) & (s >= 0) & (s <= 1) & (u >= 0) & (u <= 1)))


def _point_seg(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Smallest distance from points ``p`` (n, 2) to segments ``a``-``b`` (m, 2)."""
    ab = b - a
    L = np.maximum((ab**2).sum(1), 1e-18)
    t = np.clip(((p[:, None, :] - a[None]) * ab[None]).sum(-1) / L[None], 0.0, 1.0)
    q = a[None] + t[..., None] * ab[None]
    return float(np.sqrt(((p[:, None, :] - q) ** 2).sum(-1)).min())


def distance(a: np.ndarray, b: np.ndarray, *, closed: bool = False) -> float:
    """Smallest distance (mm) between polylines ``a`` and ``b`` (k, 2); 0 if they cross or, with
    ``closed`` (both are outlines), one lies inside the other."""
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    if closed:
        a, b = np.concatenate([a, a[:1]]), np.concatenate([b, b[:1]])
    if _cross(a[:-1], a[1:], b[:-1], b[1:]):
        return 0.0
    if closed and (_inside(b[:1], a) or _inside(a[:1], b)):
        return 0.0
    return min(_point_seg(b, a[:-1], a[1:]), _point_seg(a, b[:-1], b[1:]))


def _inside(p: np.ndarray, poly: np.ndarray) -> bool:
    x, y = p[0]
    x0, y0, x1, y1 = poly[:-1, 0], poly[:-1, 1], poly[1:, 0], poly[1:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        hit = ((y0 > y) != (y1 > y)) & (x < x0 + (y - y0) * (x1 - x0) / (y1 - y0))
    return bool(hit.sum() % 2)


def gaps(values: np.ndarray) -> np.ndarray:
    """The gaps of each row measured between the drawn contours (0 = contact or overlap).

    Parameters
    ----------
    values : ndarray, shape (n, len(ARTICULATOR_COLUMNS))

    Returns
    -------
    ndarray float64, shape (n, len(GAP_COLUMNS))
        Lower lip to the upper incisor; the tongue's tip to the roof from the incisor to behind
        the ridge; its blade to the hard palate; its dorsum to the velum's oral surface (and the
        back of the hard palate).
    """
    rows = np.atleast_2d(np.asarray(values, dtype=np.float64))
    out = np.empty((len(rows), len(GAP_COLUMNS)))
    for n, row in enumerate(rows):
        g = geometry(row)
        back = np.concatenate([ROOF[_DORSUM_HARD_AT:], g["velum_oral"]])
        out[n] = (
            distance(UPPER_INCISOR, g["lower_lip"], closed=True),
            distance(_ROOF_FRONT, g["tongue_tip"]),
            distance(_HARD, g["tongue_blade"]),
            distance(back, g["tongue_dorsum"]),
        )
    return out
