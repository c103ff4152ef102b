"""The mouth interior drawn inside the lips' opening (paper section 3).

A fixed model in the opening between the deformed inner upper and inner lower lip contours: a
cavity that darkens away from the lips, the tongue riding on the jaw (tip and body follow FAPs 44,
45, 46, 47), the lower teeth moving with the jaw (FAP 3 displacement, FAP 15 sideways), the upper
teeth and gum fixed to the skull (hanging from the *neutral* upper inner lip line), and in front
of everything the lips' wet inner surface, which covers the top of the upper teeth and the bottom
of the lower ones as the lips part.

Light is the photo's: the teeth are the sclera's colour (sampled in the eye contours when the
face is loaded, :func:`face_colors`) times the enamel's albedo and tint, dimmed by the mouth's
aperture, the upper lip's shadow, the arch turning away and lip protrusion; rounded, protruded
lips hold the opening ahead of the teeth like a short tube (:meth:`MouthModel.tube`): the light
let in falls with the opening's view factor from the teeth, the crowns lie in the upper lip's
longer shadow, only the incisal edges stay lit and the gap under them dark. The inner lip is
the photo's lip colour, darker and wetter. Teeth are shaded one by one (a smooth convex profile and
rounded biting corners), never outlined.

Everything is clipped to the opening, with an exact per-column vertical coverage as anti-aliasing:
nothing is drawn outside the lips and nothing at all when the lips touch. The layer is computed
on the opening's bounding box only (a few thousand pixels) with numpy. The web page draws the
same model with the same numbers (``mouth_document`` in the face document; app.js drawMouth).

All lengths below are in units of the face's MNS0 or MW0 (mouth-nose separation, mouth width), so
the model scales with the face and the output size.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import cv2
import numpy as np

try:  # the clip ufunc itself (numpy >= 2; numpy 1.x: numpy.core)
    from numpy._core.umath import clip as _uclip
except ImportError:  # pragma: no cover
    from numpy.core.umath import clip as _uclip

from ttvs import resources
from ttvs.types import Face

log = logging.getLogger(__name__)

__all__ = [
    "MouthModel",
    "InnerLips",
    "find_inner_lips",
    "opening_area",
    "face_colors",
    "mouth_document",
]

# The model's numbers (colours, dental geometry, light) and their provenance: data/render/mouth.toml
_P = resources.load_toml("render/mouth.toml")
_C = {k: np.array(v, dtype=np.float32) for k, v in _P["colors"].items()}
_G = _P["geometry"]
_L = _P["light"]
_T = _P["teeth"]
_W = _P["inner_lip"]
_U = _P["tube"]

_PALETTE_KEYS = (
    "cavity_edge", "cavity_deep", "tongue_dark", "tongue", "teeth", "gum", "shadow", "inner_lip",
)  # fmt: skip

# geometry, in MNS0 (vertical) and MW0 (horizontal) of the face
UPPER_TEETH_TOP = float(_G["upper_teeth_top"])
UPPER_TEETH_EDGE = float(_G["upper_teeth_edge"])
TEETH_OVERLAP = float(_G["teeth_overlap"])
LOWER_TEETH_HEIGHT = float(_G["lower_teeth_height"])
UPPER_TEETH_HALF_WIDTH = float(_G["upper_teeth_half_width"])
LOWER_TEETH_HALF_WIDTH = float(_G["lower_teeth_half_width"])
TOOTH_BOUNDARIES = tuple(float(x) for x in _G["tooth_boundaries"])
TONGUE_HALF_WIDTH = float(_G["tongue_half_width"])
TIP_GAIN = float(_G["tip_gain"])
BODY_GAIN = float(_G["body_gain"])
MIN_OPENING_PX2 = float(_L["min_opening_px2"])
#: a column whose lip contour moves more than this (px) across it is covered sub-column by
#: sub-column (anti-aliasing the steep corners); elsewhere at its mean edges
STEEP_PX = float(_L["steep_px"])


@dataclass(frozen=True)
class InnerLips:
    """The inner lip contours as mesh vertex chains, each ordered by increasing neutral x.

    Both chains start and end at the two inner lip corners (shared vertices in a slit mesh).
    """

    upper: np.ndarray  #: intp, shape (n_u,)
    lower: np.ndarray  #: intp, shape (n_l,)


def _boundary_loops(triangles: np.ndarray) -> list[list[int]]:
    """Closed loops of mesh boundary edges (edges used by exactly one triangle)."""
    t = np.asarray(triangles, dtype=np.int64)
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    key = np.sort(e, axis=1)
    uniq, counts = np.unique(key, axis=0, return_counts=True)
    bnd = uniq[counts == 1]
    nbrs: dict[int, list[int]] = {}
    for a, b in bnd.tolist():
        nbrs.setdefault(a, []).append(b)
        nbrs.setdefault(b, []).append(a)
    loops, seen_edges = [], set()
    for a, b in bnd.tolist():
        if (a, b) in seen_edges:
            continue
        loop = [a]
        prev, cur = a, b
        seen_edges.update({(a, b), (b, a)})
        while cur != a and len(loop) <= len(nbrs):
            loop.append(cur)
            nxt = [n for n in nbrs[cur] if n != prev and (cur, n) not in seen_edges]
            if not nxt:
                break
            prev, cur = cur, nxt[0]
            seen_edges.update({(prev, cur), (cur, prev)})
        if cur == a and len(loop) >= 3:
            loops.append(loop)
    return loops


def find_inner_lips(face: Face) -> InnerLips | None:
    """Locate the inner lip contours of a face mesh.

    The mouth of a mesh that can open is a slit: a hole whose boundary is the inner lip contour.
    That hole is found from the topology (the boundary loop holding FDP 2.2/2.3, else the lowest
    inner hole); it is split into upper and lower chains at the lip corners (FDP 2.4/2.5, else the
    extreme x). Without a slit, the inner-lip feature points 2.5-2.7-2.2-2.6-2.4 and
    2.5-2.9-2.3-2.8-2.4 are used. Returns None (no mouth interior) when neither is available.
    """
    v = np.asarray(face.vertices, dtype=np.float64)
    fp = dict(face.feature_points)
    loops = _boundary_loops(face.triangles)
    inner: list[list[int]] = []
    if len(loops) > 1:
        # the outer boundary is the loop with the largest bounding box
        areas = [np.ptp(v[lp, 0]) * np.ptp(v[lp, 1]) + np.ptp(v[lp, 0]) for lp in loops]
        outer = int(np.argmax(areas))
        inner = [lp for i, lp in enumerate(loops) if i != outer]
    mouth = None
    marks = {fp[k] for k in ("2.2", "2.3", "2.4", "2.5") if k in fp}
    for lp in inner:
        if marks & set(lp):
            mouth = lp
            break
    if mouth is None and inner and not marks:
        mouth = max(inner, key=lambda lp: v[lp, 1].mean())
    if mouth is None:
        keys_u = ("2.5", "2.7", "2.2", "2.6", "2.4")
        keys_l = ("2.5", "2.9", "2.3", "2.8", "2.4")
        if all(k in fp for k in keys_u + keys_l):
            up = np.array([fp[k] for k in keys_u], dtype=np.intp)
            lo = np.array([fp[k] for k in keys_l], dtype=np.intp)
            return InnerLips(_by_x(v, up), _by_x(v, lo))
        log.warning("face %r: no mouth opening in the mesh; no mouth interior", face.name)
        return None
    lp = np.array(mouth, dtype=np.intp)
    if "2.4" in fp and "2.5" in fp and fp["2.4"] in mouth and fp["2.5"] in mouth:
        c1, c2 = mouth.index(fp["2.5"]), mouth.index(fp["2.4"])
    else:
        c1, c2 = int(np.argmin(v[lp, 0])), int(np.argmax(v[lp, 0]))
    if c1 > c2:
        c1, c2 = c2, c1
    chain_a = lp[c1 : c2 + 1]
    chain_b = np.concatenate([lp[c2:], lp[: c1 + 1]])
    if "2.2" in fp and fp["2.2"] in chain_b[1:-1] or "2.3" in fp and fp["2.3"] in chain_a[1:-1]:
        chain_a, chain_b = chain_b, chain_a
    elif not ("2.2" in fp and fp["2.2"] in chain_a[1:-1]):
        # no labels: the upper chain is the one whose triangles lie above it
        if _side_y(face, chain_a) > _side_y(face, chain_b):
            chain_a, chain_b = chain_b, chain_a
    return InnerLips(_by_x(v, chain_a), _by_x(v, chain_b))


def _by_x(v: np.ndarray, chain: np.ndarray) -> np.ndarray:
    """The chain ordered from its lower-x end to its higher-x end (it keeps its order)."""
    return chain if v[chain[0], 0] <= v[chain[-1], 0] else chain[::-1]


def _side_y(face: Face, chain: np.ndarray) -> float:
    """Mean y of the centroids of the triangles touching the chain's interior vertices."""
    inner = chain[1:-1] if chain.size > 2 else chain
    touch = np.isin(face.triangles, inner).any(axis=1)
    return float(face.vertices[face.triangles[touch]].mean(axis=(0, 1))[1])


def opening_area(upper: np.ndarray, lower: np.ndarray) -> float:
    """Area in px^2 of the opening between two contours (shoelace; 0 when they cross or touch).

    Parameters
    ----------
    upper, lower : ndarray, shape (n, 2)
        The inner upper and lower lip contours, each from one corner to the other in the same
        direction.

    Examples
    --------
    >>> up = np.array([[0.0, 0.0], [1.0, -1.0], [2.0, 0.0]])
    >>> opening_area(up, up * [1, -1])
    2.0
    >>> opening_area(up, up)
    0.0
    """
    poly = np.concatenate([upper, lower[::-1]])
    x, y = poly[:, 0], poly[:, 1]
    a = 0.5 * float(np.dot(x[:-1], y[1:]) - np.dot(y[:-1], x[1:]) + x[-1] * y[0] - y[-1] * x[0])
    # with y down, upper (left to right) then lower (right to left) gives a positive area;
    # lips that cross give a negative one: closed
    return max(a, 0.0)


_SUBCOLUMNS = np.array([-0.375, -0.125, 0.125, 0.375])


def _clip(a, lo, hi, out=None):
    """``np.clip`` without its Python wrapper's per-call overhead (half its cost on the few
    thousand pixels of a mouth)."""
    return _uclip(a, lo, hi, out=out)


def _monotone(x: np.ndarray) -> np.ndarray:
    return np.maximum.accumulate(x)


def _luma(rgb: np.ndarray) -> np.ndarray:
    return rgb[..., 0] * 0.299 + rgb[..., 1] * 0.587 + rgb[..., 2] * 0.114


def _polygon_pixels(image: np.ndarray, poly: np.ndarray, erode: int = 0) -> np.ndarray:
    """RGB pixels (n, 3) inside a polygon of photo-pixel points (optionally eroded)."""
    h, w = image.shape[:2]
    lo = np.maximum(np.floor(poly.min(axis=0)).astype(int) - 2, 0)
    hi = np.minimum(np.ceil(poly.max(axis=0)).astype(int) + 3, [w, h])
    if np.any(hi - lo < 3):
        return np.zeros((0, 3), np.float32)
    mask = np.zeros((hi[1] - lo[1], hi[0] - lo[0]), np.uint8)
    cv2.fillPoly(mask, [np.round((poly - lo) * 4).astype(np.int32)], 1, cv2.LINE_8, 2)
    if erode:
        mask = cv2.erode(mask, np.ones((2 * erode + 1,) * 2, np.uint8))
    region = image[lo[1] : hi[1], lo[0] : hi[0]]
    return region[mask > 0].astype(np.float32)


def _ring_pixels(image: np.ndarray, poly: np.ndarray | None, width_px: float) -> np.ndarray:
    """RGB pixels (n, 3) in a ring ``width_px`` wide around a polygon (2 px off its edge)."""
    if poly is None or width_px < 2:
        return np.zeros((0, 3), np.float32)
    g = int(round(width_px))
    h, w = image.shape[:2]
    lo = np.maximum(np.floor(poly.min(axis=0)).astype(int) - g - 3, 0)
    hi = np.minimum(np.ceil(poly.max(axis=0)).astype(int) + g + 4, [w, h])
    if np.any(hi - lo < 3):
        return np.zeros((0, 3), np.float32)
    inside = np.zeros((hi[1] - lo[1], hi[0] - lo[0]), np.uint8)
    cv2.fillPoly(inside, [np.round(poly - lo).astype(np.int32)], 1)
    outer = cv2.dilate(inside, np.ones((2 * g + 1,) * 2, np.uint8))
    near = cv2.dilate(inside, np.ones((5, 5), np.uint8))
    region = image[lo[1] : hi[1], lo[0] : hi[0]]
    return region[(outer > 0) & (near == 0)].astype(np.float32)


def _closed(face: Face, upper: str, lower: str) -> np.ndarray | None:
    c = face.contours
    if upper not in c or lower not in c or len(c[upper]) < 3 or len(c[lower]) < 3:
        return None
    v = np.asarray(face.vertices, dtype=np.float64)
    return np.concatenate([v[list(c[upper])], v[list(c[lower])][::-1]])


def face_colors(face: Face) -> dict[str, list[float]]:
    """The photo's own eye-white and lip colours and its light at the mouth, which light the
    mouth interior.

    ``sclera``: inside both eye contours (eroded by 1 px off the lashes), the pixels of low
    saturation (not iris, skin or lashes) in the top tenth of luma; the brighter eye wins (the
    lit side of the face). ``lip``: the median of the upper and lower vermilion (between the
    inner and outer lip contours). The data table's defaults stand in for a face without those
    contours or with too few such pixels.

    Returns
    -------
    dict
        ``{"sclera": [r, g, b], "lip": [r, g, b], "light": ratio}``: colours 0..255; ``light``
        is the lit skin's luma around the lips over that around the eyes (clamped to the data
        table's ``light_min``..``light_max``; 1 without the contours).
    """
    img = face.image
    sclera = None
    best = -1.0
    for eye in ("r", "l"):
        poly = _closed(face, f"eye_{eye}_upper", f"eye_{eye}_lower")
        if poly is None:
            continue
        px = _polygon_pixels(img, poly, erode=1)
        if len(px) < 20:
            continue
        mx, mn = px.max(axis=1), px.min(axis=1)
        grey = px[(mx - mn) < 0.28 * np.maximum(mx, 1.0)]
        if len(grey) < 8:
            continue
        lum = _luma(grey)
        top = grey[lum >= np.percentile(lum, 90)]
        val = float(_luma(top.mean(axis=0)))
        if val > best:
            best, sclera = val, top.mean(axis=0)
    # the light at the mouth against the light at the eyes: lit skin (upper quartile of luma)
    # in a ring around the outer lips and around both eyes; the eye whites, read in the eyes'
    # light, then light the teeth in the mouth's (the default photo's eyes sit in the brows'
    # shadow: 1.4)
    ring_px = float(_L["light_ring"]) * float(face.fapu.get("MNS0", 0.0))
    eyes = [_ring_pixels(img, _closed(face, f"eye_{e}_upper", f"eye_{e}_lower"), ring_px)
            for e in ("r", "l")]  # fmt: skip
    mouth_ring = _ring_pixels(img, _closed(face, "lip_outer_upper", "lip_outer_lower"), ring_px)
    eye_px = np.concatenate([e for e in eyes if len(e)] or [np.zeros((0, 3), np.float32)])
    light = 1.0
    if len(eye_px) >= 50 and len(mouth_ring) >= 50:
        light = float(
            np.percentile(_luma(mouth_ring), 75) / max(np.percentile(_luma(eye_px), 75), 1)
        )
        light = min(max(light, float(_L["light_min"])), float(_L["light_max"]))
    lips = []
    for side in ("upper", "lower"):
        poly = _closed(face, f"lip_outer_{side}", f"lip_inner_{side}")
        if poly is not None:
            lips.append(_polygon_pixels(img, poly))
    lip_px = np.concatenate(lips) if lips else np.zeros((0, 3), np.float32)
    lip = np.median(lip_px, axis=0) if len(lip_px) >= 20 else _C["lip_default"]
    if sclera is None:
        sclera = _C["sclera_default"]
    return {
        "sclera": [round(float(x), 2) for x in sclera],
        "lip": [round(float(x), 2) for x in lip],
        "light": round(light, 4),
    }


def _teeth_rgb(sclera: np.ndarray) -> np.ndarray:
    """The teeth's colour in full light, float32 (3,): the sclera's (its colour cast partly
    neutralized), times the enamel's albedo and ivory tint."""
    sclera = np.asarray(sclera, dtype=np.float32)
    k = float(_T["neutral"])
    white = k * float(_luma(sclera)) + (1.0 - k) * sclera
    return (white * float(_T["albedo"]) * np.asarray(_T["tint"])).astype(np.float32)


def mouth_document(face: Face) -> dict:
    """The mouth model for a browser renderer: the data table, this face's colours (``face``)
    and the inner lip's vertex chains (``upper``, ``lower``) the renderer uses."""
    doc = {k: (dict(v) if isinstance(v, dict) else v) for k, v in _P.items()}
    doc["face"] = face_colors(face)
    # for readers of the document: the teeth's colour in full light (the page derives it too)
    teeth = _teeth_rgb(doc["face"]["sclera"]) * doc["face"]["light"]
    doc["colors"]["teeth"] = [round(float(x), 2) for x in teeth]
    lips = find_inner_lips(face)
    if lips is not None:  # the renderer's own inner-lip chains (vertex indices, by neutral x)
        doc["upper"] = [int(i) for i in lips.upper]
        doc["lower"] = [int(i) for i in lips.lower]
    return doc


class MouthModel:
    """Draws the mouth interior of one face at one output resolution.

    Everything fixed to the skull is computed once per face: per column of the area any opening
    can reach (the neutral mouth, 0.6 MW0 wider on each side, from 0.6 MNS0 above the lip line to
    4 MNS0 below it) the lip line, the arch and the teeth one by one; per pixel the upper teeth's
    and the gum's visibility, translucency and shading. A frame then evaluates only what moves
    (lips, jaw, tongue, light) on the opening's bounding box, in float32.

    Parameters
    ----------
    lips : InnerLips
        The inner lip vertex chains.
    neutral : ndarray, float64, shape (V, 2)
        Neutral vertex positions in output pixels.
    mns_px, mw_px : float
        MNS0 and MW0 of the face in output pixels.
    colors : dict, optional
        The face's sampled colours (:func:`face_colors`); the table's defaults if omitted.
    """

    def __init__(
        self,
        lips: InnerLips,
        neutral: np.ndarray,
        mns_px: float,
        mw_px: float,
        colors: dict | None = None,
    ) -> None:
        self.lips = lips
        self.mns = float(mns_px)
        self.mw = float(mw_px)
        mns, mw = self.mns, self.mw
        up = neutral[lips.upper]
        lo = neutral[lips.lower]
        self._nu_x, self._nu_y = _monotone(up[:, 0]), up[:, 1].copy()
        self._nl_x, self._nl_y = _monotone(lo[:, 0]), lo[:, 1].copy()
        self.center_x = 0.5 * (up[0, 0] + up[-1, 0])  # the skull's midline at the mouth
        colors = colors or {}
        sclera = np.asarray(colors.get("sclera", _C["sclera_default"]), dtype=np.float32)
        lip = np.asarray(colors.get("lip", _C["lip_default"]), dtype=np.float32)
        #: the teeth's colour in full light: the sclera's, times enamel albedo and ivory tint
        self.sclera_luma = float(_luma(sclera))
        #: the photo's light at the mouth over its light at the eyes (face_colors)
        self.light_ratio = float(colors.get("light", 1.0))
        #: the eye whites' luma as they would be lit at the mouth: the teeth's reference
        self.white_luma = self.sclera_luma * self.light_ratio
        self.teeth_rgb = _teeth_rgb(sclera) * np.float32(self.light_ratio)
        self.inner_lip_rgb = (lip * np.asarray(_W["gain"], dtype=np.float32)).astype(np.float32)
        #: the colours the interior is a per-pixel weighted sum of (order: _PALETTE_KEYS)
        self._palette = np.stack(
            [_C["cavity_edge"], _C["cavity_deep"], _C["tongue_dark"], _C["tongue"],
             self.teeth_rgb, _C["gum"], _C["shadow"], self.inner_lip_rgb]
        ).astype(np.float32)  # fmt: skip
        self._palette_t = np.ascontiguousarray(self._palette.T)

        # the area any opening can reach (output px): columns xa.., rows ya..
        pts = np.concatenate([up, lo])
        self._xa = int(np.floor(pts[:, 0].min() - 0.6 * mw))
        self._ya = int(np.floor(pts[:, 1].min() - 0.6 * mns))
        xb = int(np.ceil(pts[:, 0].max() + 0.6 * mw)) + 1
        yb = int(np.ceil(pts[:, 1].max() + 4.0 * mns)) + 1
        x = np.arange(self._xa, xb, dtype=np.float64)
        y = np.arange(self._ya, yb, dtype=np.float64)[:, None]
        line_y = np.interp(x, self._nu_x, self._nu_y)  # the skull's reference line
        dx = x - self.center_x
        ux = np.clip(dx / (UPPER_TEETH_HALF_WIDTH * mw), -1.5, 1.5)
        # teeth one by one along the arch, convex (darker at their sides, smoothly)
        bounds = np.asarray(TOOTH_BOUNDARIES, dtype=np.float64) * mw
        tooth = np.interp(np.abs(dx), bounds, np.arange(bounds.size, dtype=np.float64))
        ring = 0.5 + 0.5 * np.cos(2.0 * np.pi * tooth)  # 1 between two teeth, 0 mid-tooth
        shade = 1.0 - float(_T["tooth_shade"]) * ring
        corner = ring**4 * float(_T["notch"]) * mns  # rounded biting corners
        ut_edge0 = line_y + UPPER_TEETH_EDGE * mns * (
            1.0 - float(_G["arch"]) * np.minimum(ux**2, 1)
        )
        ut_top = line_y + UPPER_TEETH_TOP * mns
        ut_edge = ut_edge0 - corner
        side_u = np.clip((1.0 - np.abs(ux)) * 4.0, 0.0, 1.0)
        ut_lit = shade * (1.0 - float(_T["side_dark"]) * np.minimum(ux**2, 1.0))
        # gum and upper teeth: fixed to the skull, one picture per face; the crowns darken a
        # little toward the gum (the lip's shadow, the arch leaning back)
        a_gum = np.clip(ut_top - y + 0.5, 0.0, 1.0) * side_u
        a_ut = np.clip(y - ut_top + 0.5, 0.0, 1.0) * np.clip(ut_edge - y + 0.5, 0.0, 1.0) * side_u
        crown = 1.0 - float(_T["crown_dark"]) * np.clip((ut_edge0 - y) / (0.5 * mns), 0.0, 1.0)
        # the incisal edge is translucent: the cavity or the tongue behind shows through
        tr = float(_T["translucency"]) * np.clip(
            1.0 - (ut_edge - y) / (float(_T["translucent_len"]) * mns), 0.0, 1.0
        )
        f32 = np.float32
        self._a_ut, self._a_gum, self._tr = a_ut.astype(f32), a_gum.astype(f32), tr.astype(f32)
        self._ut_own = (a_ut * (1.0 - tr)).astype(f32)  # the teeth's own colour shows
        self._ut_lit = (a_ut * (1.0 - tr) * ut_lit * crown).astype(f32)  # ... this bright
        self._gum = (a_gum * (1.0 - a_ut)).astype(f32)
        self._gum_bottom = float(ut_top.max() + 0.5)  # no gum below this row
        self._rest = ((1.0 - a_ut) * (1.0 - a_gum)).astype(f32)  # what they leave visible
        self._back = (a_ut * tr).astype(f32) + self._rest  # ... and through the edge
        self._line_y, self._dx = line_y.astype(f32), dx.astype(f32)
        self._ut_edge0 = ut_edge0.astype(f32)
        self._corner = corner.astype(f32)
        self._shade = shade.astype(f32)
        # the neutral mesh may keep a hairline gap between the lips: only opening beyond it
        # counts (per sub-column)
        xsub = (x[:, None] + _SUBCOLUMNS).ravel()
        gap = np.interp(xsub, self._nl_x, self._nl_y) - np.interp(xsub, self._nu_x, self._nu_y)
        self._gap_sub = np.maximum(gap, 0.0).reshape(-1, _SUBCOLUMNS.size).T.astype(f32)
        self._sub = (np.arange(x.size, dtype=np.float64) + _SUBCOLUMNS[:, None]).astype(f32)
        self._cols, self._rows = x.astype(f32), y.astype(f32)
        self._ring = np.concatenate([lips.upper, lips.lower[::-1]])
        # the lower jaw and the tongue seen with the jaw centred (FAP 15 = 0; else per frame)
        self._jaw0 = self._jaw_columns(dx, 0.0)

    def _jaw_columns(self, dx: np.ndarray, jaw_dx: float) -> dict[str, np.ndarray]:
        """Per column (float32): the lower teeth and the tongue, which ride on the jaw, for a
        sideways jaw shift ``jaw_dx`` (px)."""
        mw = self.mw
        lx = np.clip((dx - jaw_dx) / (LOWER_TEETH_HALF_WIDTH * mw), -1.5, 1.5)
        tx = (dx - jaw_dx) / (TONGUE_HALF_WIDTH * mw)
        cols = {
            "lt_arch": 0.10 * self.mns * lx**2,  # the lower edge drops at the arch's sides
            "side_l": np.clip((1.0 - np.abs(lx)) * 4.0, 0.0, 1.0),
            "lt_lit": float(_T["lower_gain"])
            * self._shade_for(dx - jaw_dx)
            * (1.0 - float(_T["side_dark"]) * np.minimum(lx**2, 1.0)),
            "tx2": tx**2,
            "t_side": np.clip((1.0 - np.abs(tx)) * float(_G["tongue_side_soft"]), 0.0, 1.0),
            # rounded across: the body turns away at its sides
            "t_round": 1.0 - 0.5 * np.minimum(tx**2, 1.0),
        }
        return {k: np.asarray(v, dtype=np.float32) for k, v in cols.items()}

    def _shade_for(self, dx: np.ndarray) -> np.ndarray:
        """Each tooth convex (darker at its sides, smoothly), at offsets ``dx`` from the midline."""
        bounds = np.asarray(TOOTH_BOUNDARIES, dtype=np.float64) * self.mw
        tooth = np.interp(np.abs(dx), bounds, np.arange(bounds.size, dtype=np.float64))
        return 1.0 - float(_T["tooth_shade"]) * (0.5 + 0.5 * np.cos(2.0 * np.pi * tooth))

    def tube(
        self, protrusion: float, open_h_px: float, half_width_px: float
    ) -> tuple[float, float, float, float]:
        """The light a protruded opening lets in (data table ``[tube]``).

        The lips pushed ahead of the teeth beyond the slight push of unrounded speech
        (``rest_push``) make a tube, ``depth`` x that excess deep. Its diffuse light reaches
        what lies at depth ``d`` behind an opening of half height ``a`` and half width ``b`` as
        the view factor ``sky = a / hypot(a, d) * b / hypot(b, d)``; the key light, from above,
        reaches the teeth fully but only below the upper lip's shadow, ``shadow_length`` x the
        excess long. Everything is as without the tube when there is no excess.

        Parameters
        ----------
        protrusion : float
            FAP16+ + FAP17+ (FAP units, MNS).
        open_h_px, half_width_px : float
            The opening's height and half width, output px.

        Returns
        -------
        sky : float
            The view factor, 0..1.
        lit : float
            The light on the teeth outside the upper lip's shadow, 0..1.
        lip_shadow : float
            How much darker the teeth are in the upper lip's shadow (the light there is
            ``lit x (1 - lip_shadow)``).
        shadow_px : float
            The shadow's full length below the lip's edge, px (it then fades over the table's
            ``light.lip_shadow_len``).
        """
        rounded = 0.5 * protrusion - float(_U["rest_push"])  # FAP units
        if rounded <= 0.0:
            return 1.0, 1.0, float(_L["lip_shadow"]), 0.0
        fapu_mns = self.mns / 1024.0
        d = float(_U["depth"]) * rounded * fapu_mns
        a, b = max(0.5 * open_h_px, 0.5), max(half_width_px, 0.5)
        sky = a / float(np.hypot(a, d)) * b / float(np.hypot(b, d))
        amb = float(_U["ambient"])
        lit = 1.0 - amb * (1.0 - sky)  # the key light, + the diffuse light the tube lets in
        # the upper lip's shadow deepens with the tube: the crowns under the protruded lip see
        # the opening past its overhang (its light: (1 - lip_shadow) x lit without the tube,
        # x sky^2 with it)
        lip_shadow = 1.0 - (1.0 - float(_L["lip_shadow"])) * sky * sky
        shadow_px = float(_U["shadow_length"]) * rounded * fapu_mns
        return sky, lit, lip_shadow, shadow_px

    def _tube_palette(self, sky: float) -> np.ndarray:
        """The palette (3, n) behind a protruded opening: the cavity's walls near the lips and
        the tongue lit by the diffuse light the tube lets in: the key light that reaches the
        teeth's edge falls on the upper teeth's back, not on them (the rest is lit per pixel).
        The warm bounce (``shadow``) stays: the lips' red inner walls surround what is in the
        tube, and it keeps the shadowed crowns a warm dark, which 4:2:0 video's shared chroma
        beside the red lips does not turn green (a neutral dark did: a* -6 after decoding)."""
        pal = self._palette.copy()
        deep = pal[1]
        k = np.float32(sky)
        pal[0] = deep + (pal[0] - deep) * k  # cavity_edge toward cavity_deep
        pal[2:4] *= k  # tongue_dark, tongue
        return np.ascontiguousarray(pal.T)

    def opening(self, vertices: np.ndarray) -> float:
        """Area of the lips' opening in px^2 for deformed output-pixel ``vertices``."""
        return opening_area(vertices[self.lips.upper], vertices[self.lips.lower])

    def draw(self, out: np.ndarray, vertices: np.ndarray, fap_values: np.ndarray) -> bool:
        """Draw the interior into ``out`` in place; False (nothing drawn) when the lips touch.

        Parameters
        ----------
        out : ndarray, uint8, shape (H, W, 3)
            The warped frame.
        vertices : ndarray, float64, shape (V, 2)
            Deformed vertices in output pixels.
        fap_values : ndarray, shape (68,)
            The frame's FAP values (FAP units).
        """
        ring = vertices[self._ring]  # the upper lip (corner to corner), then the lower reversed
        x, y = ring[:, 0], ring[:, 1]
        area = 0.5 * float(
            np.dot(x[:-1], y[1:]) - np.dot(y[:-1], x[1:]) + x[-1] * y[0] - y[-1] * x[0]
        )
        if area < MIN_OPENING_PX2:
            return False  # closed (or pressed) lips: no cavity, not even a line
        h_img, w_img = out.shape[:2]
        ny, nx = self._rest.shape
        (mnx, mny), (mxx, mxy) = ring.min(axis=0), ring.max(axis=0)
        x0 = max(int(np.floor(mnx)), 0, self._xa)
        x1 = min(int(np.ceil(mxx)) + 1, w_img, self._xa + nx)
        y0 = max(int(np.floor(mny)) - 1, 0, self._ya)
        y1 = min(int(np.ceil(mxy)) + 2, h_img, self._ya + ny)
        if x1 - x0 < 2 or y1 - y0 < 2:
            return False
        # the contours at 4 sub-columns per pixel (rows of yu_s, yl_s); a column's coverage is
        # its exact vertical coverage averaged over the sub-columns where a contour is steep
        # (the corners: anti-aliased too), taken once at the column's mean edges elsewhere (the
        # same to within STEEP_PX / 8)
        n = x1 - x0
        nu = self.lips.upper.size
        xsub = self._sub[:, :n] + float(x0)
        g = x0 - self._xa
        yu_s = np.interp(xsub, _monotone(x[:nu]), y[:nu]).astype(np.float32)
        yl_s = np.interp(xsub, _monotone(x[nu:][::-1]), y[nu:][::-1]).astype(np.float32)
        yl_s -= self._gap_sub[:, g : g + n]
        yu = (yu_s[0] + yu_s[1] + yu_s[2] + yu_s[3]) * 0.25
        yl = (yl_s[0] + yl_s[1] + yl_s[2] + yl_s[3]) * 0.25
        if float((yl - yu).max()) <= 0.02:
            return False
        ys = self._rows[y0 - self._ya : y1 - self._ya]
        cov = np.minimum(ys + 0.5, yl)
        cov -= np.maximum(ys - 0.5, yu)
        _clip(cov, 0.0, 1.0, out=cov)
        steep = np.flatnonzero(
            (np.abs(yu_s[3] - yu_s[0]) > STEEP_PX) | (np.abs(yl_s[3] - yl_s[0]) > STEEP_PX)
        )
        if steep.size:
            c = np.minimum(ys + 0.5, yl_s[:, None, steep])  # (4, h, n_steep)
            c -= np.maximum(ys - 0.5, yu_s[:, None, steep])
            _clip(c, 0.0, 1.0, out=c)
            cov[:, steep] = (c[0] + c[1] + c[2] + c[3]) * (1.0 / _SUBCOLUMNS.size)
        if not cov.any():
            return False
        xs = self._cols[x0 - self._xa : x1 - self._xa]
        rgb = self.shade(xs, ys, yu, yl, fap_values)  # (h, w, 3)
        # blend over the warped lips with the coverage: region + c (rgb - region), rounded
        region = out[y0:y1, x0:x1]
        base = region.astype(np.float32)
        cv2.subtract(rgb, base, rgb)
        cv2.multiply(rgb, cv2.merge((cov, cov, cov)), rgb)
        cv2.add(rgb, base, rgb)
        region[...] = cv2.convertScaleAbs(rgb)  # rounds half away from zero, saturates
        return True

    def shade(
        self,
        xs: np.ndarray,
        ys: np.ndarray,
        yu: np.ndarray,
        yl: np.ndarray,
        f: np.ndarray,
        layers: dict | None = None,
    ) -> np.ndarray:
        """The interior's colour ``(len(ys), len(xs), 3)`` (float32, 0..255) before clipping.

        Painted back to front, each element an alpha over what is behind: cavity, tongue,
        lower teeth, gum, upper teeth, then the inner lip surfaces. ``layers``, when given, is
        filled with each element's visibility (same shape as the picture, for tests).

        Parameters
        ----------
        xs : ndarray, float32, shape (w,)
            Consecutive pixel columns (output px) inside the model's area.
        ys : ndarray, float32, shape (h, 1)
            Consecutive pixel rows.
        yu, yl : ndarray, float32, shape (w,)
            The inner upper and lower lip's y in each column.
        f : ndarray, shape (68,)
            FAP values.
        """
        mns, mw = self.mns, self.mw
        fapu_mns, fapu_mw = mns / 1024.0, mw / 1024.0
        c0 = int(round(float(xs[0]))) - self._xa
        r0 = int(round(float(ys[0, 0]))) - self._ya
        ny, nx = self._rest.shape
        if 0 <= c0 and c0 + xs.size <= nx and 0 <= r0 and r0 + ys.shape[0] <= ny:
            cs, rs = slice(c0, c0 + xs.size), slice(r0, r0 + ys.shape[0])
        else:  # beyond the area any opening reaches (a test's view): its edges continue
            cs = np.clip(np.arange(c0, c0 + xs.size), 0, nx - 1)
            rs = np.clip(np.arange(r0, r0 + ys.shape[0]), 0, ny - 1)[:, None]
        jaw_dy = max(float(f[2]), 0.0) * fapu_mns  # FAP 3 open_jaw, down
        jaw_dx = -float(f[14]) * fapu_mw  # FAP 15 shift_jaw, positive to the face's right (-x)
        h_loc = np.maximum(yl - yu, 0.0)  # the local opening of each column
        open_h = float(h_loc.max())
        protrusion = max(float(f[15]), 0.0) + max(float(f[16]), 0.0)  # FAPs 16, 17 forward
        exposure = min(max(_L["base"] + _L["per_opening"] * open_h / mns, _L["base"]), _L["max"])
        slight = min(protrusion, 2.0 * float(_U["rest_push"]))  # the push of unrounded speech
        exposure *= 1.0 - _L["protrusion_drop"] * slight / _L["protrusion_full"]
        half_span = max(0.5 * float(xs[-1] - xs[0]), 1.0)
        # protruded lips: less light, the upper lip's shadow longer and deeper (1 and 0 without)
        sky, lit, lip_shadow, shadow_px = self.tube(protrusion, open_h, half_span)
        exposure *= lit
        corner_dark = 1.0 - (1.0 - _L["corner_dark"]) * sky

        # --- per column (1-D) ---
        line_y, ut_edge0, corner = self._line_y[cs], self._ut_edge0[cs], self._corner[cs]
        if jaw_dx == 0.0:
            jc = {k: v[cs] for k, v in self._jaw0.items()}
        else:
            jc = {k: v[cs] for k, v in self._jaw_columns(self._dx, jaw_dx).items()}
        ox = np.minimum(np.abs((xs - 0.5 * float(xs[0] + xs[-1])) / half_span), 1.0)
        # light on everything behind the lips: aperture, dark corners (x), the upper lip's
        # shadow (y, below)
        light_x = exposure * (1.0 - corner_dark * ox**3)
        if sky < 1.0:  # the tube's side walls shade the teeth and the mouth beside the middle
            light_x *= 1.0 - (1.0 - sky) * ox**2
        corner_dist = _L["corner_depth"] * half_span * (1.0 - ox)

        # lower teeth: with the jaw
        lt_top = line_y + ((UPPER_TEETH_EDGE - TEETH_OVERLAP) * mns + jaw_dy) + jc["lt_arch"]
        side_l, lt_lit = jc["side_l"], jc["lt_lit"]

        # tongue: rides on the jaw. Its body (wide, FAP 46 raises it) is a dome; its tip (FAP
        # 44) a rounded bell on it, as wide as the tip seen from the front at its base, joining
        # the body without a corner; one smooth outline wherever the tip goes
        thrust = min(max(float(f[44]) / 600.0, -1.0), 1.0)  # FAP 45 forward
        roll = float(f[46]) / 512.0  # FAP 47 (AU; 512 is a clear U)
        tip_w = float(_G["tip_half_width"]) / TONGUE_HALF_WIDTH * (1.0 + 0.25 * thrust)
        body_mid = float(_G["body_drop"]) * mns - BODY_GAIN * float(f[45]) * fapu_mns
        rest = (UPPER_TEETH_EDGE - TEETH_OVERLAP + float(_G["tongue_rest"])) * mns
        rest += float(_G["tongue_jaw"]) * jaw_dy
        tx2 = jc["tx2"]
        body_top = line_y + (rest + body_mid) + ((float(_G["body_curve"]) - 0.2 * roll) * mns) * tx2
        tip_h = max(body_mid + TIP_GAIN * float(f[43]) * fapu_mns, 0.0)  # tip above the body
        u2 = tx2 * (1.0 / tip_w**2)  # (across the tip, -1..1)^2
        bl = np.maximum(1.0 - u2, 0.0)
        top = body_top - tip_h * (bl * bl)
        # its outline is soft across as well as down: the edge ramp is measured perpendicular
        # to the outline (steep flanks of a raised tip get it across the columns)
        soft = float(_G["tongue_soft"]) / np.sqrt(1.0 + np.gradient(top) ** 2)
        # shaded as a rounded body: across the body and across the raised tip (a cylinder,
        # whose flanks and the body beside it, in its shadow, are darker), and a tip curled
        # back (retroflex: FAP 44 up, FAP 45 back) shows its darker underside
        tip_vis = min(tip_h / (0.15 * mns), 1.0)
        retro = min(max(-float(f[44]) / 100.0, 0.0), 1.0) * min(max(float(f[43]) / 200.0, 0), 1)
        t_x = jc["t_round"] * (1.0 - float(_G["retro_dark"]) * retro * np.minimum(4.0 * bl, 1.0))
        t_x *= 1.0 - (float(_G["tip_flank"]) * tip_vis) * np.minimum(u2, 1.0)
        a_side = jc["t_side"]
        # lit where it shows first (its top, or just under the upper teeth), darker lower down
        t_ref = np.maximum(top, ut_edge0)

        # the lips' wet inner surface: grows as they part, covers the top of the upper teeth
        # (protruded lips turn out: more of it shows)
        everted = float(_W["everted"]) * mns * min(protrusion / _L["protrusion_full"], 1.0)
        wu = np.minimum(float(_W["upper_max"]) * mns, float(_W["frac"]) * h_loc) + (0.3 + everted)
        wl = np.minimum(float(_W["lower_max"]) * mns, float(_W["frac"]) * h_loc) + (0.3 + everted)
        kd = float(_W["inward_dark"])

        # --- per pixel (2-D) ---
        dyu = ys - yu
        dyl = yl - ys
        e = ys - (yu + shadow_px)  # the shadow, fully dark down to shadow_px below the lip
        np.maximum(e, 0.0, out=e)
        e *= -1.0 / (_L["lip_shadow_len"] * mns)
        np.exp(e, out=e)
        e *= -lip_shadow
        e += 1.0
        light = e
        light *= light_x
        dist = np.minimum(dyu, dyl)
        np.minimum(dist, corner_dist, out=dist)
        np.maximum(dist, 0.0, out=dist)
        dist *= -1.0 / (_L["cavity_depth"] * mns)
        deep = np.exp(dist, out=dist)  # 1 at the lips ... 0 deep inside
        np.subtract(1.0, deep, out=deep)
        a_t = ys * soft - (top * soft - 0.5)
        _clip(a_t, 0.0, 1.0, out=a_t)
        a_t *= a_side
        t_lit = ys * (2.0 / mns) - t_ref * (2.0 / mns)  # depth under the lit top, 0.5 MNS0
        _clip(t_lit, 0.0, 1.0, out=t_lit)
        np.subtract(1.0, t_lit, out=t_lit)
        t_lit *= t_x
        k_rim = soft * (1.0 / (float(_G["tongue_soft"]) * float(_G["tongue_rim"]) * mns))
        rim = ys * k_rim - (top * k_rim - 0.3)
        _clip(rim, 0.0, 1.0, out=rim)  # its outline darker: the surface turning away
        t_lit *= rim
        # (elements wholly outside this box are skipped: exactly zero there)
        lt_edge = lt_top + corner - 0.5
        if float(ys[-1, 0]) > float(lt_edge.min()):
            a_lt = np.minimum(ys - lt_edge, (lt_top + (LOWER_TEETH_HEIGHT * mns + 0.5)) - ys)
            _clip(a_lt, 0.0, 1.0, out=a_lt)
            a_lt *= side_l
        else:
            a_lt = None
        a_wu = wu - dyu
        _clip(a_wu, 0.0, 1.0, out=a_wu)
        a_wl = wl - dyl
        _clip(a_wl, 0.0, 1.0, out=a_wl)
        wet_u = dyu * (1.0 / wu)  # 0 at the lip's edge, 1 where it turns inward: darker
        _clip(wet_u, 0.0, 1.0, out=wet_u)
        wet_u *= -kd
        wet_u += 1.0
        wet_l = dyl * (1.0 / wl)
        _clip(wet_l, 0.0, 1.0, out=wet_l)
        wet_l *= -kd
        wet_l += 1.0

        # Back to front (cavity, tongue, lower teeth, gum, upper teeth through whose edge the
        # cavity and tongue show, lower then upper inner lip), each an alpha over what is
        # behind. Every element's colour is a scalar field times one fixed colour (lit part +
        # warm bounce in its shadow), so the picture is a weighted sum of the palette: the
        # visibilities are composed front to back on scalar fields, then one matrix product.
        k_lips = 1.0 - a_wu
        w_x = k_lips * (1.0 - a_wl)  # what the inner lips leave visible
        w_own = w_x * self._ut_own[rs, cs]
        gum = float(ys[0, 0]) < self._gum_bottom
        w_b = w_x * self._back[rs, cs]
        if a_lt is not None:
            w_lt = w_x * self._rest[rs, cs]
            w_lt *= a_lt
            w_b -= w_lt  # cavity + tongue, seen directly or through the edge
        w_tg = w_b * a_t
        w_cav = w_b - w_tg
        wts = np.empty((len(_PALETTE_KEYS),) + light.shape, dtype=np.float32)
        np.multiply(w_cav, deep, out=wts[1])
        np.subtract(w_cav, wts[1], out=wts[0])
        lit_tg = w_tg * light
        np.multiply(lit_tg, t_lit, out=wts[3])
        np.subtract(lit_tg, wts[3], out=wts[2])
        teeth = w_x * self._ut_lit[rs, cs]
        lit_sum = w_own + w_tg
        if a_lt is not None:
            teeth += w_lt * lt_lit
            lit_sum += w_lt
        np.multiply(teeth, light, out=wts[4])
        if gum:
            w_gum = w_x * self._gum[rs, cs]
            np.multiply(w_gum, light, out=wts[5])
            lit_sum += w_gum
        else:
            wts[5] = 0.0
        np.multiply(lit_sum, 1.0 - light, out=wts[6])  # shadows are warm
        a_wu *= wet_u
        a_wl *= wet_l
        a_wl *= k_lips
        np.add(a_wu, a_wl, out=wts[7])
        pal = self._palette_t if sky == 1.0 else self._tube_palette(sky)
        planes = (pal @ wts.reshape(wts.shape[0], -1)).reshape((3,) + light.shape)
        rgb = cv2.merge((planes[0], planes[1], planes[2]))
        if layers is not None:
            layers.update(
                tongue=a_t, lower_teeth=np.zeros_like(a_t) if a_lt is None else a_lt,
                gum=self._a_gum[rs, cs],
                upper_teeth=self._a_ut[rs, cs], inner_upper=np.clip(wu - dyu, 0, 1),
                inner_lower=np.clip(wl - dyl, 0, 1), deep=deep, light=light,
                translucent=self._tr[rs, cs],
            )  # fmt: skip
        return rgb
