"""The mouth interior drawn inside the lips' opening (paper section 3).

A fixed model in the opening between the deformed inner upper and inner lower lip contours: a
cavity that darkens away from the lips, the tongue riding on the jaw (tip and body follow FAPs 44,
45, 46, 47), the lower teeth moving with the jaw (FAP 3 displacement, FAP 15 sideways), the upper
teeth and gum fixed to the skull (hanging from the *neutral* upper inner lip line), and in front
of everything the lips' wet inner surface, which covers the top of the upper teeth and the bottom
of the lower ones as the lips part.

Light is the photo's: the teeth are the sclera's colour (sampled in the eye contours when the
face is loaded, :func:`face_colors`) times the enamel's albedo and tint, dimmed by the mouth's
aperture, the upper lip's shadow, the arch turning away and lip protrusion; the inner lip is the
photo's lip colour, darker and wetter. Teeth are shaded one by one (a smooth convex profile and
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


def _clip(a, lo, hi):
    """``np.clip`` without its per-call overhead (this runs ~60 times per frame)."""
    return np.minimum(np.maximum(a, lo), hi)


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


def _closed(face: Face, upper: str, lower: str) -> np.ndarray | None:
    c = face.contours
    if upper not in c or lower not in c or len(c[upper]) < 3 or len(c[lower]) < 3:
        return None
    v = np.asarray(face.vertices, dtype=np.float64)
    return np.concatenate([v[list(c[upper])], v[list(c[lower])][::-1]])


def face_colors(face: Face) -> dict[str, list[float]]:
    """The photo's own eye-white and lip colours, which light the mouth interior.

    ``sclera``: inside both eye contours (eroded by 1 px off the lashes), the pixels of low
    saturation (not iris, skin or lashes) in the top tenth of luma; the brighter eye wins (the
    lit side of the face). ``lip``: the median of the upper and lower vermilion (between the
    inner and outer lip contours). The data table's defaults stand in for a face without those
    contours or with too few such pixels.

    Returns
    -------
    dict
        ``{"sclera": [r, g, b], "lip": [r, g, b]}``, floats 0..255.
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
    doc["colors"]["teeth"] = [round(float(x), 2) for x in _teeth_rgb(doc["face"]["sclera"])]
    lips = find_inner_lips(face)
    if lips is not None:  # the renderer's own inner-lip chains (vertex indices, by neutral x)
        doc["upper"] = [int(i) for i in lips.upper]
        doc["lower"] = [int(i) for i in lips.lower]
    return doc


class MouthModel:
    """Draws the mouth interior of one face at one output resolution.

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
        self.teeth_rgb = _teeth_rgb(sclera)
        self.inner_lip_rgb = (lip * np.asarray(_W["gain"], dtype=np.float32)).astype(np.float32)
        #: the colours the interior is a per-pixel weighted sum of (order: _PALETTE_KEYS)
        self._palette = np.stack(
            [_C["cavity_edge"], _C["cavity_deep"], _C["tongue_dark"], _C["tongue"],
             self.teeth_rgb, _C["gum"], _C["shadow"], self.inner_lip_rgb]
        ).astype(np.float32)  # fmt: skip
        bounds = np.asarray(TOOTH_BOUNDARIES, dtype=np.float64) * self.mw
        self._tooth_at = (bounds, np.arange(bounds.size, dtype=np.float64))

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
        up = vertices[self.lips.upper]
        lo = vertices[self.lips.lower]
        if opening_area(up, lo) < MIN_OPENING_PX2:
            return False  # closed (or pressed) lips: no cavity, not even a line
        h_img, w_img = out.shape[:2]
        x0 = max(int(np.floor(min(up[:, 0].min(), lo[:, 0].min()))), 0)
        x1 = min(int(np.ceil(max(up[:, 0].max(), lo[:, 0].max()))) + 1, w_img)
        y0 = max(int(np.floor(min(up[:, 1].min(), lo[:, 1].min()))) - 1, 0)
        y1 = min(int(np.ceil(max(up[:, 1].max(), lo[:, 1].max()))) + 2, h_img)
        if x1 - x0 < 2 or y1 - y0 < 2:
            return False
        # the contours sampled at 4 sub-columns per pixel: exact vertical coverage in each,
        # averaged, anti-aliases steep edges (the corners) as well as flat ones
        xs = np.arange(x0, x1, dtype=np.float64)
        xsub = (xs[:, None] + _SUBCOLUMNS).ravel()
        yu_s = np.interp(xsub, _monotone(up[:, 0]), up[:, 1])
        yl_s = np.interp(xsub, _monotone(lo[:, 0]), lo[:, 1])
        # a neutral mesh may keep a hairline gap between the lips: only opening beyond it counts
        gap_n = np.maximum(
            np.interp(xsub, self._nl_x, self._nl_y) - np.interp(xsub, self._nu_x, self._nu_y), 0.0
        )
        yl_s = yl_s - gap_n
        if float((yl_s - yu_s).max()) <= 0.02:
            return False
        ys = np.arange(y0, y1, dtype=np.float32)[:, None]
        yu_s32, yl_s32 = yu_s.astype(np.float32), yl_s.astype(np.float32)
        cov = _clip(np.minimum(ys + 0.5, yl_s32) - np.maximum(ys - 0.5, yu_s32), 0.0, 1.0)
        cov = cov.reshape(cov.shape[0], -1, _SUBCOLUMNS.size).mean(axis=2)
        if not cov.any():
            return False
        xs32 = xs.astype(np.float32)
        yu32 = yu_s32.reshape(-1, _SUBCOLUMNS.size).mean(axis=1)
        yl32 = yl_s32.reshape(-1, _SUBCOLUMNS.size).mean(axis=1)
        rgb = self.shade(xs32, ys, yu32, yl32, fap_values)  # (h, w, 3)
        region = out[y0:y1, x0:x1]
        c = cov[..., None]
        layer = rgb * c + region * (1.0 - c)
        np.copyto(region, _clip(layer + 0.5, 0, 255).astype(np.uint8))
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
            Pixel columns (output px).
        ys : ndarray, float32, shape (h, 1)
            Pixel rows.
        yu, yl : ndarray, float32, shape (w,)
            The inner upper and lower lip's y in each column.
        f : ndarray, shape (68,)
            FAP values.
        """
        mns, mw = self.mns, self.mw
        fapu_mns, fapu_mw = mns / 1024.0, mw / 1024.0
        jaw_dy = max(float(f[2]), 0.0) * fapu_mns  # FAP 3 open_jaw, down
        jaw_dx = -float(f[14]) * fapu_mw  # FAP 15 shift_jaw, positive to the face's right (-x)
        open_h = max(float(np.max(yl - yu)), 0.0)
        protrusion = max(float(f[15]), 0.0) + max(float(f[16]), 0.0)  # FAPs 16, 17 forward
        exposure = min(max(_L["base"] + _L["per_opening"] * open_h / mns, _L["base"]), _L["max"])
        exposure *= 1.0 - _L["protrusion_drop"] * min(protrusion / _L["protrusion_full"], 1.0)

        line_y = np.interp(xs, self._nu_x, self._nu_y).astype(np.float32)  # skull reference
        cx = self.center_x
        dx = xs - cx
        ux = _clip(dx / (UPPER_TEETH_HALF_WIDTH * mw), -1.5, 1.5)
        lx = _clip((dx - jaw_dx) / (LOWER_TEETH_HALF_WIDTH * mw), -1.5, 1.5)
        h_loc = np.maximum(yl - yu, 0.0)  # the local opening of each column

        # light on everything behind the lips: aperture, the upper lip's shadow, dark corners
        half_span = max(0.5 * float(xs[-1] - xs[0]), 1.0)
        ox = (xs - 0.5 * float(xs[0] + xs[-1])) / half_span
        light = (
            exposure
            * (
                1.0
                - _L["lip_shadow"]
                * np.exp(-np.maximum(ys - yu, 0.0) / (_L["lip_shadow_len"] * mns))
            )
            * (1.0 - _L["corner_dark"] * np.minimum(np.abs(ox), 1.0) ** 3)
        )

        # cavity: the deep colour away from the lips and the corners (wider: darker)
        dist = np.minimum(
            np.minimum(ys - yu, yl - ys), _L["corner_depth"] * half_span * (1.0 - np.abs(ox))
        )
        deep = 1.0 - np.exp(-np.maximum(dist, 0.0) / (_L["cavity_depth"] * mns))

        # tongue: rides on the jaw; its tip (narrow) rises with FAP 44 behind the upper teeth,
        # its body (wide) with FAP 46; seen from the front, the higher of the two outlines
        lt_top = line_y + (UPPER_TEETH_EDGE - TEETH_OVERLAP) * mns + jaw_dy + 0.10 * mns * lx**2
        rest_y = (
            line_y
            + (UPPER_TEETH_EDGE - TEETH_OVERLAP + float(_G["tongue_rest"])) * mns
            + float(_G["tongue_jaw"]) * jaw_dy
        )
        tx = (dx - jaw_dx) / (TONGUE_HALF_WIDTH * mw)
        thrust = min(max(float(f[44]) / 600.0, -1.0), 1.0)  # FAP 45 forward
        roll = float(f[46]) / 512.0  # FAP 47 (AU; 512 is a clear U)
        tip_w = float(_G["tip_half_width"]) / TONGUE_HALF_WIDTH * (1.0 + 0.25 * thrust)
        tip_top = rest_y - TIP_GAIN * float(f[43]) * fapu_mns + 0.45 * mns * (tx / tip_w) ** 2
        body_top = (
            rest_y
            + float(_G["body_drop"]) * mns
            - BODY_GAIN * float(f[45]) * fapu_mns
            + (0.28 - 0.2 * roll) * mns * tx**2
        )
        top = np.minimum(tip_top, body_top)
        a_t = _clip((ys - top) * 0.7 + 0.5, 0.0, 1.0) * _clip((1.0 - np.abs(tx)) * 6.0, 0.0, 1.0)
        # lit where it shows first (its top, or the tip's front just under the upper teeth),
        # darker lower down
        ut_edge0 = line_y + UPPER_TEETH_EDGE * mns * (
            1.0 - float(_G["arch"]) * np.minimum(ux**2, 1.0)
        )
        depth = _clip((ys - np.maximum(top, ut_edge0)) / (0.5 * mns), 0.0, 1.0)
        # rounded across (the tip's sides and the body's turn away) and in the upper teeth's
        # shadow right under their edge
        t_side = (1.0 - 0.5 * np.minimum(tx**2, 1.0)) * (
            1.0 - 0.35 * np.minimum((tx / tip_w) ** 2, 1.0)
        )
        t_shadow = 1.0 - 0.3 * np.exp(-np.maximum(ys - ut_edge0, 0.0) / (0.06 * mns))
        t_lit = (1.0 - depth) * t_side * t_shadow

        # teeth: one by one along the arch, convex (darker at their sides, smoothly)
        bounds, idx = self._tooth_at
        tooth = np.interp(np.abs(dx), bounds, idx)
        ring = 0.5 + 0.5 * np.cos(2.0 * np.pi * tooth)  # 1 between two teeth, 0 mid-tooth
        shade = 1.0 - float(_T["tooth_shade"]) * ring
        corner = ring**4 * float(_T["notch"]) * mns  # rounded biting corners

        # lower teeth: with the jaw
        lt_bot = lt_top + LOWER_TEETH_HEIGHT * mns
        a_lt = (
            _clip(ys - (lt_top + corner) + 0.5, 0.0, 1.0)
            * _clip(lt_bot - ys + 0.5, 0.0, 1.0)
            * _clip((1.0 - np.abs(lx)) * 4.0, 0.0, 1.0)
        )
        lt_lit = (
            float(_T["lower_gain"])
            * shade
            * (1.0 - float(_T["side_dark"]) * np.minimum(lx**2, 1.0))
        )

        # gum and upper teeth: fixed to the skull; the biting edge rises at the arch's sides
        ut_top = line_y + UPPER_TEETH_TOP * mns
        ut_edge = ut_edge0 - corner
        side_u = _clip((1.0 - np.abs(ux)) * 4.0, 0.0, 1.0)
        a_gum = _clip(ut_top - ys + 0.5, 0.0, 1.0) * side_u
        a_ut = _clip(ys - ut_top + 0.5, 0.0, 1.0) * _clip(ut_edge - ys + 0.5, 0.0, 1.0) * side_u
        ut_lit = shade * (1.0 - float(_T["side_dark"]) * np.minimum(ux**2, 1.0))
        # the incisal edge is translucent: the cavity or the tongue behind shows through
        tr = float(_T["translucency"]) * _clip(
            1.0 - (ut_edge - ys) / (float(_T["translucent_len"]) * mns), 0.0, 1.0
        )

        # the lips' wet inner surface: grows as they part, covers the top of the upper teeth
        wu = np.minimum(float(_W["upper_max"]) * mns, float(_W["frac"]) * h_loc) + 0.3
        wl = np.minimum(float(_W["lower_max"]) * mns, float(_W["frac"]) * h_loc) + 0.3
        su = (ys - yu) / wu  # 0 at the lip's edge, 1 where it turns inward
        sl = (yl - ys) / wl
        a_wu = _clip((1.0 - su) * wu, 0.0, 1.0)
        a_wl = _clip((1.0 - sl) * wl, 0.0, 1.0)
        gloss = float(_W["gloss"])
        wet_u = (
            1.0
            - float(_W["inward_dark"]) * _clip(su, 0.0, 1.0)
            + gloss * np.exp(-(((su - 0.3) / 0.25) ** 2))
        )
        wet_l = (
            1.0
            - float(_W["inward_dark"]) * _clip(sl, 0.0, 1.0)
            + gloss * np.exp(-(((sl - 0.35) / 0.25) ** 2))
        )

        # Painted back to front (cavity, tongue, lower teeth, gum, upper teeth through whose
        # edge the cavity and tongue show, lower then upper inner lip), each an alpha over what
        # is behind. Every element's colour is a scalar field times one fixed colour (lit
        # part + warm bounce in its shadow), so the picture is a weighted sum of the palette:
        # the visibilities are composed front to back on scalar fields, then one matrix product.
        k_lips = 1.0 - a_wu
        w_x = k_lips * (1.0 - a_wl)  # what the inner lips leave visible
        w_ut = w_x * a_ut
        w_y = w_x - w_ut
        w_gum = w_y * a_gum
        w_rest = w_y - w_gum
        w_lt = w_rest * a_lt
        w_ut_tr = w_ut * tr
        w_ut_own = w_ut - w_ut_tr
        w_b = w_ut_tr + (w_rest - w_lt)  # cavity + tongue, seen directly or through the edge
        w_tg = w_b * a_t
        w_cav = w_b - w_tg
        wts = np.empty(light.shape + (len(_PALETTE_KEYS),), dtype=np.float32)
        wts[..., 0] = w_cav * (1.0 - deep)
        wts[..., 1] = w_cav * deep
        lit_tg = w_tg * light
        wts[..., 2] = lit_tg * (1.0 - t_lit)
        wts[..., 3] = lit_tg * t_lit
        wts[..., 4] = light * (w_ut_own * ut_lit + w_lt * lt_lit)
        wts[..., 5] = w_gum * light
        wts[..., 6] = (w_ut_own + w_lt + w_gum + w_tg) * (1.0 - light)  # shadows are warm
        wts[..., 7] = a_wu * wet_u + k_lips * a_wl * wet_l
        rgb = (wts.reshape(-1, wts.shape[-1]) @ self._palette).reshape(light.shape + (3,))
        if layers is not None:
            layers.update(
                tongue=a_t, lower_teeth=a_lt, gum=a_gum, upper_teeth=a_ut, inner_upper=a_wu,
                inner_lower=a_wl, deep=deep, light=light, translucent=tr,
            )  # fmt: skip
        return rgb
