"""The mouth interior drawn inside the lips' opening (paper section 3).

A fixed model in the opening between the deformed inner upper and inner lower lip contours: a dark
cavity, the upper teeth fixed to the skull (a band hanging from the *neutral* upper inner lip line),
the lower teeth moving with the jaw (FAP 3 displacement, FAP 15 sideways), a tongue riding on the
jaw whose tip and body follow FAPs 44 (tip up), 45 (tip forward), 46 (body up) and 47 (roll), all
lit by a brightness that rises with the opening and falls with lip protrusion (FAPs 16/17).

Everything is clipped to the opening, with an exact per-column vertical coverage as anti-aliasing:
nothing is drawn outside the lips and nothing at all when the lips touch. The layer is computed
on the opening's bounding box only (a few thousand pixels) with numpy.

All lengths below are in units of the face's MNS0 or MW0 (mouth-nose separation, mouth width), so
the model scales with the face and the output size.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ttvs import resources
from ttvs.types import Face

log = logging.getLogger(__name__)

__all__ = ["MouthModel", "InnerLips", "find_inner_lips", "opening_area"]

# The model's numbers (colours, dental geometry, light) and their provenance: data/render/mouth.toml
_P = resources.load_toml("render/mouth.toml")
_C = {k: np.array(v, dtype=np.float32) for k, v in _P["colors"].items()}
_G = _P["geometry"]
_L = _P["light"]
_CAVITY_DEEP, _CAVITY_EDGE, _TEETH = _C["cavity_deep"], _C["cavity_edge"], _C["teeth"]
_GUM, _TONGUE, _TONGUE_DARK, _SHADOW = _C["gum"], _C["tongue"], _C["tongue_dark"], _C["shadow"]
#: the colours the interior is a per-pixel weighted sum of (see ``MouthModel._weights``)
_PALETTE = np.stack(
    [_CAVITY_DEEP, _CAVITY_EDGE, _TONGUE_DARK, _TONGUE, _TEETH, _GUM, _TEETH, _SHADOW]
).astype(np.float32)

# geometry, in MNS0 (vertical) and MW0 (horizontal) of the face
UPPER_TEETH_TOP = float(_G["upper_teeth_top"])
UPPER_TEETH_EDGE = float(_G["upper_teeth_edge"])
TEETH_OVERLAP = float(_G["teeth_overlap"])
LOWER_TEETH_HEIGHT = float(_G["lower_teeth_height"])
UPPER_TEETH_HALF_WIDTH = float(_G["upper_teeth_half_width"])
LOWER_TEETH_HALF_WIDTH = float(_G["lower_teeth_half_width"])
TOOTH_BOUNDARIES = tuple(float(x) for x in _G["tooth_boundaries"])
TONGUE_HALF_WIDTH = float(_G["tongue_half_width"])
DORSUM_REST = float(_G["dorsum_rest"])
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
    """``np.clip`` without its per-call overhead (this runs ~40 times per frame)."""
    return np.minimum(np.maximum(a, lo), hi)


def _monotone(x: np.ndarray) -> np.ndarray:
    return np.maximum.accumulate(x)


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
    """

    def __init__(self, lips: InnerLips, neutral: np.ndarray, mns_px: float, mw_px: float) -> None:
        self.lips = lips
        self.mns = float(mns_px)
        self.mw = float(mw_px)
        up = neutral[lips.upper]
        lo = neutral[lips.lower]
        self._nu_x, self._nu_y = _monotone(up[:, 0]), up[:, 1].copy()
        self._nl_x, self._nl_y = _monotone(lo[:, 0]), lo[:, 1].copy()
        self.center_x = 0.5 * (up[0, 0] + up[-1, 0])  # the skull's midline at the mouth
        # the dark lines between teeth, tabulated once over the mouth's width at 1/4 px
        half = 0.6 * self.mw + 4.0
        self._gap_dx = np.arange(-half, half, 0.25)
        self._gap_upper = self._gaps(self._gap_dx, 1.0).astype(np.float32)
        self._gap_lower = self._gaps(self._gap_dx, 0.8).astype(np.float32)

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
        weights = self._weights(xs32, ys, yu32, yl32, fap_values)  # (h, w, K)
        weights *= cov[..., None]
        region = out[y0:y1, x0:x1]
        h, w = cov.shape
        layer = (weights.reshape(-1, weights.shape[-1]) @ _PALETTE).reshape(h, w, 3)
        layer += region * (1.0 - cov)[..., None]
        np.copyto(region, _clip(layer + 0.5, 0, 255).astype(np.uint8))
        return True

    def _weights(
        self,
        xs: np.ndarray,
        ys: np.ndarray,
        yu: np.ndarray,
        yl: np.ndarray,
        f: np.ndarray,
    ) -> np.ndarray:
        """Per-pixel weights ``(len(ys), len(xs), K)`` of the colours of :data:`_PALETTE`.

        The interior is painted back to front (cavity, tongue, lower teeth, gum, upper teeth),
        each element an alpha over what is behind, then lit; the result is a weighted sum of a few
        fixed colours, evaluated as one small matrix product.
        """
        mns, mw = self.mns, self.mw
        fapu_mns, fapu_mw = mns / 1024.0, mw / 1024.0
        jaw_dy = max(float(f[2]), 0.0) * fapu_mns  # FAP 3 open_jaw, down
        jaw_dx = -float(f[14]) * fapu_mw  # FAP 15 shift_jaw, positive to the face's right (-x)
        open_h = float(np.max(yl - yu))
        protrusion = max(float(f[15]), 0.0) + max(float(f[16]), 0.0)  # FAPs 16, 17 forward
        brightness = float(
            _clip(_L["base"] + _L["per_opening"] * open_h / mns, _L["base"], _L["max"])
            * (1.0 - _L["protrusion_drop"] * _clip(protrusion / _L["protrusion_full"], 0.0, 1.0))
        )

        line_y = np.interp(xs, self._nu_x, self._nu_y).astype(np.float32)  # skull reference
        cx = self.center_x
        ux = _clip((xs - cx) / (UPPER_TEETH_HALF_WIDTH * mw), -1.5, 1.5)
        lx = _clip((xs - cx - jaw_dx) / (LOWER_TEETH_HALF_WIDTH * mw), -1.5, 1.5)
        mid_y = 0.5 * (yu + yl)
        half_h = np.maximum(0.5 * (yl - yu), 0.5)

        # cavity: dark at the back and middle, redder toward the lips and the corners
        span_x = max(float(xs[-1] - xs[0]) * 0.5, 1.0)
        ox = (xs - 0.5 * (xs[0] + xs[-1])) / span_x
        r2 = ox**2 + ((ys - mid_y) / (half_h + 0.25 * mns)) ** 2
        t_cav = np.minimum(r2, 1.0) ** 0.7

        # tongue: rides on the jaw; at rest its tip touches where the teeth meet. Seen from the
        # front, its outline is the higher of the body's wide dome and the tip's narrow one.
        rest_y = line_y + (UPPER_TEETH_EDGE - 0.5 * TEETH_OVERLAP) * mns + jaw_dy
        tip_y = rest_y - TIP_GAIN * float(f[43]) * fapu_mns  # FAP 44 up
        # the dorsum, seen behind the tip, rises above the teeth line when the jaw is closed
        body_y = rest_y - DORSUM_REST * mns - BODY_GAIN * float(f[45]) * fapu_mns  # FAP 46 up
        thrust = float(_clip(float(f[44]) / 600.0, -1.0, 1.0))  # FAP 45 forward (MW)
        roll = float(f[46]) / 512.0  # FAP 47 (AU; 512 is a clear U)
        tx = (xs - cx - jaw_dx) / (TONGUE_HALF_WIDTH * mw)
        tip_w = 0.40 + 0.12 * thrust
        body_top = body_y + (0.28 - 0.2 * roll) * mns * tx**2
        tip_top = tip_y + 0.45 * mns * (tx / tip_w) ** 2
        top = np.minimum(body_top, tip_top)
        side = _clip((1.0 - np.abs(tx)) * 6.0, 0.0, 1.0)
        a_t = _clip((ys - top) * 0.6 + 0.5, 0.0, 1.0) * side  # a soft, rounded edge
        depth = _clip((ys - top) / (0.5 * mns), 0.0, 1.0)  # lit on top, darker lower down
        t_light = (1.0 - 0.65 * depth) * (1.0 - 0.5 * np.minimum(tx**2, 1.0)) * (1.0 + 0.1 * thrust)

        # lower teeth: move with the jaw; their edge dips a little toward the sides
        lt_top = line_y + (UPPER_TEETH_EDGE - TEETH_OVERLAP) * mns + jaw_dy + 0.10 * mns * lx**2
        lt_bot = lt_top + LOWER_TEETH_HEIGHT * mns
        a_lt = (
            _clip(ys - lt_top + 0.5, 0.0, 1.0)
            * _clip(lt_bot - ys + 0.5, 0.0, 1.0)
            * _clip((1.0 - np.abs(lx)) * 4.0, 0.0, 1.0)
        )
        shade_lt = (
            0.72
            * (1.0 - 0.7 * np.minimum(lx**2, 1.0))
            * np.interp(xs - cx - jaw_dx, self._gap_dx, self._gap_lower)
        )

        # upper teeth: fixed to the skull, from the gum line to the biting edge (which curves up
        # at the sides, where the arch turns away), gum above
        ut_top = line_y + UPPER_TEETH_TOP * mns
        ut_edge = line_y + UPPER_TEETH_EDGE * mns * (1.0 - 0.35 * np.minimum(ux**2, 1.0))
        side_u = _clip((1.0 - np.abs(ux)) * 4.0, 0.0, 1.0)
        a_gum = _clip(ut_top - ys + 0.5, 0.0, 1.0) * side_u
        a_ut = _clip(ys - ut_top + 0.5, 0.0, 1.0) * _clip(ut_edge - ys + 0.5, 0.0, 1.0) * side_u
        edge_d = _clip((ut_edge - ys) / (0.12 * mns), 0.0, 1.0)  # translucent, greyer edge
        shade_ut = (1.0 - 0.7 * np.minimum(ux**2, 1.0)) * np.interp(
            xs - cx, self._gap_dx, self._gap_upper
        )

        # light: the upper lip shades the top of the opening, the corners are in shadow
        light = (
            brightness
            * (1.0 - 0.5 * np.exp(-np.maximum(ys - yu, 0.0) / (0.10 * mns)))
            * (1.0 - 0.25 * np.exp(-np.maximum(yl - ys, 0.0) / (0.08 * mns)))
            * (1.0 - 0.6 * np.minimum(np.abs(ox), 1.0) ** 3)
        )
        # back to front: each element's visibility is its alpha times what covers it
        v_ut = a_ut
        v_gum = a_gum * (1.0 - a_ut)
        v_lt = a_lt * (1.0 - v_ut - v_gum)
        v_t = a_t * (1.0 - v_ut - v_gum - v_lt)
        v_cav = 1.0 - v_ut - v_gum - v_lt - v_t
        wts = np.empty(ys.shape[:1] + xs.shape + (len(_PALETTE),), dtype=np.float32)
        wts[..., 0] = v_cav * (1.0 - t_cav) * light
        wts[..., 1] = v_cav * t_cav * light
        wts[..., 2] = v_t * (1.0 - t_light) * light
        wts[..., 3] = v_t * t_light * light
        wts[..., 4] = v_lt * shade_lt * light
        wts[..., 5] = v_gum * light
        wts[..., 6] = v_ut * (shade_ut * (0.85 + 0.15 * edge_d)) * light
        wts[..., 7] = (1.0 - light) * (1.0 - v_cav)  # shadows are warm, not grey
        return wts

    def _gaps(self, dx: np.ndarray, scale: float) -> np.ndarray:
        """Dark lines between teeth, shape (len(dx),): 1 on a tooth, darker at a boundary."""
        g = np.ones_like(dx)
        w = max(0.010 * self.mw, 0.5)
        for b in TOOTH_BOUNDARIES:
            for s in (-1.0, 1.0) if b else (1.0,):
                g *= 1.0 - 0.16 * np.exp(-(((dx - s * b * scale * self.mw) / w) ** 2))
        return g
