"""The face mesh: template construction from landmarks, triangulation, regions, FAPU.

The mesh is built by *recipes*, one per vertex, evaluated on the 478 MediaPipe FaceMesh landmarks
of a photo (see ``ttvs/data/faces/template.toml``):

- ``{"k": "mp", "i": 152}``: landmark 152;
- ``{"k": "curve", "c": "inner_upper", "t": 0.25}``: the point at parameter ``t`` of a lip contour
  (``t`` = 0 at the face's right corner, 0.5 at the midline landmark, 1 at the left corner; each
  half is resampled by arc length);
- ``{"k": "lid", "eye": "r", "lid": "upper", "f": 0.25}``: the point of an eyelid contour at
  ``x = x_outer + f (x_inner - x_outer)`` (both lids of an eye share these columns, so a lid
  closes straight down onto the other);
- ``{"k": "blend", "a": i, "b": j, "w": 0.5}``: ``(1 - w) * v_i + w * v_j`` of earlier vertices;
- ``{"k": "scaled", "of": i, "center": [j, ...], "sx": 1.2, "sy": 1.6, "oy": -0.05,
  "clip": 0.04}``: vertex ``i`` scaled about the mean of ``center``, optionally shifted down by
  ``oy`` x the extent of the ``center`` points and clipped inside the crop box by ``clip`` x its
  side;
- ``{"k": "box", "u": 0.5, "v": 0.0}``: a point on the crop box (fractions of its side).

The same recipes place the template on any photo (``ttvs.face.fit``), so every face shares vertex
numbering, regions and feature-point labels.

Lip block: four rings around the mouth (0 inner contour, 1 mid vermilion, 2 outer contour,
3 skin ring), each ``[corner_r, upper x 11, corner_l, lower x 11]``. The mouth slit between the
inner upper and inner lower contour is left open (no triangle): the renderer fills it.

Eyelids: the eye opening is triangulated on ``eye_{side}_ball_upper``, twins of the upper-lid
vertices that never move (the eyeball's upper edge), and the skin above on the upper lid
``eye_{side}_upper`` itself and the lash row ``eye_{side}_lash`` above it, which a blink moves: the
lid's skin slides down over a still eye (the renderer draws those triangles over it) instead of the
eye opening being squashed to nothing. At rest the two chains coincide (a seam, not a hole).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from functools import cache
from typing import Any

import numpy as np

from ttvs import resources
from ttvs.errors import FaceError
from ttvs.types import roll_of, rotation

log = logging.getLogger(__name__)

#: Region codes of mesh vertices (``Face.regions``).
REGIONS: dict[str, int] = {
    "static": 0,  #: skull, forehead, nose, neck, background margin: never moves
    "upper_lip": 1,  #: upper lip vermilion and the skin between it and the nose
    "lower_lip": 2,  #: lower lip vermilion and the skin just below it
    "lip_corner": 3,  #: the corners of the lip rings
    "jaw": 4,  #: chin, jaw line, the skin moved by open_jaw
    "cheek": 5,  #: cheeks beside the mouth and under the eyes
    "eye": 6,  #: eyelids, eyeballs, the skin rings around the eyes
    "eyebrow": 7,  #: eyebrows
}
REGION_NAMES: tuple[str, ...] = tuple(sorted(REGIONS, key=REGIONS.get))

#: Lip ring names, innermost first.
LIP_RINGS = ("inner", "mid", "outer", "skin")
#: Contour names of the lip block, each corner_r -> corner_l (13 vertex indices).
LIP_CONTOURS = tuple(f"lip_{r}_{s}" for r in LIP_RINGS for s in ("upper", "lower"))

#: Contour parameter of the lip feature points: t -> (inner upper, inner lower, outer upper, outer
#: lower) FDP labels. t = 0 is the face's right corner (image left).
LIP_FDP_T: dict[float, tuple[str, str, str, str]] = {
    0.0: ("2.5", "2.5", "8.4", "8.4"),
    0.25: ("2.7", "2.9", "8.6", "8.8"),
    0.5: ("2.2", "2.3", "8.1", "8.2"),
    0.75: ("2.6", "2.8", "8.5", "8.7"),
    1.0: ("2.4", "2.4", "8.3", "8.3"),
}

#: FDPs every face must label (the FAPU and the speech FAPs need them).
REQUIRED_FDPS: tuple[str, ...] = (
    "2.1", "2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9", "2.10",
    "2.11", "2.12", "2.13", "2.14",
    "3.1", "3.2", "3.3", "3.4", "3.5", "3.6",
    "8.1", "8.2", "8.3", "8.4", "8.5", "8.6", "8.7", "8.8",
    "9.15",
)  # fmt: skip

FAPU_NAMES = ("MNS0", "MW0", "ENS0", "ES0", "IRISD0")


@cache
def template() -> dict[str, Any]:
    """The landmark template (``ttvs/data/faces/template.toml``)."""
    return resources.load_toml("faces/template.toml")


# --------------------------------------------------------------------------- geometry helpers


def resample_polyline(points: np.ndarray, n: int) -> np.ndarray:
    """``n`` points evenly spaced by arc length along a polyline (ends kept).

    Parameters
    ----------
    points : ndarray, shape (m, 2)
    n : int
        Number of output points, >= 2.

    Returns
    -------
    ndarray, shape (n, 2)

    Examples
    --------
    >>> resample_polyline(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]]), 3).tolist()
    [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]]
    """
    seg = np.hypot(*np.diff(points, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0:
        return np.repeat(points[:1], n, axis=0)
    target = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(target, s, points[:, 0]), np.interp(target, s, points[:, 1])], 1)


def curve_point(points: np.ndarray, mid: int, t: np.ndarray | float) -> np.ndarray:
    """Point(s) at contour parameter ``t`` of a polyline whose middle vertex is ``mid``.

    ``t`` in [0, 0.5] runs by arc length over ``points[: mid + 1]``, [0.5, 1] over
    ``points[mid:]``, so ``t = 0.5`` is exactly the middle landmark.

    Examples
    --------
    >>> p = np.array([[0.0, 0.0], [1.0, 1.0], [4.0, 1.0]])
    >>> curve_point(p, 1, [0.0, 0.5, 0.75, 1.0]).tolist()
    [[0.0, 0.0], [1.0, 1.0], [2.5, 1.0], [4.0, 1.0]]
    """
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    out = np.empty((t.size, 2))
    for half, sel in ((points[: mid + 1], t <= 0.5), (points[mid:], t > 0.5)):
        seg = np.hypot(*np.diff(half, axis=0).T)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        local = np.where(t[sel] <= 0.5, t[sel] * 2.0, (t[sel] - 0.5) * 2.0)
        q = local * s[-1]
        out[sel] = np.stack([np.interp(q, s, half[:, 0]), np.interp(q, s, half[:, 1])], 1)
    return out


def polygon_contains(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon test, vectorized over points.

    Parameters
    ----------
    poly : ndarray, shape (m, 2)
        Closed implicitly (last vertex joins the first).
    pts : ndarray, shape (n, 2)

    Returns
    -------
    ndarray of bool, shape (n,)

    Examples
    --------
    >>> sq = np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float)
    >>> polygon_contains(sq, np.array([[1, 1], [3, 1]], float)).tolist()
    [True, False]
    """
    x, y = pts[:, 0:1], pts[:, 1:2]
    x0, y0 = poly[:, 0][None, :], poly[:, 1][None, :]
    x1, y1 = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    crosses = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return (crosses & (x < xint)).sum(axis=1) % 2 == 1


def signed_areas(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Signed area of each triangle in image coordinates, px^2.

    Positive means counter-clockwise in the (x, y) image coordinate system (which looks clockwise
    on screen, where y points down). All our triangles are positive.
    """
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    return 0.5 * (
        (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    )


def point_segment_distance(pts: np.ndarray, poly: np.ndarray, closed: bool = True) -> np.ndarray:
    """Distance of each point to the nearest edge of a polyline/polygon, shape (n,)."""
    a = poly
    b = np.roll(poly, -1, axis=0) if closed else poly[1:]
    a = a if closed else poly[:-1]
    ab = b - a
    ap = pts[:, None, :] - a[None, :, :]
    den = np.maximum((ab**2).sum(-1), 1e-12)
    u = np.clip((ap * ab[None]).sum(-1) / den[None], 0.0, 1.0)
    d = ap - u[..., None] * ab[None]
    return np.sqrt((d**2).sum(-1)).min(axis=1)


# --------------------------------------------------------------------------- recipes


def lip_curves(landmarks: np.ndarray) -> dict[str, tuple[np.ndarray, int]]:
    """The four lip contours of the template as (points (11, 2), middle index)."""
    lips = template()["lips"]
    return {
        name: (landmarks[np.asarray(lips[name])], len(lips[name]) // 2)
        for name in ("inner_upper", "inner_lower", "outer_upper", "outer_lower")
    }


def lid_point(lid: np.ndarray, f: float) -> np.ndarray:
    """The point of a lid polyline (outer corner first) at x fraction ``f`` from outer to inner.

    Examples
    --------
    >>> lid = np.array([[0.0, 0.0], [2.0, -2.0], [4.0, 0.0]])
    >>> lid_point(lid, 0.25).tolist()
    [1.0, -1.0]
    """
    x = lid[0, 0] + f * (lid[-1, 0] - lid[0, 0])
    order = np.argsort(lid[:, 0])
    return np.array([x, np.interp(x, lid[order, 0], lid[order, 1])])


def crop_box(oval: np.ndarray, image_size: tuple[int, int]) -> tuple[int, int, int]:
    """The square head-and-shoulders crop ``(x, y, side)`` around a face outline, in pixels.

    ``side`` is ``crop_scale`` x the outline's height, at most the photo's shorter side, but never
    less than ``crop_min`` x the outline's larger extent: when the face fills the photo the box
    reaches past the photo's edges (renderers repeat the border pixels there), so that the mesh
    keeps a margin of static vertices around the moving face.
    """
    m = template()["margin"]
    w, h = image_size
    x_min, y_min = oval.min(axis=0)
    x_max, y_max = oval.max(axis=0)
    extent = max(x_max - x_min, y_max - y_min)
    side = int(max(min(m["crop_scale"] * (y_max - y_min), w, h), m["crop_min"] * extent))
    cx = 0.5 * (x_min + x_max)
    cy = 0.5 * (y_min + y_max) + m["crop_shift_down"] * side

    def place(c: float, size: int) -> int:
        if side <= size:
            return int(round(min(max(c - side / 2, 0), size - side)))
        return int(round(c - side / 2))  # overflows the photo: centred on the face

    return place(cx, w), place(cy, h), side


def evaluate_recipes(
    recipes: Sequence[Mapping[str, Any]],
    landmarks: np.ndarray | None,
    image_size: tuple[int, int],
    oval_vertices: Sequence[int],
    base: np.ndarray | None = None,
) -> tuple[np.ndarray, tuple[int, int, int]]:
    """Vertex positions (V, 2) and the crop box from per-vertex recipes.

    Landmark-based recipes (``mp``, ``curve``) read ``landmarks`` (478, 2), or, when ``base``
    (V, 2) is given, take ``base[i]`` (positions placed another way, e.g. by hand-placed points);
    the derived recipes (``blend``, ``scaled``, ``box``) are always recomputed.
    """
    curves = lip_curves(landmarks) if landmarks is not None else {}
    eyes = template()["eyes"]
    verts = np.zeros((len(recipes), 2))
    crop: tuple[int, int, int] | None = None
    for i, r in enumerate(recipes):
        k = r["k"]
        if base is not None and k in ("mp", "curve", "lid"):
            verts[i] = base[i]
        elif k == "lid":
            verts[i] = lid_point(landmarks[np.asarray(eyes[f"{r['eye']}_{r['lid']}"])], r["f"])
        elif k == "mp":
            verts[i] = landmarks[r["i"]]
        elif k == "curve":
            pts, mid = curves[r["c"]]
            verts[i] = curve_point(pts, mid, r["t"])[0]
        elif k == "blend":
            verts[i] = (1 - r["w"]) * verts[r["a"]] + r["w"] * verts[r["b"]]
        elif k == "scaled":
            c = verts[list(r["center"])].mean(axis=0)
            p = c + (verts[r["of"]] - c) * (r["sx"], r["sy"])
            if r.get("oy"):  # plus a vertical offset in units of the centre points' spread
                pts = verts[list(r["center"])]
                p = p + (0.0, r["oy"] * float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0)))))
            if r.get("clip"):
                # The crop box is known once the face outline (evaluated earlier) is.
                crop = crop or crop_box(verts[list(oval_vertices)], image_size)
                x0, y0, side = crop
                inset = r["clip"] * side
                p = np.clip(
                    p, (x0 + inset, y0 + inset), (x0 + side - 1 - inset, y0 + side - 1 - inset)
                )
            verts[i] = p
        elif k == "box":
            crop = crop or crop_box(verts[list(oval_vertices)], image_size)
            x0, y0, side = crop
            verts[i] = (x0 + r["u"] * (side - 1), y0 + r["v"] * (side - 1))
        else:  # pragma: no cover - recipes are ours
            raise FaceError(f"unknown vertex recipe kind {k!r}")
    if crop is None:
        crop = crop_box(verts[list(oval_vertices)], image_size)
    return verts, crop


def close_slit(vertices: np.ndarray, contours: Mapping[str, Sequence[int]], tol_px: float) -> None:
    """Make the inner lip contours coincide where they are less than ``tol_px`` apart (in place).

    A closed mouth has no opening at rest: both contours get their mean position there, and
    never cross (upper below lower).
    """
    up = np.asarray(contours["lip_inner_upper"][1:-1])
    lo = np.asarray(contours["lip_inner_lower"][1:-1])
    gap = vertices[lo, 1] - vertices[up, 1]
    close = gap < tol_px
    mean = 0.5 * (vertices[up] + vertices[lo])
    vertices[up[close]] = mean[close]
    vertices[lo[close]] = mean[close]


def align_lid_columns(vertices: np.ndarray, contours: Mapping[str, Sequence[int]]) -> None:
    """Put each eye's upper and lower lid vertices on shared columns through the pupil (in place).

    The middle column passes through the pupil, the others are evenly spaced between it and the
    corners; each lid keeps its shape (re-sampled along its own polyline). Vertex ``k`` of the
    upper lid then lies straight above vertex ``k`` of the lower lid and the pupil between the
    middle pair, so a blink (lids moving vertically) never folds a triangle of the eye.
    The columns are vertical in the face's own axes (perpendicular to the eye line), so a tilted
    head's lids close along its own vertical.
    """
    fp = {"3.5": contours["eye_l_pupil"][0], "3.6": contours["eye_r_pupil"][0]}
    axes = rotation(roll_of(vertices, fp))
    centre = vertices.mean(axis=0)
    upright = (vertices - centre) @ axes + centre
    _align_lid_columns(upright, contours)
    moved = np.unique(
        np.concatenate(
            [
                np.asarray(contours[f"eye_{s}_{p}"])
                for s in ("r", "l")
                for p in ("upper", "lower", "pupil", "ball_upper", "lash")
                if f"eye_{s}_{p}" in contours
            ]
        )
    )
    vertices[moved] = (upright[moved] - centre) @ axes.T + centre


def _align_lid_columns(vertices: np.ndarray, contours: Mapping[str, Sequence[int]]) -> None:
    """:func:`align_lid_columns` on an upright face (image columns), in place."""
    for side in ("r", "l"):
        up = np.asarray(contours[f"eye_{side}_upper"])
        lo = np.asarray(contours[f"eye_{side}_lower"])
        pupil = contours[f"eye_{side}_pupil"][0]
        x0, x1 = vertices[up[0], 0], vertices[up[-1], 0]
        half = (len(up) - 1) // 2
        # (a pupil implausibly near a corner is held 20 % of the eye width inside it)
        lo_x, hi_x = sorted((x0 + 0.2 * (x1 - x0), x1 - 0.2 * (x1 - x0)))
        xp = float(np.clip(vertices[pupil, 0], lo_x, hi_x))
        xs = np.concatenate(
            [np.linspace(x0, xp, half + 1), np.linspace(xp, x1, len(up) - half)[1:]]
        )
        vertices[pupil, 0] = xp
        for chain in (up, lo):
            pts = vertices[chain]
            order = np.argsort(pts[:, 0])
            ys = np.interp(xs[1:-1], pts[order, 0], pts[order, 1])
            vertices[chain[1:-1]] = np.stack([xs[1:-1], ys], axis=1)
        ball = contours.get(f"eye_{side}_ball_upper")
        if ball is not None:  # the eyeball's edge twins sit exactly on the lid at rest
            vertices[np.asarray(ball[1:-1])] = vertices[up[1:-1]]
        lash = contours.get(f"eye_{side}_lash")
        above = contours.get(f"eye_{side}_above")
        if lash is not None and above is not None:
            # straight above each inner lid vertex, lash_share of the way up to the crease ring
            ring = vertices[np.asarray(above)]
            order = np.argsort(ring[:, 0])
            lid = vertices[up[1:-1]]
            crease_y = np.interp(lid[:, 0], ring[order, 0], ring[order, 1])
            share = float(template()["eyes"]["lash_share"])
            vertices[np.asarray(lash)] = np.stack(
                [lid[:, 0], lid[:, 1] + share * np.minimum(crease_y - lid[:, 1], 0.0)], axis=1
            )


def push_out_of_holes(
    vertices: np.ndarray,
    contours: Mapping[str, Sequence[int]],
    movable: np.ndarray,
    margin_px: float,
) -> None:
    """Move free vertices found inside the lip block or an eye block outside it (in place).

    On a new photo a landmark chosen as a fill vertex may fall inside the lip skin ring; it is
    pushed radially outward past the ring so the triangulation stays valid.
    """
    for poly_idx in block_polygons(contours):
        poly = vertices[poly_idx]
        c = poly.mean(axis=0)
        cand = np.flatnonzero(movable)
        for _ in range(20):
            inside = cand[polygon_contains(poly, vertices[cand])]
            near = cand[point_segment_distance(vertices[cand], poly) < margin_px]
            bad = np.union1d(inside, near)
            if bad.size == 0:
                break
            vertices[bad] = c + (vertices[bad] - c) * 1.08


def block_polygons(contours: Mapping[str, Sequence[int]]) -> list[np.ndarray]:
    """Vertex-index polygons of the explicitly triangulated blocks (lip skin ring, eyes)."""
    polys = []
    up, lo = contours["lip_skin_upper"], contours["lip_skin_lower"]
    polys.append(np.asarray(list(up) + list(lo[-2:0:-1])))
    for side in ("r", "l"):
        u, lw = contours[f"eye_{side}_upper"], contours[f"eye_{side}_lower"]
        polys.append(np.asarray(list(u) + list(lw[-2:0:-1])))
    return polys


# --------------------------------------------------------------------------- triangulation


def _strip(a: Sequence[int], b: Sequence[int], v: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangles of the band between two equally long vertex chains (shorter diagonal)."""
    tris = []
    for i in range(len(a) - 1):
        a0, a1, b0, b1 = a[i], a[i + 1], b[i], b[i + 1]
        if a0 == b0:
            tris.append((a0, a1, b1))
        elif a1 == b1:
            tris.append((a0, a1, b0))
        elif np.hypot(*(v[a0] - v[b1])) <= np.hypot(*(v[a1] - v[b0])):
            tris += [(a0, a1, b1), (a0, b1, b0)]
        else:
            tris += [(a0, a1, b0), (a1, b1, b0)]
    return tris


def eyeball_upper(contours: Mapping[str, Sequence[int]], side: str) -> Sequence[int]:
    """The upper edge of an eye's opening: the fixed eyeball twins of the upper lid if the mesh has
    them (``eye_{side}_ball_upper``), else the upper lid itself (meshes made before the lid layer).
    """
    return contours.get(f"eye_{side}_ball_upper", contours[f"eye_{side}_upper"])


def _eye_block(
    contours: Mapping[str, Sequence[int]], side: str, v: np.ndarray
) -> list[tuple[int, int, int]]:
    """The eye opening: quads between the lid columns (see :func:`align_lid_columns`).

    Its upper edge is :func:`eyeball_upper`: with the eyeball twins the opening never moves with the
    lid, and the lid skin (Delaunay triangles on the upper-lid vertices) covers it in a blink.

    The pupil sits on the middle column, between the middle upper and lower lid vertices; the two
    quads beside that column are fanned from it.
    """
    up, lo = list(eyeball_upper(contours, side)), list(contours[f"eye_{side}_lower"])
    pupil = contours[f"eye_{side}_pupil"][0]
    m = (len(up) - 1) // 2
    tris: list[tuple[int, int, int]] = []
    for q in range(len(up) - 1):
        if q == m - 1:
            ring = [up[q], up[q + 1], pupil, lo[q + 1], lo[q]]
        elif q == m:
            ring = [up[q], up[q + 1], lo[q + 1], lo[q], pupil]
        else:
            tris += _strip([up[q], up[q + 1]], [lo[q], lo[q + 1]], v)
            continue
        ring = [c for n, c in enumerate(ring) if c not in ring[:n]]  # corners are shared
        tris += [
            (pupil, ring[n], ring[(n + 1) % len(ring)])
            for n in range(len(ring))
            if pupil not in (ring[n], ring[(n + 1) % len(ring)])
        ]
    return tris


def triangulate(vertices: np.ndarray, contours: Mapping[str, Sequence[int]]) -> np.ndarray:
    """Triangles (T, 3) int32, all of positive signed area, covering the crop box.

    The lip block is triangulated as strips between consecutive rings (none across the mouth
    slit), each eye opening as quads between its lid columns (the pupil's quad as a fan; on the
    eyeball twins when the mesh has them, after which the lid skin's Delaunay triangles come, so
    renderers drawing in order draw the lid over the eye), everything else by Delaunay with those
    blocks removed. Raises :class:`FaceError` if the blocks' borders are not edges of the result
    or a vertex is left out (a badly placed mesh).
    """
    from scipy.spatial import Delaunay

    v = np.asarray(vertices, dtype=np.float64)
    tris: list[tuple[int, int, int]] = []
    inner_block: set[int] = set()
    for side in ("upper", "lower"):
        for r0, r1 in zip(LIP_RINGS[:-1], LIP_RINGS[1:], strict=True):
            a, b = contours[f"lip_{r0}_{side}"], contours[f"lip_{r1}_{side}"]
            tris += _strip(a, b, v)
            inner_block.update(a)
    for side in ("r", "l"):
        tris += _eye_block(contours, side, v)
        inner_block.add(contours[f"eye_{side}_pupil"][0])
        # the eyeball twins coincide with the lid at rest: not in the Delaunay triangulation
        inner_block.update(contours.get(f"eye_{side}_ball_upper", [])[1:-1])
    outside = np.array([i for i in range(len(v)) if i not in inner_block])
    dt = Delaunay(v[outside])
    out_tris = outside[dt.simplices]
    cent = v[out_tris].mean(axis=1)
    keep = np.ones(len(out_tris), bool)
    polys = block_polygons(contours)
    for poly in polys:
        keep &= ~polygon_contains(v[poly], cent)
    out_tris = out_tris[keep]
    # Drop slivers Qhull leaves along the straight box border.
    area = np.abs(signed_areas(v, out_tris))
    out_tris = out_tris[area > 1e-6]
    allt = np.concatenate([np.asarray(tris, dtype=np.int64).reshape(-1, 3), out_tris])
    # Orient every triangle positively.
    neg = signed_areas(v, allt) < 0
    allt[neg] = allt[neg][:, [0, 2, 1]]
    edges = {tuple(sorted(e)) for t in allt for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    for poly in polys:
        for i in range(len(poly)):
            e = tuple(sorted((int(poly[i]), int(poly[(i + 1) % len(poly)]))))
            if e not in edges:
                raise FaceError(
                    f"mesh placement failed: block border edge {e} is not in the triangulation "
                    "(the landmarks look badly placed); try a frontal photo with a closed mouth"
                )
    used = np.zeros(len(v), bool)
    used[allt.ravel()] = True
    if not used.all():
        raise FaceError(
            f"mesh placement failed: vertices {np.flatnonzero(~used)[:5].tolist()} are in no "
            "triangle (overlapping points); try a frontal photo"
        )
    return allt.astype(np.int32)


# --------------------------------------------------------------------------- FAPU, landmarks


def measure_fapu(vertices: np.ndarray, fp: Mapping[str, int]) -> dict[str, float]:
    """The five FAPU reference distances in pixels (mpeg4-fap.md section 1, 2D form).

    ``MNS0 = y(2.2) - y(9.15)``, ``MW0 = x(8.3) - x(8.4)``, ``ES0 = x(3.5) - x(3.6)``,
    ``ENS0 = y(9.15) - mean y(3.5, 3.6)``, ``IRISD0`` = mean of ``y(3.3) - y(3.1)`` and
    ``y(3.4) - y(3.2)``, with x and y in the face's own axes (x along the eye line, see
    :func:`ttvs.types.roll_of`). Raises :class:`FaceError` if one is not positive.
    """
    # measured in the face's own axes (the eye line), so a tilted photo gets the FAPU it would
    # have upright
    axes = rotation(roll_of(vertices, fp))
    p = {k: axes.T @ vertices[i] for k, i in fp.items()}
    fapu = {
        "MNS0": float(p["2.2"][1] - p["9.15"][1]),
        "MW0": float(p["8.3"][0] - p["8.4"][0]),
        "ENS0": float(p["9.15"][1] - 0.5 * (p["3.5"][1] + p["3.6"][1])),
        "ES0": float(p["3.5"][0] - p["3.6"][0]),
        "IRISD0": float(0.5 * ((p["3.3"][1] - p["3.1"][1]) + (p["3.4"][1] - p["3.2"][1]))),
    }
    bad = {k: round(x, 2) for k, x in fapu.items() if not x > 0}
    if bad:
        raise FaceError(
            f"face points give non-positive FAPU {bad}: the face must be frontal and upright, "
            "not mirrored (the face's left lip corner 8.3 on the image right)"
        )
    return fapu


def renderer_landmarks(
    vertices: np.ndarray, fp: Mapping[str, int], fapu: Mapping[str, float]
) -> dict[str, np.ndarray]:
    """Named pixel points the renderer needs at rest (all float64, shape (n, 2)).

    - ``mouth_center`` (1, 2): midpoint of the inner lip corners.
    - ``upper_teeth_edge`` / ``lower_teeth_edge`` (3, 2): right, middle, left point of the biting
      edges at rest; the upper edge sits 1 mm above the lip line (the relaxed upper lip hides
      the teeth), the lower 1 mm below it behind the upper (overbite). 1 mm ~ MW0 / 50.
    - ``upper_teeth_top`` (3, 2): the gum line, 10 mm above the upper edge.
    - ``pupils`` (2, 2): right (image left) then left pupil.
    """
    mm = fapu["MW0"] / 50.0
    c = 0.5 * (vertices[fp["2.4"]] + vertices[fp["2.5"]])
    mid = 0.5 * (vertices[fp["2.2"]] + vertices[fp["2.3"]])
    half_w = 0.36 * fapu["MW0"]
    xs = np.array([mid[0] - half_w, mid[0], mid[0] + half_w])
    line_y = np.array([c[1] + 0.5 * (mid[1] - c[1]), mid[1], c[1] + 0.5 * (mid[1] - c[1])])

    def row(dy: float) -> np.ndarray:
        return np.stack([xs, line_y + dy], axis=1)

    return {
        "mouth_center": c[None, :].copy(),
        "upper_teeth_edge": row(-1.0 * mm),
        "lower_teeth_edge": row(+1.0 * mm),
        "upper_teeth_top": row(-11.0 * mm),
        "pupils": np.stack([vertices[fp["3.6"]], vertices[fp["3.5"]]]),
    }
