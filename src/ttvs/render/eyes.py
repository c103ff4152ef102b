"""Eyeballs: the iris and pupil as a disc that turns with the gaze (FAPs 23-26) inside the eye.

Once per face (:func:`eye_models`, photo pixels) each eye's iris disc is found and taken out of the
photo: its centre and radius are measured on the photo (a circle fitted to the iris edge, the
steepest rise of brightness from the dark iris to the sclera on rays from the pupil point, sideways
where the lids do not hide it), its texture is completed under the lids (each ring of the iris
interpolated around the circle from the angles where it is visible) and the sclera behind it is
filled in (inpainted from the visible sclera only). The renderer warps the photo with the iris
removed (:func:`fill_sclera`) and then, per frame (:class:`EyeLayer`), draws each iris disc moved
by the eyeball's rotation and clipped by the eye's current opening: under the upper lid's lash
line (which comes down in a blink, so a closed lid covers the iris) and above the lower lid, both
edges and the disc's rim anti-aliased by the pixel's coverage ``clip(0.5 + d, 0, 1)`` (``d`` the
signed distance in output pixels), as the lids' lash line is (:mod:`ttvs.render.lids`).

The rotation: a yaw ``a`` and pitch ``b`` (radians, FAP value x 1e-5) move the iris centre by
``R (sin a, sin b)`` in the face's axes (+x to the face's left = image right, +y down), ``R`` the
eyeball radius (``eyeball_radius`` x ES0, ``data/render/eyes.toml``), and foreshorten the disc
(the foreshortening by ``cos a`` across and ``cos b`` down is left out, see :class:`EyeLayer`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

import cv2
import numpy as np

from ttvs import resources
from ttvs.types import Face

__all__ = ["EyeLayer", "EyeModel", "eye_models", "eye_params", "eyes_document", "fill_sclera"]

#: FAP columns (0-based) of the eyeball yaw / pitch of the face's left (23, 25) and right (24, 26).
_GAZE = {"l": (22, 24), "r": (23, 25)}
_AU_RAD = 1e-5
#: The iris is placed to 1/SUBPIXEL output px (its patch precomputed at every such shift).
SUBPIXEL = 8


@cache
def eye_params() -> dict[str, Any]:
    """The numbers of ``data/render/eyes.toml`` (see its comments)."""
    import tomllib

    return tomllib.loads(resources.read_text("render/eyes.toml"))


@dataclass(frozen=True, eq=False)
class EyeModel:
    """One eye's iris disc and the sclera behind it, in photo pixels.

    Attributes
    ----------
    side : str
        ``"r"`` or ``"l"`` (the face's own side; ``r`` is the image left).
    centre_px : ndarray, float64, shape (2,)
        The iris centre at rest.
    radius_px : float
        The iris radius.
    origin : tuple of int
        ``(x0, y0)``: photo pixel of the patches' top-left corner.
    iris : ndarray, float32, shape (h, w, 4)
        The completed iris texture, premultiplied RGB (0-255) and alpha = the disc's coverage.
    sclera : ndarray, uint8, shape (h, w, 3)
        The photo's patch with the iris replaced by sclera inside the eye opening.
    pupil : int
        The mesh vertex of the pupil (the disc rides on it: head turns, lower-lid squeeze).
    margins_px : tuple of float
        The lids' margins (upper, lower): the iris is drawn this far inside the opening, the
        photo's lid rims (lashes, shadow, wet line) stay over it.
    lower_ext_px : tuple of float
        Per lower-lid vertex (ordered by x): how far below it the photo's iris reaches (the mesh's
        lid sits above the photo's there); the opening is drawn that much deeper.
    """

    side: str
    centre_px: np.ndarray
    radius_px: float
    origin: tuple[int, int]
    iris: np.ndarray
    sclera: np.ndarray
    pupil: int
    margins_px: tuple[float, float] = (1.0, 1.0)
    lower_ext_px: tuple[float, ...] = ()


def _opening(face: Face, side: str, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The eye opening's upper and lower edges at vertex positions ``v``, each sorted by x.

    The upper edge is the eyeball's own (fixed) upper edge when the mesh has one, else the lid.
    """
    c = face.contours
    up = c.get(f"eye_{side}_ball_upper", c[f"eye_{side}_upper"])
    lo = c[f"eye_{side}_lower"]
    u = v[np.asarray(up, dtype=np.intp)]
    w = v[np.asarray(lo, dtype=np.intp)]
    return u[np.argsort(u[:, 0])], w[np.argsort(w[:, 0])]


def _polygon_mask(shape: tuple[int, int], poly: np.ndarray, origin) -> np.ndarray:
    mask = np.zeros(shape, dtype=np.uint8)
    pts = np.round((poly - origin) * 16.0).astype(np.int32)  # 1/16 px (shift=4)
    cv2.fillPoly(mask, [pts], 1, lineType=cv2.LINE_8, shift=4)
    return mask.astype(bool)


def _luma(rgb: np.ndarray) -> np.ndarray:
    rgb = rgb.astype(np.float32)
    return 0.299 * rgb[..., 0] + 0.587 * rgb[..., 1] + 0.114 * rgb[..., 2]


def _measure_rims(
    image: np.ndarray, centre: np.ndarray, guess_r: float, inside: np.ndarray, origin
) -> list[tuple[float, float] | None]:
    """Find the iris rim on either side of the pupil point: ``[(radius, step) or None] x 2``.

    On rays within ``max_ray_deg`` of the horizontal (above and below, the lids hide the rim) the
    luma profiles of each side, from 0.5 to 1.8 ``guess_r``, are averaged over the rays that stay
    inside the opening (``inside``, a mask from ``origin``); the rim is the steepest rise (dark
    iris -> sclera). The stronger side is trusted; the other side's rim is looked for within 0.3
    ``guess_r`` of it (a shadowed sclera or a large dark pupil gives no clear edge: then the disc
    is symmetric). The centre moves sideways to the middle of the two rims; its height stays the
    pupil's. Falls back to ``(centre, guess_r)`` when no side shows a clear rim.
    """
    p = eye_params()
    luma = cv2.GaussianBlur(_luma(image), (0, 0), max(0.6, 0.06 * guess_r))
    h, w = luma.shape
    radii = np.linspace(0.5 * guess_r, 1.8 * guess_r, 48)
    lim = np.radians(p["max_ray_deg"])
    sides = []
    for base in (0.0, np.pi):  # image right, image left
        profs = []
        for a in base + np.linspace(-lim, lim, 9):
            x = centre[0] + radii * np.cos(a)
            y = centre[1] + radii * np.sin(a)
            mx = np.round(x - origin[0]).astype(int)
            my = np.round(y - origin[1]).astype(int)
            ok = (mx >= 0) & (my >= 0) & (mx < inside.shape[1]) & (my < inside.shape[0])
            ok[ok] = inside[my[ok], mx[ok]]
            if not ok[: int(0.8 * len(radii))].all():  # the ray leaves the opening early
                continue
            pr = cv2.remap(
                luma, x.astype(np.float32)[None, :], y.astype(np.float32)[None, :], cv2.INTER_LINEAR
            )[0]
            profs.append(np.where(ok, pr, np.nan))
        if not profs:
            sides.append(None)
            continue
        stack = np.asarray(profs)
        seen = np.isfinite(stack)
        n_seen = seen.sum(axis=0)
        prof = np.where(seen, stack, 0.0).sum(axis=0) / np.maximum(n_seen, 1)
        prof[n_seen == 0] = np.nan
        grad = np.gradient(prof)
        sides.append(np.nan_to_num(grad, nan=-np.inf))
    rims = []
    for g in sides:
        if g is None or g.max() < p["min_edge_step"]:
            rims.append(None)
        else:
            k = int(np.argmax(g))
            rims.append((float(radii[k]), float(g[k])))
    return rims


def _disc(centre: np.ndarray, rims, radius: float, guess_r: float) -> np.ndarray:
    """An eye's iris centre for the face's iris ``radius``, from its rims (see _measure_rims).

    Both rims consistent with the radius: their middle; else the stronger rim alone places the
    disc; no rim: the pupil point. The shift is at most 0.35 ``guess_r`` (a landmark is never
    that far off; a larger one is a lash or a shadow).
    """
    right, left = rims
    shift = 0.0
    if right and left and abs(right[0] + left[0] - 2 * radius) <= 0.2 * radius:
        shift = 0.5 * (right[0] - left[0])
    elif right and (not left or right[1] >= left[1]):
        shift = right[0] - radius
    elif left:
        shift = radius - left[0]
    shift = float(np.clip(shift, -0.35 * guess_r, 0.35 * guess_r))
    return centre.astype(np.float64) + (shift, 0.0)


def _radius(rims_per_eye, guess_r: float) -> float:
    """The face's iris radius (both eyes have the same): the eye whose two rims agree best.

    An eye counts when both of its rims were found within 0.3 ``guess_r`` of each other; its
    confidence is its weaker rim's step. No such eye: the one clear rim's radius, else the guess.
    """
    best, conf = None, -1.0
    for right, left in rims_per_eye:
        if right and left and abs(right[0] - left[0]) <= 0.3 * guess_r:
            c = min(right[1], left[1])
            if c > conf:
                best, conf = 0.5 * (right[0] + left[0]), c
    if best is None:
        singles = [r for pair in rims_per_eye for r in pair if r]
        if not singles:
            return float(guess_r)
        best = max(singles, key=lambda r: r[1])[0]
    return float(best)


def _complete_iris(
    patch: np.ndarray, known: np.ndarray, centre: np.ndarray, r: float
) -> np.ndarray:
    """Fill the hidden part of an iris disc: each ring interpolated around the circle.

    ``patch`` (h, w, 3) float32 photo pixels with ``centre`` in patch coordinates; ``known`` marks
    the visible iris pixels. Iris texture is roughly radial, so a ring's hidden angles take the
    values of its visible ones on either side (periodic linear interpolation in angle).
    """
    n_ang = max(32, int(np.ceil(2 * np.pi * r)))
    n_rad = int(np.ceil(r)) + 2
    ang = np.linspace(0.0, 2 * np.pi, n_ang, endpoint=False)
    rad = np.arange(n_rad, dtype=np.float64) + 0.5
    px = (centre[0] + rad[:, None] * np.cos(ang)[None, :]).astype(np.float32)
    py = (centre[1] + rad[:, None] * np.sin(ang)[None, :]).astype(np.float32)
    polar = cv2.remap(patch, px, py, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    seen = cv2.remap(known.astype(np.float32), px, py, cv2.INTER_LINEAR) > 0.99
    for i in range(n_rad):
        ok = seen[i]
        if ok.all():
            continue
        if not ok.any():  # a whole ring hidden: the nearest inner ring that was seen
            polar[i] = polar[i - 1] if i else patch[known].mean(axis=0)
            continue
        for ch in range(3):
            polar[i, ~ok, ch] = np.interp(ang[~ok], ang[ok], polar[i, ok, ch], period=2 * np.pi)
    h, w = known.shape
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    dx, dy = xx - centre[0], yy - centre[1]
    rho = np.hypot(dx, dy)
    phi = np.mod(np.arctan2(dy, dx), 2 * np.pi)
    # polar image index: column = angle, row = radius (cell centres at 0.5, 1.5, ...)
    mx = (phi / (2 * np.pi) * n_ang).astype(np.float32)
    my = np.clip(rho - 0.5, 0, n_rad - 1).astype(np.float32)
    wrap = np.concatenate([polar, polar[:, :1]], axis=1)  # periodic in angle
    filled = cv2.remap(wrap, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    out = patch.copy()
    out[~known] = filled[~known]
    return out


def _inner(mask: np.ndarray, top: int, bottom: int) -> np.ndarray:
    """``mask`` less its ``top`` upper and ``bottom`` lower rows per column, and 1 px sideways.

    The iris and the sclera are taken only from this inner part of the eye opening: its rim is
    the lids' margin (lashes, the lid's shadow, the wet line), which stays put when the eye turns.
    """
    m = mask.copy()
    m[top:] &= mask[:-top]  # a pixel ``top`` rows below the opening's top edge
    m[:top] = False
    if bottom:
        m[:-bottom] &= mask[bottom:]
        m[-bottom:] = False
    m[:, 1:-1] &= mask[:, :-2] & mask[:, 2:]
    m[:, [0, -1]] = False
    return m


def _unshear(a: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """Each column ``x`` of ``a`` moved up by ``shift[x]`` rows (down if negative), zero-filled."""
    h = a.shape[0]
    k = int(np.abs(shift).max()) if shift.size else 0
    pad = np.zeros((h + 2 * k, *a.shape[1:]), dtype=a.dtype)
    pad[k : k + h] = a
    rows = np.arange(h)[:, None] + k + shift[None, :]
    cols = np.arange(a.shape[1])[None, :]
    return pad[rows, cols]


def _row_fill(patch: np.ndarray, known: np.ndarray, todo: np.ndarray) -> np.ndarray:
    """The sclera behind the iris: per row, linear between the nearest visible sclera either side.

    Called on a patch sheared so that the upper lid is straight (:func:`_unshear`). A row's left
    (right) value is the median of the ``known`` pixels nearest the ``todo`` span on
    that side (up to 3); a row with one side only takes it; rows with none take the nearest row
    that had some. Then blurred a little down the rows (no streaks). Keeps the sclera's shading:
    darker toward the corners and under the upper lid.
    """
    h, w = todo.shape
    out = patch.copy()
    have = np.zeros(h, dtype=bool)
    for y in range(h):
        xs = np.flatnonzero(todo[y])
        if xs.size == 0:
            continue
        a, b = xs[0], xs[-1]
        kl = np.flatnonzero(known[y, :a])[-3:]
        kr = a + np.flatnonzero(known[y, a:])[:3]
        kr = kr[kr > b]
        if kl.size and kr.size:
            cl, cr = np.median(patch[y, kl], axis=0), np.median(patch[y, kr], axis=0)
            t = ((xs - a) / max(b - a, 1))[:, None]
            out[y, xs] = cl + t * (cr - cl)
        elif kl.size or kr.size:
            out[y, xs] = np.median(patch[y, kl if kl.size else kr], axis=0)
        else:
            continue
        have[y] = True
    rows = np.flatnonzero(todo.any(axis=1))
    if not have.any():
        out[todo] = np.percentile(patch[todo | known], 90, axis=0) if known.any() else out[todo]
        return out
    good = np.flatnonzero(have)
    for y in rows[~have[rows]]:
        src = good[np.argmin(np.abs(good - y))]
        out[y, todo[y]] = (
            out[src, todo[y]] if todo[src][todo[y]].all() else out[src, todo[src]].mean(0)
        )
    blurred = cv2.GaussianBlur(out, (1, 5), 0)
    out[todo] = blurred[todo]
    return out


def _iris_below(
    luma: np.ndarray,
    disc: np.ndarray,
    opening: np.ndarray,
    lo_y: np.ndarray,
    r: float,
    snap_r: float,
) -> np.ndarray:
    """How far (px) the iris reaches below the mesh's lower lid in each column of a patch.

    A pixel under the lid line, inside the disc, darker than halfway between the iris (median
    luma of its visible inside) and the lower lid's skin (median a little further down) is iris;
    the run of such pixels from the lid line down, at most ``snap_r`` iris radii, is the
    extension (a median over 3 columns: no single-column spikes).
    """
    h, w = luma.shape
    iris = opening & (disc >= 1.0)
    k_max = int(np.ceil(snap_r * r))
    if iris.sum() < 8 or k_max < 1:
        return np.zeros(w)
    iris_l = float(np.median(luma[iris]))
    rows = np.floor(lo_y).astype(int)
    skin = [
        luma[y, x]
        for x, y0 in enumerate(rows)
        for y in range(y0 + k_max + 1, y0 + k_max + 4)
        if 0 <= y < h and disc[y, x] == 0.0
    ]
    if len(skin) < 4:
        return np.zeros(w)
    thr = iris_l + 0.5 * (float(np.median(skin)) - iris_l)
    ext = np.zeros(w)
    for x, y0 in enumerate(rows):
        k = 0
        while (
            k < k_max
            and 0 <= y0 + 1 + k < h
            and disc[y0 + 1 + k, x] >= 0.5
            and luma[y0 + 1 + k, x] < thr
        ):
            k += 1
        if k:
            ext[x] = max(0.0, y0 + 1 + k - 0.5 - lo_y[x])
    pad = np.concatenate([ext[:1], ext, ext[-1:]])
    return np.median(np.stack([pad[:-2], pad[1:-1], pad[2:]]), axis=0)


def _model(face: Face, side: str, centre: np.ndarray, r: float) -> EyeModel | None:
    """One eye's patches for its iris disc ``(centre, r)`` (photo px)."""
    p = eye_params()
    image = face.image
    v = np.asarray(face.vertices, dtype=np.float64)
    pupil = int(face.contours[f"eye_{side}_pupil"][0])
    guess_r = p["iris_radius_irisd"] * float(face.fapu["IRISD0"])
    up, lo = _opening(face, side, v)
    poly = np.concatenate([up, lo[::-1]])
    x0, y0 = np.floor(poly.min(axis=0) - 1.8 * guess_r).astype(int)
    x1, y1 = np.ceil(poly.max(axis=0) + 1.8 * guess_r).astype(int)
    H, W = image.shape[:2]
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, W), min(y1, H)
    if x1 - x0 < 4 or y1 - y0 < 4:
        return None
    origin = np.array([x0, y0], dtype=np.float64)
    region = image[y0:y1, x0:x1].astype(np.float32)
    inside = _polygon_mask(region.shape[:2], poly, origin)
    # the patches: the disc's box (+ 2 px) and the opening, within the region
    bx0 = int(max(np.floor(min(centre[0] - r, poly[:, 0].min())) - 2, x0))
    by0 = int(max(np.floor(min(centre[1] - r, poly[:, 1].min())) - 2, y0))
    bx1 = int(min(np.ceil(max(centre[0] + r, poly[:, 0].max())) + 3, x1))
    by1 = int(min(np.ceil(max(centre[1] + r, poly[:, 1].max())) + 3, y1))
    sl = np.s_[by0 - y0 : by1 - y0, bx0 - x0 : bx1 - x0]
    patch, opening = region[sl], inside[sl]
    if opening.shape[0] < 4 or opening.shape[1] < 4:
        return None
    c = centre - (bx0, by0)
    hh, ww = opening.shape
    yy, xx = np.mgrid[0:hh, 0:ww].astype(np.float64)
    rho = np.hypot(xx - c[0], yy - c[1])
    disc = np.clip(r + 0.5 - rho, 0.0, 1.0)
    # where the mesh's lower lid sits above the photo's (the iris shows below it), the opening
    # reaches down to the photo's lid: else a sliver of the old iris stays there as it turns
    cols = bx0 + np.arange(ww, dtype=np.float64)
    lo_y = np.interp(cols, lo[:, 0], lo[:, 1]) - by0
    ext = _iris_below(_luma(patch), disc, opening, lo_y, r, p["lower_snap_r"])
    inside_x = (cols >= lo[0, 0]) & (cols <= lo[-1, 0])
    opening = opening | (
        (yy >= lo_y[None, :] - 0.5) & (yy <= (lo_y + ext)[None, :]) & inside_x[None, :]
    )
    # per lower-lid vertex (ordered by x), the drawn opening's extra depth
    lower_ext = np.interp(lo[:, 0], cols, ext)
    # visible iris: in the opening, off the lids' edges (lashes and their shadow are not iris)
    top_m = max(1, int(round(p["lid_margin_r"] * r)))
    low_m = max(1, int(round(p["lower_margin_r"] * r)))
    safe = _inner(opening, top_m, low_m)
    known = safe & (rho <= r - 1.0)
    if known.sum() < 8:
        return None
    iris = _complete_iris(patch, known, c, r)
    rgba = np.concatenate([iris * disc[..., None], disc[..., None]], axis=2).astype(np.float32)
    # sclera: interpolated along each row between the visible sclera on either side of the disc
    grow = max(2.0, p["sclera_ring_r"] * r)
    off_disc = rho > r + grow
    # (the lower lid's margin too: a row of the old iris left along the lid would show as a dark
    # streak when the eye turns; the upper lid's margin stays, under the lashes' shadow)
    todo = _inner(opening, top_m, 0) & ~off_disc
    sclera = np.clip(patch, 0, 255).astype(np.uint8)
    # (along lines parallel to the upper lid: the sclera's shading under a curved lid follows it)
    xs = bx0 + np.arange(ww, dtype=np.float64)
    shift = np.interp(xs, up[:, 0], up[:, 1])
    shift = np.round(shift - shift.min()).astype(int)
    flat = _unshear(patch, shift), _unshear(safe & off_disc, shift), _unshear(todo, shift)
    sclera[todo] = _unshear(_row_fill(*flat), -shift)[todo]
    return EyeModel(
        side=side,
        centre_px=centre,
        radius_px=float(r),
        origin=(bx0, by0),
        iris=np.ascontiguousarray(rgba),
        sclera=np.ascontiguousarray(sclera),
        pupil=pupil,
        margins_px=(float(top_m), float(low_m)),
        lower_ext_px=tuple(float(x) for x in lower_ext),
    )


def eye_models(face: Face) -> tuple[EyeModel, ...]:
    """The face's eyes (right then left), measured on its photo; empty if the mesh has none.

    A face is measured once per :class:`EyeLayer`; the web server keeps the result with the face.
    """
    c = face.contours
    if float(face.fapu.get("IRISD0", 0.0)) <= 0.0:
        return ()
    guess_r = eye_params()["iris_radius_irisd"] * float(face.fapu["IRISD0"])
    v = np.asarray(face.vertices, dtype=np.float64)
    sides = [s for s in ("r", "l") if all(f"eye_{s}_{k}" in c for k in ("upper", "lower", "pupil"))]
    pupils, rims = {}, {}
    for side in sides:
        pupils[side] = v[int(c[f"eye_{side}_pupil"][0])]
        up, lo = _opening(face, side, v)
        poly = np.concatenate([up, lo[::-1]])
        origin = np.floor(poly.min(axis=0)) - 2.0
        shape = tuple(int(n) for n in np.ceil(poly.max(axis=0) - origin)[::-1] + 3)
        inside = _polygon_mask(shape, poly, origin)
        rims[side] = _measure_rims(face.image, pupils[side], guess_r, inside, origin)
    r = _radius([rims[s] for s in sides], guess_r)
    out = []
    for side in sides:
        m = _model(face, side, _disc(pupils[side], rims[side], r, guess_r), r)
        if m is not None:
            out.append(m)
    return tuple(out)


def fill_sclera(image: np.ndarray, models: Sequence[EyeModel]) -> np.ndarray:
    """The photo with each eye's iris taken out (sclera behind it), a copy."""
    out = np.array(image, copy=True)
    for m in models:
        x0, y0 = m.origin
        h, w = m.sclera.shape[:2]
        out[y0 : y0 + h, x0 : x0 + w] = m.sclera
    return out


class _Eye:
    """One eye's precomputed drawing data at one output size (see :class:`EyeLayer`)."""

    __slots__ = (
        "model",
        "lid",
        "ball",
        "lower",
        "lower_ext",
        "has_ext",
        "rel",
        "rgb",
        "alpha",
        "corner",
        "margins",
        "gaze",
    )

    def __init__(self, m: EyeModel, face: Face, scale: float) -> None:
        c = face.contours
        v0 = np.asarray(face.vertices, dtype=np.float64)

        def by_x(name: str) -> np.ndarray:  # a contour ordered by its neutral x (kept in frames)
            idx = np.asarray(c[name], dtype=np.intp)
            return idx[np.argsort(v0[idx, 0], kind="stable")]

        self.model = m
        self.lid = by_x(f"eye_{m.side}_upper")
        ball = f"eye_{m.side}_ball_upper"
        self.ball = by_x(ball) if ball in c else None
        self.lower = by_x(f"eye_{m.side}_lower")
        ext = np.asarray(m.lower_ext_px, dtype=np.float64)
        self.lower_ext = ext * scale if ext.size == self.lower.size else np.zeros(self.lower.size)
        self.has_ext = bool(self.lower_ext.any())
        # iris centre relative to the pupil vertex at rest (output px)
        self.rel = (m.centre_px - v0[m.pupil]) * scale
        # the premultiplied iris at output resolution (area-averaged once: no aliasing per
        # frame), with a zero border of 1 px for the bilinear sub-pixel shift
        h, w = m.iris.shape[:2]
        nw, nh = max(2, int(round(w * scale))), max(2, int(round(h * scale)))
        interp = cv2.INTER_AREA if scale < 1.0 else cv2.INTER_LINEAR
        iris = cv2.resize(m.iris, (nw, nh), interpolation=interp)
        pad = np.pad(iris, ((1, 1), (1, 1), (0, 0)))
        # ... and shifted by every 1/SUBPIXEL px (a frame then only picks one: at most 1/16 px
        # off), ``shifted[j, i]`` moved right by i / SUBPIXEL and down by j / SUBPIXEL
        # (colour un-premultiplied, coverage apart: the blend is one lerp; numpy, not
        # cv2.blendLinear, whose thread pool costs more than the blend on a 25 x 25 box)
        q = SUBPIXEL
        self.rgb = np.empty((q, q, *pad.shape[:2], 3), dtype=np.float32)
        self.alpha = np.empty((q, q, *pad.shape[:2]), dtype=np.float32)
        for j in range(q):
            for i in range(q):
                tx, ty = i / q, j / q
                row = pad * np.float32(1.0 - tx)
                row[:, 1:] += pad[:, :-1] * np.float32(tx)
                sh = row * np.float32(1.0 - ty)
                sh[1:] += row[:-1] * np.float32(ty)
                a = sh[..., 3]
                col = sh[..., :3] / np.maximum(a, 1e-6)[..., None]
                self.rgb[j, i] = np.clip(col, 0, 255)
                self.alpha[j, i] = a
        c_patch = (m.centre_px - np.asarray(m.origin, dtype=np.float64) + 0.5) * (
            nw / w,
            nh / h,
        ) - 0.5
        self.corner = c_patch + 1.0  # the iris centre in the padded patch's pixels
        # a pixel short of the lid margins: the iris's anti-aliased rim falls on the photo's lid
        # rim, not on the sclera filled in behind it (no pale fringe at rest)
        self.margins = tuple(max(mm - 1.0, 0.0) * scale for mm in m.margins_px)
        self.gaze = _GAZE[m.side]


class EyeLayer:
    """The face's irises at one output size: the photo without them, and drawing them per frame.

    Parameters
    ----------
    face : Face
    scale : float
        Output pixels per photo pixel.
    models : sequence of EyeModel, optional
        Precomputed :func:`eye_models` of the face.

    Notes
    -----
    Per frame and eye the cost is a few array operations on the iris's box only (about 25 x 25
    px at 512 px): the disc is moved by a bilinear sub-pixel shift of its precomputed patch
    (the foreshortening ``cos(angle)`` is left out: under 1.5 % of the radius, a quarter pixel,
    within the human 10 degrees of conversational gaze), and clipped by the opening's vertical
    coverage per column, ``clip(0.5 + dy, 0, 1)`` (the lid lines are within 30 degrees of the
    horizontal, where this is within 15 % of the perpendicular distance).
    """

    def __init__(self, face: Face, scale: float, models=None) -> None:
        self.face = face
        self.models = tuple(eye_models(face) if models is None else models)
        self.scale = float(scale)
        self._axes = np.asarray(face.axes, dtype=np.float64)
        es0 = float(face.fapu.get("ES0", 0.0))
        self._eyeball_r = eye_params()["eyeball_radius_es"] * es0 * self.scale
        self._eyes = [_Eye(m, face, self.scale) for m in self.models]

    def base_image(self, image: np.ndarray) -> np.ndarray:
        """The face's photo with the irises taken out (what the mesh warps)."""
        return fill_sclera(image, self.models)

    def centres(self, vertices_out: np.ndarray, fap_values: np.ndarray) -> np.ndarray:
        """The irises' centres this frame (output px), shape (n_eyes, 2), right eye first."""
        out = np.zeros((len(self._eyes), 2))
        for k, e in enumerate(self._eyes):
            a = float(fap_values[e.gaze[0]]) * _AU_RAD
            b = float(fap_values[e.gaze[1]]) * _AU_RAD
            R = self._eyeball_r
            out[k] = (
                vertices_out[e.model.pupil] + e.rel + self._axes @ (R * np.sin(a), R * np.sin(b))
            )
        return out

    def draw(
        self,
        out: np.ndarray,
        vertices_out: np.ndarray,
        fap_values: np.ndarray,
        *,
        under_lid_px: float = 0.0,
    ) -> None:
        """Draw the irises into ``out`` (in place), clipped by the lids' current opening.

        Parameters
        ----------
        out : ndarray, uint8, shape (H, W, 3)
            The frame: the mesh warped (the lids' skin drawn already, or drawn over it next).
        vertices_out : ndarray, float64, shape (V, 2)
            This frame's vertices in output pixels (head turn included).
        fap_values : ndarray, shape (68,)
            FAP values; 23-26 turn the eyeballs.
        under_lid_px : float
            How far the iris reaches above a lowered lid's lash line (output px): 1 when the
            lid is drawn over it afterwards with an anti-aliased edge (:mod:`ttvs.render.lids`),
            so that edge blends the lid with the iris, not with the sclera behind it; 0 when
            the lid is already drawn.
        """
        if not self._eyes:
            return
        H, W = out.shape[:2]
        for e, centre in zip(self._eyes, self.centres(vertices_out, fap_values), strict=True):
            # output position of the padded patch's pixel (0, 0), in 1/SUBPIXEL px
            o = np.round((centre - e.corner) * SUBPIXEL).astype(int)
            (ox, i), (oy, j) = divmod(int(o[0]), SUBPIXEL), divmod(int(o[1]), SUBPIXEL)
            alpha = e.alpha[j, i]
            ph, pw = alpha.shape
            x0, y0 = max(ox, 0), max(oy, 0)
            x1, y1 = min(ox + pw, W), min(oy + ph, H)
            if x1 <= x0 or y1 <= y0:
                continue
            sl = np.s_[y0 - oy : y1 - oy, x0 - ox : x1 - ox]
            xs = np.arange(x0, x1, dtype=np.float64)
            v = vertices_out
            lid, lo = v[e.lid], v[e.lower]
            top = np.interp(xs, lid[:, 0], lid[:, 1], left=np.inf, right=np.inf)
            bot = np.interp(xs, lo[:, 0], lo[:, 1], left=-np.inf, right=-np.inf)
            if e.has_ext:  # the photo's lower lid below the mesh's: never more than the gap
                ext = np.interp(xs, lo[:, 0], e.lower_ext)
                bot += np.minimum(ext, np.maximum(bot - top, 0.0))
            if e.ball is not None and under_lid_px > 0:
                # (only meshes with eyeball twins have a lid layer; never below the lower lid:
                # a closed eye shows no iris at the lid's fringe)
                top -= np.clip(bot - top, 0.0, under_lid_px)
                # the margin is the photo's lid rim at rest: a lid that came down (a blink) has
                # its own rim drawn over the eye, so the iris reaches up to its lash line; and a
                # raised lid (FAP 19 < 0) uncovers no more than the opening
                bt = v[e.ball]
                top = np.maximum(top, np.interp(xs, bt[:, 0], bt[:, 1]) + e.margins[0])
            else:
                top += e.margins[0]
            bot -= e.margins[1]
            # the pixel's coverage by the opening [top, bot] (one interval per column): the
            # overlap of its rows [y - 0.5, y + 0.5] with it, 0 where the lids meet
            ys = np.arange(y0, y1, dtype=np.float32)[:, None]
            cov = np.minimum(bot.astype(np.float32), ys + 0.5)
            cov -= np.maximum(top.astype(np.float32), ys - 0.5)
            np.maximum(cov, 0.0, out=cov)
            np.minimum(cov, 1.0, out=cov)
            cov *= alpha[sl]
            region = out[y0:y1, x0:x1]
            f = region.astype(np.float32)
            f += (e.rgb[j, i][sl] - f) * cov[..., None]
            f += 0.5
            region[:] = f.astype(np.uint8)


def _png_data_url(rgb_or_rgba: np.ndarray) -> str:
    import base64

    a = np.ascontiguousarray(rgb_or_rgba)
    bgr = cv2.cvtColor(a, cv2.COLOR_RGBA2BGRA if a.shape[2] == 4 else cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".png", bgr)
    if not ok:  # pragma: no cover - cv2 encodes any uint8 image
        raise RuntimeError("PNG encoding failed")
    return "data:image/png;base64," + base64.b64encode(buf.tobytes()).decode("ascii")


def eyes_document(face: Face, models: Sequence[EyeModel] | None = None) -> dict[str, Any]:
    """The eyes for a browser renderer (``web/static/app.js``), JSON-able, photo pixels.

    ``eyes``: per eye ``side``, ``pupil`` (vertex), ``offset`` (iris centre minus the pupil
    vertex at rest), ``radius``, ``origin`` (the patches' top-left photo pixel), ``centre``
    (the iris centre in the patch), ``margins`` (upper, lower), ``lid`` / ``ball`` / ``lower``
    (vertex chains ordered by x; ``ball`` may be null), ``lower_ext`` (per ``lower`` vertex, the
    opening's extra depth below it), ``iris`` (PNG data URL, RGBA, straight
    alpha = the disc's coverage) and ``sclera`` (PNG data URL, RGB: the photo's patch with the
    iris taken out, drawn into the page's texture once). ``eyeball_radius`` (photo px) and
    ``gaze_faps`` (``[yaw, pitch]`` FAP numbers per side) turn the disc as :class:`EyeLayer`
    does.
    """
    models = eye_models(face) if models is None else models
    c = face.contours
    v0 = np.asarray(face.vertices, dtype=np.float64)

    def by_x(name: str) -> list[int]:
        idx = np.asarray(c[name], dtype=np.intp)
        return [int(i) for i in idx[np.argsort(v0[idx, 0], kind="stable")]]

    eyes = []
    for m in models:
        a = m.iris[..., 3]
        col = m.iris[..., :3] / np.maximum(a, 1e-6)[..., None]
        rgba = np.concatenate([col, a[..., None] * 255.0], axis=2)
        ball = f"eye_{m.side}_ball_upper"
        eyes.append(
            {
                "side": m.side,
                "pupil": int(m.pupil),
                "offset": [round(float(x), 4) for x in m.centre_px - v0[m.pupil]],
                "radius": round(float(m.radius_px), 4),
                "origin": [int(m.origin[0]), int(m.origin[1])],
                "centre": [round(float(x), 4) for x in m.centre_px - np.asarray(m.origin)],
                "margins": [round(float(x), 4) for x in m.margins_px],
                "lid": by_x(f"eye_{m.side}_upper"),
                "ball": by_x(ball) if ball in c else None,
                "lower": by_x(f"eye_{m.side}_lower"),
                "lower_ext": [round(float(x), 4) for x in m.lower_ext_px],
                "iris": _png_data_url(np.clip(rgba + 0.5, 0, 255).astype(np.uint8)),
                "sclera": _png_data_url(m.sclera),
            }
        )
    return {
        "eyes": eyes,
        "eyeball_radius": round(
            eye_params()["eyeball_radius_es"] * float(face.fapu.get("ES0", 0.0)), 4
        ),
        "rad_per_unit": _AU_RAD,
        "gaze_faps": {side: [i + 1, j + 1] for side, (i, j) in _GAZE.items()},
    }
