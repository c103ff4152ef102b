"""FAP vector -> mesh vertex positions, linear: ``neutral + M @ values``.

``M`` is a sparse ``(2V, 68)`` matrix (rows ``2i``, ``2i + 1`` = x, y of vertex ``i``; column ``j``
= FAP ``j + 1``; entries in pixels per FAP unit), built once per face from the rules in
``ttvs/data/faces/deform.toml``:

- each FAP moves its feature point by ``value x FAPU0 / 1024`` along its direction
  (``resources.fap_table()`` dx, dy) in the face's own axes (:attr:`Face.axes`, from the eye
  line): every rule below is evaluated on the mesh turned upright, and the displacements are
  turned back by the head's roll, so on a tilted photo the jaw opens along the face's vertical;
- the lip rings interpolate their contour's FAPs along the contour (linear hats between the
  corner, side and middle points), the mid ring follows inner and outer contour half each; the
  corners of all rings follow the mean of the inner and outer corner FAPs (2.4/8.3 and 2.5/8.4
  are only a few pixels apart: moved apart they would fold the lip);
- the jaw (chin, jaw line, skin under the chin) follows open_jaw with a raised-cosine falloff from
  2.1; the lower lip follows only its own FAPs (5, 10, 11, 52, 57, 58), never FAP 3 a second time;
  the skin ring between lower lip and chin blends both;
- cheeks follow the lip corners and the lower cheeks the jaw; eyelids close onto each other at
  1024 units of FAPs 19-22 (the upper lid's lash line and lash row slide down, the eye opening's
  own upper edge, ``eye_*_ball_upper``, stays: the lid skin covers a still eye); the forehead
  follows the brow FAPs with a smooth falloff toward the hairline (:func:`_forehead`); the rest
  of the static skull (nose, neck, margin, hair) never moves.

Every vertex only listens to FAPs of its own region, so the upper lip is never dragged by
lower-lip points nor the skull by the jaw. Depth FAPs act through visible cues (16/17 thicken and
narrow the lips, 14 lowers the chin a little). Nose (61-64), ear (65-68), head (48-50), tongue
(43-47) and pupil-size FAPs do not move the mesh (the tongue is the renderer's).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING, Any

import numpy as np

from ttvs import resources
from ttvs.face.mesh import LIP_RINGS, REGION_NAMES, REGIONS
from ttvs.types import N_FAPS, Face

if TYPE_CHECKING:  # SciPy is imported when a matrix is built (not for 'ttvs pinyin')
    import scipy.sparse as sp


@cache
def _rules() -> dict[str, Any]:
    return resources.load_toml("faces/deform.toml")


def raised_cosine(x: np.ndarray) -> np.ndarray:
    """``0.5 (1 + cos(pi x))`` for ``|x| < 1``, else 0: 1 at 0, smooth to 0 at 1.

    Examples
    --------
    >>> raised_cosine(np.array([0.0, 0.5, 1.0, 2.0])).round(3).tolist()
    [1.0, 0.5, 0.0, 0.0]
    """
    x = np.abs(np.asarray(x, dtype=np.float64))
    return np.where(x < 1.0, 0.5 * (1.0 + np.cos(np.pi * np.minimum(x, 1.0))), 0.0)


def _fap_units(face: Face) -> np.ndarray:
    """Pixels per FAP unit for each of the 68 FAPs (0 for FAPs without a unit)."""
    out = np.zeros(N_FAPS)
    for info in resources.fap_table():
        if info.unit in ("MNS", "MW", "ENS", "ES", "IRISD"):
            out[info.fap - 1] = face.fapu[info.unit + "0"] / 1024.0
        elif info.unit == "AU":
            out[info.fap - 1] = 1e-5  # radians per unit; times a radius where used
    return out


def _dirs() -> np.ndarray:
    """Image direction (dx, dy) of each FAP's positive value, shape (68, 2)."""
    return np.array([(i.dx, i.dy) for i in resources.fap_table()], dtype=np.float64)


class _Acc:
    """Accumulates W[v, axis, fap] (pixels per FAP unit)."""

    def __init__(self, face: Face) -> None:
        # The rules see the face in its own axes (the mesh turned about its centroid by the
        # head's roll), so "down", "sideways" and every profile along x follow the face, not the
        # photo; build_matrix turns the displacements back into image axes.
        v = np.asarray(face.vertices, dtype=np.float64)
        self.axes = face.axes
        self.v = (v - v.mean(axis=0)) @ self.axes + v.mean(axis=0)
        self.W = np.zeros((len(self.v), 2, N_FAPS))
        self.unit = _fap_units(face)
        self.dirs = _dirs()

    def along(self, fap: int, idx, weight, scale: float = 1.0) -> None:
        """Move vertices ``idx`` by ``weight`` x the FAP's own direction and unit."""
        d = self.dirs[fap - 1] * self.unit[fap - 1] * scale
        self.W[np.asarray(idx), :, fap - 1] += np.asarray(weight, dtype=np.float64)[..., None] * d

    def vector(self, fap: int, idx, vec) -> None:
        """Move vertices ``idx`` by ``vec`` (n, 2) pixels-per-unit-of-FAPU x the FAP's unit."""
        self.W[np.asarray(idx), :, fap - 1] += (
            np.asarray(vec, dtype=np.float64) * self.unit[fap - 1]
        )


def _hats(t: np.ndarray, knots: np.ndarray, kind: str = "linear") -> np.ndarray:
    """Interpolation weights (len(t), len(knots)) of values at ``knots``; rows sum to 1, >= 0.

    ``linear``: hat functions. ``round``: the same, but in the first and last interval (next to
    the lip corners) eased with ``sin(pi u / 2)``, so a contour leaves the corner steeply and the
    mouth opening gets rounded corners instead of a diamond; never overshoots. ``oval``: ``round``,
    and in the two middle intervals (side point -> midpoint) the midpoint's share rises along a
    quarter ellipse, ``sqrt(1 - (1 - u)^2)``, steep at the side point and flat at the midline: when
    the lips touch at the side points 2.6-2.9 (a rounded vowel) the opening between them is an
    oval instead of a rhombus; an open mouth (side points open too) gets a fuller, flatter middle.

    Examples
    --------
    >>> _hats(np.array([0.0, 0.125, 0.25]), np.array([0.0, 0.25, 0.5])).tolist()
    [[1.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.0, 1.0, 0.0]]
    >>> _hats(np.array([0.125]), np.array([0.0, 0.25, 0.5]), "round").round(3).tolist()
    [[0.293, 0.707, 0.0]]
    >>> k = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    >>> _hats(np.array([0.375, 0.625]), k, "oval").round(3)[:, 1:4].tolist()
    [[0.134, 0.866, 0.0], [0.0, 0.866, 0.134]]
    """
    t = np.asarray(t, dtype=np.float64)
    if kind in ("round", "oval"):
        # Warp t inside the end intervals, then interpolate linearly.
        t = t.copy()
        a, b = knots[0], knots[1]
        m = (t >= a) & (t < b)
        t[m] = a + (b - a) * np.sin(0.5 * np.pi * (t[m] - a) / (b - a))
        a, b = knots[-2], knots[-1]
        m = (t > a) & (t <= b)
        t[m] = b - (b - a) * np.sin(0.5 * np.pi * (b - t[m]) / (b - a))
        if kind == "oval" and len(knots) == 5:
            for a, b in ((knots[1], knots[2]), (knots[3], knots[2])):  # side point -> midpoint
                lo, hi = min(a, b), max(a, b)
                m = (t > lo) & (t < hi)
                u = np.abs(t[m] - a) / abs(b - a)
                t[m] = a + (b - a) * np.sqrt(np.clip(1.0 - (1.0 - u) ** 2, 0.0, 1.0))
    elif kind != "linear":
        raise ValueError(f"unknown lip interpolation {kind!r} (linear, round, oval)")
    eye = np.eye(len(knots))
    return np.stack([np.interp(t, knots, eye[k]) for k in range(len(knots))], axis=1)


def _lips(acc: _Acc, face: Face, cfg: dict[str, Any]) -> None:
    c = face.contours
    fp = face.feature_points
    knots = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    mw0 = face.fapu["MW0"]
    center_x = 0.5 * (acc.v[fp["2.4"], 0] + acc.v[fp["2.5"], 0])
    jaw_w = _jaw_weight(acc, face)
    done: set[int] = set()
    for ring in LIP_RINGS:
        for side in ("upper", "lower"):
            idx = np.asarray(c[f"lip_{ring}_{side}"])
            n = len(idx) - 1
            t = np.arange(n + 1) / n
            h = _hats(t, knots, cfg.get("interpolation", "linear"))
            stretch_w = np.stack([np.clip(1 - 2 * t, 0, 1), np.clip(2 * t - 1, 0, 1)], axis=1)
            if ring == "skin":
                g_in, g_out = 0.0, 1.0
                gv, gh = cfg["skin_vertical"], cfg["skin_horizontal"]
                if side == "lower":
                    gv = cfg["skin_lower_lip"]
            else:
                g_in, g_out = cfg[f"ring_{ring}"]
                gv = gh = 1.0
            # Corners are shared by several chains: count each vertex once.
            sel = np.array([i not in done for i in idx])
            done.update(int(i) for i in idx)
            # Mid-contour knots (t = 0.25, 0.5, 0.75): the ring's own mix of inner/outer FAPs.
            for gain, vert_faps in ((g_in, cfg[f"inner_{side}"]), (g_out, cfg[f"outer_{side}"])):
                for k in (1, 2, 3):
                    if gain:
                        acc.along(vert_faps[k], idx[sel], gain * gv * h[sel, k])
            # Corners (t = 0, 1) and the horizontal stretch: the inner and outer corners are a few
            # pixels apart, so every ring's corner follows the mean of the inner and outer corner
            # FAPs (as Xface models do with one vertex for 2.4 and 8.3); no ring crosses another.
            g_c = 0.5 * (g_in + g_out)
            gcv = gh if ring == "skin" else gv  # the skin ring follows the corners closely
            for vert_faps in (cfg[f"inner_{side}"], cfg[f"outer_{side}"]):
                for k in (0, 4):
                    acc.along(vert_faps[k], idx[sel], g_c * gcv * h[sel, k])
            for stretch in (cfg["inner_stretch"], cfg["outer_stretch"]):
                for k, fap in enumerate(stretch):
                    acc.along(fap, idx[sel], g_c * gh * stretch_w[sel, k])
            if ring == "skin" and side == "lower":
                acc.along(3, idx[sel], cfg["skin_lower_jaw"] * jaw_w[idx[sel]])
            # Protrusion cues: thicken (outer half of the lip moves away from the slit) and narrow.
            push = 17 if side == "upper" else 16
            away = -1.0 if side == "upper" else 1.0  # image y of "away from the slit"
            ring_share = {"inner": 0.0, "mid": 0.5, "outer": 1.0, "skin": 0.6}[ring]
            thick = cfg["push_thicken"] * ring_share * np.sin(np.pi * t)
            narrow = -cfg["push_narrow"] * (acc.v[idx, 0] - center_x) / (0.5 * mw0)
            vec = np.stack([narrow, away * thick], axis=1)
            corner = (t == 0) | (t == 1)
            share = np.where(corner, 0.5, 1.0)[:, None]  # corners: half from 16, half from 17
            acc.vector(push, idx[sel], (vec * share)[sel])
            if side == "upper":
                acc.vector(16, idx[corner & sel], 0.5 * vec[corner & sel])


def _jaw_weight(acc: _Acc, face: Face) -> np.ndarray:
    fp = face.feature_points
    chin = acc.v[fp["2.1"]]
    reach = 0.5 * (np.hypot(*(acc.v[fp["2.13"]] - chin)) + np.hypot(*(acc.v[fp["2.14"]] - chin)))
    radius = _rules()["jaw"]["jaw_radius"] * reach
    return raised_cosine(np.hypot(*(acc.v - chin).T) / radius)


def _jaw(acc: _Acc, face: Face, cfg: dict[str, Any]) -> None:
    regions = np.asarray(face.regions)
    fp = face.feature_points
    w = _jaw_weight(acc, face)
    jaw = np.flatnonzero(regions == REGIONS["jaw"])
    acc.along(3, jaw, w[jaw])
    acc.vector(14, jaw, np.stack([np.zeros(jaw.size), cfg["thrust_down"] * w[jaw]], axis=1))
    acc.along(15, jaw, w[jaw])
    p210 = acc.v[fp["2.10"]]
    acc.along(
        18,
        jaw,
        raised_cosine(np.hypot(*(acc.v[jaw] - p210).T) / (cfg["chin_radius"] * face.fapu["MW0"])),
    )
    # Lower cheeks ride with the jaw, ramping in below the mouth-corner level.
    cheek = np.flatnonzero(regions == REGIONS["cheek"])
    yc = 0.5 * (acc.v[fp["2.4"], 1] + acc.v[fp["2.5"], 1])
    mns0 = face.fapu["MNS0"]
    ramp = np.clip(
        (acc.v[cheek, 1] - (yc - cfg["ramp_start"] * mns0)) / (cfg["ramp_length"] * mns0), 0, 1
    )
    acc.along(3, cheek, cfg["cheek_gain"] * ramp * w[cheek])
    acc.along(15, cheek, cfg["cheek_gain"] * ramp * w[cheek])


def _idw(points: np.ndarray, ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse-square-distance shares (n, k) of control points, rows sum to 1; and min distance."""
    d2 = ((points[:, None, :] - ctrl[None, :, :]) ** 2).sum(-1)
    dmin = np.sqrt(d2.min(axis=1))
    with np.errstate(divide="ignore"):
        inv = 1.0 / d2
    exact = ~np.isfinite(inv)
    inv[exact.any(axis=1)] = exact[exact.any(axis=1)].astype(float)
    return inv / inv.sum(axis=1, keepdims=True), dmin


def _cheeks(acc: _Acc, face: Face, cfg: dict[str, Any], lips: dict[str, Any]) -> None:
    regions = np.asarray(face.regions)
    fp = face.feature_points
    mw0, es0, mns0 = face.fapu["MW0"], face.fapu["ES0"], face.fapu["MNS0"]
    cheek = np.flatnonzero(regions == REGIONS["cheek"])
    pc = acc.v[cheek]
    # Face's right corner: inner 2.5 (FAPs 7 h, 13 v), outer 8.4 (54, 60);
    # left: 2.4 (6, 12), 8.3 (53, 59).
    for inner_pt, outer_pt, faps in (
        ("2.5", "8.4", (7, 13, 54, 60)),
        ("2.4", "8.3", (6, 12, 53, 59)),
    ):
        corner = 0.5 * (acc.v[fp[inner_pt]] + acc.v[fp[outer_pt]])
        w = cfg["corner_gain"] * raised_cosine(
            np.hypot(*(pc - corner).T) / (cfg["corner_radius"] * mw0)
        )
        for fap in faps:
            acc.along(fap, cheek, 0.5 * w)
    for fap, label in ((39, "5.1"), (40, "5.2"), (41, "5.3"), (42, "5.4")):
        w = raised_cosine(np.hypot(*(pc - acc.v[fp[label]]).T) / (cfg["cheek_radius"] * es0))
        acc.along(fap, cheek, w)
    # Skin between nose and upper lip (upper_lip region, not on a lip ring).
    ring_v = {
        i for r in LIP_RINGS for s in ("upper", "lower") for i in face.contours[f"lip_{r}_{s}"]
    }
    ph = np.array(
        [i for i in np.flatnonzero(regions == REGIONS["upper_lip"]) if i not in ring_v],
        dtype=np.intp,
    )
    if ph.size:
        labels = ("8.4", "8.6", "8.1", "8.5", "8.3")
        ctrl = acc.v[[fp[k] for k in labels]]
        share, dmin = _idw(acc.v[ph], ctrl)
        att = cfg["philtrum_gain"] * raised_cosine(dmin / (cfg["philtrum_radius"] * mns0))
        for k, fap in enumerate(lips["outer_upper"]):
            acc.along(fap, ph, att * share[:, k])
        for fap, label in ((54, "8.4"), (53, "8.3")):
            w = cfg["philtrum_gain"] * raised_cosine(
                np.hypot(*(acc.v[ph] - acc.v[fp[label]]).T) / (cfg["corner_radius"] * mw0)
            )
            acc.along(fap, ph, w)


def _lid_profile(v: np.ndarray, chain: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pts = v[chain]
    order = np.argsort(pts[:, 0])
    return pts[order, 0], pts[order, 1]


def _eyes(acc: _Acc, face: Face, cfg: dict[str, Any]) -> None:
    c = face.contours
    irisd0 = face.fapu["IRISD0"]
    # Face's left eye: contours eye_l_*, FAPs 19 (upper), 21 (lower).
    # The eyeball's yaw/pitch (23-26) move no vertex: the renderer draws the iris disc turned
    # inside the opening (ttvs.render.eyes) instead of warping the eye's skin and sclera.
    for side, up_fap, lo_fap in (("l", 19, 21), ("r", 20, 22)):
        up = np.asarray(c[f"eye_{side}_upper"])
        lo = np.asarray(c[f"eye_{side}_lower"])
        ux, uy = _lid_profile(acc.v, up)
        lx, ly = _lid_profile(acc.v, lo)

        def gap_at(x: np.ndarray, lx=lx, ly=ly, ux=ux, uy=uy) -> np.ndarray:
            """Lid gap (px) at image x; NaN outside the eye."""
            lower = np.interp(x, lx, ly, left=np.nan, right=np.nan)
            return np.clip(lower - np.interp(x, ux, uy), 0, None)

        ui, li = up[1:-1], lo[1:-1]
        pupil = np.asarray(c[f"eye_{side}_pupil"])
        # With the eyeball's own upper edge (eye_*_ball_upper, never moved) the upper lid's skin
        # slides over a still eye: the lid and the lash row above it move, the pupil does not
        # follow the upper lid; only the lower lid's small share squeezes the opening, and the
        # pupil rises with it in proportion so that no triangle of the opening folds.
        ball = f"eye_{side}_ball_upper" in c
        lash = np.asarray(c.get(f"eye_{side}_lash", ()), dtype=np.intp)
        if lash.size and lash.size != ui.size:
            lash = np.zeros(0, dtype=np.intp)
        if len(up) == len(lo):
            # The fit puts both lids on shared columns through the pupil
            # (mesh.align_lid_columns): each lid vertex closes onto its partner across the eye
            # and meets it exactly at 1024, along the columns whatever their direction (on a
            # tilted head, its own vertical), so a blink folds no triangle.
            down = acc.v[li] - acc.v[ui]
            down[down[:, 1] < 0] = 0.0
            acc.vector(up_fap, ui, down * acc.dirs[up_fap - 1, 1] / irisd0)
            if lash.size:  # the lash row rides with the lid vertex below it
                acc.vector(up_fap, lash, down * acc.dirs[up_fap - 1, 1] / irisd0)
            # (the lower lid closes up toward its partner: ``down`` times the FAP's direction, up)
            acc.vector(lo_fap, li, down * acc.dirs[lo_fap - 1, 1] / irisd0)
            m = (len(up) - 1) // 2  # the pupil's column
            to_lo = acc.v[[lo[m]]] - acc.v[pupil]
            to_up = acc.v[[up[m]]] - acc.v[pupil]
            if not ball:
                acc.vector(
                    up_fap, pupil, to_lo * (to_lo[:, 1:] > 0) * acc.dirs[up_fap - 1, 1] / irisd0
                )
            acc.vector(
                lo_fap, pupil, -to_up * (to_up[:, 1:] < 0) * acc.dirs[lo_fap - 1, 1] / irisd0
            )
        else:  # lids without shared columns: straight down/up the face by the gap
            moving = np.concatenate([ui, lash])
            acc.along(up_fap, moving, np.nan_to_num(gap_at(acc.v[moving, 0])) / irisd0)
            acc.along(lo_fap, li, np.nan_to_num(gap_at(acc.v[li, 0])) / irisd0)
            px, py = acc.v[pupil, 0], acc.v[pupil, 1]
            if not ball:
                acc.along(up_fap, pupil, np.clip(np.interp(px, lx, ly) - py, 0, None) / irisd0)
            acc.along(lo_fap, pupil, np.clip(py - np.interp(px, ux, uy), 0, None) / irisd0)
        for ring, fap, gain in (
            ("above", up_fap, cfg["above_gain"]),
            ("below", lo_fap, cfg["below_gain"]),
        ):
            if f"eye_{side}_{ring}" not in c:
                continue
            ri = np.asarray(c[f"eye_{side}_{ring}"])
            acc.along(fap, ri, gain * np.nan_to_num(gap_at(acc.v[ri, 0])) / irisd0)


def _brows(acc: _Acc, face: Face, cfg: dict[str, Any]) -> None:
    c = face.contours
    fp = face.feature_points
    es0 = face.fapu["ES0"]
    for side, faps, labels, squeeze, inner in (
        ("l", (31, 33, 35), ("4.1", "4.3", "4.5"), 37, "4.1"),
        ("r", (32, 34, 36), ("4.2", "4.4", "4.6"), 38, "4.2"),
    ):
        key = f"brow_{side}"
        if key not in c or not all(k in fp for k in labels):
            continue
        idx = np.asarray(c[key])
        share, _ = _idw(acc.v[idx], acc.v[[fp[k] for k in labels]])
        for k, fap in enumerate(faps):
            acc.along(fap, idx, share[:, k])
        # The skin between the brow and the upper lid (the eye's "above" ring, at the lid's
        # crease) is pulled up with the brow by a share: the stretch of a raise is spread over
        # brow -> crease -> lid instead of all of it in the thin band under the brow, which
        # dragged the brow's hair down into a thick smear. (Above the brow the forehead's
        # triangles reach the hairline, which stays: the skin's rise fades linearly up to it.)
        above = c.get(f"eye_{side}_above")
        if above:
            ai = np.asarray(above)
            a_share, _ = _idw(acc.v[ai], acc.v[[fp[k] for k in labels]])
            for k, fap in enumerate(faps):
                acc.along(fap, ai, cfg["crease_gain"] * a_share[:, k])
        w = raised_cosine(
            np.hypot(*(acc.v[idx] - acc.v[fp[inner]]).T) / (cfg["squeeze_radius"] * es0)
        )
        acc.along(squeeze, idx, w)


def _forehead(acc: _Acc, face: Face, cfg: dict[str, Any]) -> np.ndarray:
    """Let the forehead skin above the brows follow a brow raise (FAPs 31-36), smoothly.

    The frontalis lifts the brows and the skin above them together; the scalp at the hairline
    anchors the skin (Lam et al. / Knize, forehead anatomy). A forehead vertex (static region,
    above the brows) moves by the brows' motion (inverse-distance shares of 4.1-4.6, both brows,
    so the midline takes their mean) times ``raised_cosine(h / (reach ES0))`` of its height ``h``
    above the brows' upper edge and a raised cosine of its distance beyond the brows' outer ends:
    the skin just above the brow moves with it as a unit (zero slope at the brow), and the lift
    fades to nothing toward the hairline without the crease that a still row of vertices made
    (the forehead's triangles used to take the whole raise, squeezed to 15-40 % of their area).

    Returns the forehead vertices (so that the static-region rule of :func:`build_matrix` spares
    them); their rows of ``acc.W`` are set here.
    """
    c, fp = face.contours, face.feature_points
    labels = ("4.1", "4.3", "4.5", "4.2", "4.4", "4.6")
    faps = (31, 33, 35, 32, 34, 36)
    if not all(f"brow_{s}" in c for s in ("l", "r")) or not all(k in fp for k in labels):
        return np.zeros(0, dtype=np.intp)
    es0 = face.fapu["ES0"]
    brow = np.asarray(list(c["brow_l"]) + list(c["brow_r"]), dtype=np.intp)
    bx, by = acc.v[brow, 0], acc.v[brow, 1]
    order = np.argsort(bx)
    # the brows' upper edge as a function of x: the highest brow vertex near each brow vertex
    near = np.abs(bx[:, None] - bx[None, :]) < cfg["edge_window"] * es0
    top = np.where(near, by[None, :], np.inf).min(axis=1)
    regions = np.asarray(face.regions)
    cand = np.flatnonzero(regions == REGIONS["static"])
    x, y = acc.v[cand, 0], acc.v[cand, 1]
    h = np.interp(x, bx[order], top[order]) - y
    beyond = np.clip(np.maximum(bx.min() - x, x - bx.max()), 0.0, None)
    w = (h > 0) * raised_cosine(h / (cfg["reach"] * es0))
    w = w * raised_cosine(beyond / (cfg["lateral"] * es0))
    keep = w > 1e-6
    idx, w = cand[keep], w[keep]
    if idx.size:
        share, _ = _idw(acc.v[idx], acc.v[[fp[k] for k in labels]])
        for k, fap in enumerate(faps):
            acc.along(fap, idx, w * share[:, k])
    return idx


def build_matrix(face: Face) -> sp.csr_matrix:
    """The sparse deformation matrix (2V, 68) of a face, pixels per FAP unit."""
    import scipy.sparse as sp

    rules = _rules()
    acc = _Acc(face)
    _lips(acc, face, rules["lips"])
    _jaw(acc, face, rules["jaw"])
    _cheeks(acc, face, rules["cheeks"], rules["lips"])
    _eyes(acc, face, rules["eyes"])
    _brows(acc, face, rules["brows"])
    # Static vertices never move, whatever a rule above computed for them; but the forehead's
    # follow the brows (the rule comes last and is the only one they listen to).
    acc.W[np.asarray(face.regions) == REGIONS["static"]] = 0.0
    _forehead(acc, face, rules["forehead"])
    # face axes -> image axes: a tilted head opens its jaw along its own vertical
    W = np.einsum("ij,vjf->vif", acc.axes, acc.W)
    W = W.reshape(2 * len(acc.v), N_FAPS)
    W[np.abs(W) < 1e-12] = 0.0
    return sp.csr_matrix(W)


@dataclass(frozen=True, eq=False)
class Deformer:
    """Deforms one face's mesh by FAP vectors: ``neutral + matrix @ values``.

    Attributes
    ----------
    matrix : scipy.sparse.csr_matrix, shape (2V, 68)
        Rows ``2i``, ``2i + 1`` = x, y of vertex ``i``; pixels per FAP unit.
    neutral : ndarray, float64, shape (V, 2)
        Neutral vertex positions, pixels.
    moving_vertices : ndarray of bool, shape (V,)
        Vertices that some FAP can move.
    face : Face
    """

    matrix: sp.csr_matrix
    neutral: np.ndarray
    moving_vertices: np.ndarray
    face: Face

    def __call__(self, values: np.ndarray) -> np.ndarray:
        """Vertex positions for FAP values.

        Parameters
        ----------
        values : ndarray, shape (68,) or (N, 68)
            FAP values in FAP units (column j = FAP j + 1).

        Returns
        -------
        ndarray, float64, shape (V, 2) or (N, V, 2)
        """
        vals = np.asarray(values, dtype=np.float64)
        if vals.shape[-1] != N_FAPS or vals.ndim not in (1, 2):
            raise ValueError(f"FAP values must have shape (68,) or (N, 68), got {vals.shape}")
        if vals.ndim == 1:
            return self.neutral + (self.matrix @ vals).reshape(-1, 2)
        disp = (self.matrix @ vals.T).T.reshape(len(vals), -1, 2)
        return self.neutral[None] + disp

    def to_dict(self) -> dict[str, Any]:
        """JSON-able description for the browser: mesh, sparse matrix (COO), labels, FAPU."""
        coo = self.matrix.tocoo()
        f = self.face
        return {
            "image_size": [int(f.image.shape[1]), int(f.image.shape[0])],
            "crop": [int(x) for x in f.crop],
            "vertices": np.round(self.neutral, 3).tolist(),
            "triangles": np.asarray(f.triangles).astype(int).tolist(),
            "matrix": {
                "shape": [int(s) for s in coo.shape],
                "row": coo.row.astype(int).tolist(),
                "col": coo.col.astype(int).tolist(),
                "data": np.round(coo.data, 6).tolist(),
                "layout": "row 2i = x of vertex i, 2i+1 = y; col j = FAP j+1; px per FAP unit",
            },
            "regions": np.asarray(f.regions).astype(int).tolist(),
            "region_names": list(REGION_NAMES),
            "feature_points": {k: int(v) for k, v in f.feature_points.items()},
            "fapu": {k: float(v) for k, v in f.fapu.items()},
            "contours": {k: [int(i) for i in v] for k, v in f.contours.items()},
            "landmarks": {k: np.round(np.asarray(v), 3).tolist() for k, v in f.landmarks.items()},
            "moving_vertices": np.flatnonzero(self.moving_vertices).astype(int).tolist(),
        }


def deformer(face: Face) -> Deformer:
    """Precompute the deformation of ``face`` (one sparse matrix)."""
    m = build_matrix(face)
    moving = np.abs(m).sum(axis=1).A1.reshape(-1, 2).sum(axis=1) > 0
    return Deformer(
        matrix=m,
        neutral=np.asarray(face.vertices, dtype=np.float64).copy(),
        moving_vertices=moving,
        face=face,
    )
