"""Piecewise-affine warp of the triangles that move, at output resolution.

The photo and the neutral mesh are cropped and scaled to the output size once; every frame then
rasterizes only the moved triangles, builds the backward map of those pixels (each pixel takes the
affine map of the triangle that covers it, deformed -> neutral) over the bounding box of the moved
region, and samples the neutral image there with one ``cv2.remap``. Everything else is a copy of
the neutral image. :func:`rasterize` is the vectorized (numpy) form of the rule; the frame's map is
written by the compiled loop :func:`ttvs.render.kernels.fill_triangles`, which follows the same
rule with the same arithmetic.

Rasterization rule: the pixel with integer centre ``(c, r)`` belongs to a triangle when
``y0 <= r < y2`` and ``xl <= c < xr`` on that row, where the edge abscissae are computed from the
edge's endpoints in one canonical order. Two triangles that share an edge therefore split the
pixels along it exactly: no seams (pixels left out) and no double coverage.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["rasterize", "affine_to_source", "TriangleWarper"]

# the empty field given to kernels.fill_map for "no smooth field": each pixel maps to itself
_NO_FIELD = np.zeros((0, 0, 2), dtype=np.float32)
_NO_CELL = np.zeros(0, dtype=np.int32)
_NO_WEIGHT = np.zeros(0, dtype=np.float32)


def _sort_by_y(tri_xy: np.ndarray, tri_idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Order each triangle's corners by (y, vertex index): the canonical edge orientation."""
    key = tri_xy[:, :, 1] + 0.0  # (n, 3)
    # lexsort on (index, y): y first, ties broken by the vertex index so shared edges agree
    order = np.lexsort((tri_idx, key), axis=1)
    rows = np.arange(tri_xy.shape[0])[:, None]
    return tri_xy[rows, order], tri_idx[rows, order]


def rasterize(
    vertices: np.ndarray, triangles: np.ndarray, width: int, height: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Scanline spans of triangles on an integer pixel grid.

    Parameters
    ----------
    vertices : ndarray, float64, shape (V, 2)
        Vertex positions in output pixels (x right, y down; pixel centres at integers).
    triangles : ndarray, int, shape (n, 3)
        The triangles to rasterize (vertex indices).
    width, height : int
        Image size; spans are clipped to ``[0, width) x [0, height)``.

    Returns
    -------
    tri : ndarray, intp, shape (R,)
        For each span, its position in ``triangles``.
    row : ndarray, intp, shape (R,)
        The pixel row of each span.
    start, stop : ndarray, intp, shape (R,)
        First and one-past-last pixel column; ``stop > start`` for every returned span.

    Examples
    --------
    >>> v = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 4.0], [4.0, 4.0]])
    >>> t = np.array([[0, 2, 1], [1, 2, 3]])
    >>> tri, row, start, stop = rasterize(v, t, 8, 8)
    >>> int((stop - start).sum())  # the 4 x 4 square, each pixel exactly once
    16
    """
    n = triangles.shape[0]
    if n == 0:
        e = np.zeros(0, dtype=np.intp)
        return e, e, e, e
    idx = np.asarray(triangles, dtype=np.intp)
    p, _ = _sort_by_y(vertices[idx], idx)
    x0, y0 = p[:, 0, 0], p[:, 0, 1]
    x1, y1 = p[:, 1, 0], p[:, 1, 1]
    x2, y2 = p[:, 2, 0], p[:, 2, 1]
    r0 = np.clip(np.ceil(y0), 0, height).astype(np.intp)
    r1 = np.clip(np.ceil(y1), 0, height).astype(np.intp)
    r2 = np.clip(np.ceil(y2), 0, height).astype(np.intp)
    h = r2 - r0
    total = int(h.sum())
    if total == 0:
        e = np.zeros(0, dtype=np.intp)
        return e, e, e, e
    tri = np.repeat(np.arange(n, dtype=np.intp), h)
    first = np.cumsum(h) - h
    row = np.arange(total, dtype=np.intp) - np.repeat(first, h) + np.repeat(r0, h)
    yc = row.astype(np.float64)
    # long edge 0 -> 2 (never horizontal for a triangle with rows)
    ax, ay, bx, by = x0[tri], y0[tri], x2[tri], y2[tri]
    xa = ax + (yc - ay) * ((bx - ax) / (by - ay))
    # short edge: 0 -> 1 above the middle corner, 1 -> 2 from it on
    upper = row < r1[tri]
    sx0 = np.where(upper, x0[tri], x1[tri])
    sy0 = np.where(upper, y0[tri], y1[tri])
    sx1 = np.where(upper, x1[tri], x2[tri])
    sy1 = np.where(upper, y1[tri], y2[tri])
    with np.errstate(divide="ignore", invalid="ignore"):
        xb = sx0 + (yc - sy0) * ((sx1 - sx0) / (sy1 - sy0))
    xl = np.minimum(xa, xb)
    xr = np.maximum(xa, xb)
    start = np.clip(np.ceil(xl), 0, width).astype(np.intp)
    stop = np.clip(np.ceil(xr), 0, width).astype(np.intp)
    keep = stop > start
    return tri[keep], row[keep], start[keep], stop[keep]


def affine_to_source(dst: np.ndarray, src: np.ndarray) -> np.ndarray:
    """Affine maps taking each destination triangle onto its source triangle.

    Parameters
    ----------
    dst, src : ndarray, float64, shape (n, 3, 2)
        Corner positions (pixels) of the deformed and the neutral triangles.

    Returns
    -------
    ndarray, float64, shape (n, 2, 3)
        ``src_xy = A[:, :, :2] @ dst_xy + A[:, :, 2]``. Degenerate (zero-area) destination
        triangles get the map of their first corner's translation.

    Examples
    --------
    >>> d = np.array([[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]])
    >>> affine_to_source(d, d + 2.0).round(6).tolist()
    [[[1.0, 0.0, 2.0], [0.0, 1.0, 2.0]]]
    """
    d0 = dst[:, 0]
    e1 = dst[:, 1] - d0
    e2 = dst[:, 2] - d0
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    ok = np.abs(det) > 1e-12
    inv_det = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    # inverse of [e1 e2] (columns)
    i00 = e2[:, 1] * inv_det
    i01 = -e2[:, 0] * inv_det
    i10 = -e1[:, 1] * inv_det
    i11 = e1[:, 0] * inv_det
    s0 = src[:, 0]
    f1 = src[:, 1] - s0
    f2 = src[:, 2] - s0
    # M = [f1 f2] @ inv([e1 e2])
    m00 = f1[:, 0] * i00 + f2[:, 0] * i10
    m01 = f1[:, 0] * i01 + f2[:, 0] * i11
    m10 = f1[:, 1] * i00 + f2[:, 1] * i10
    m11 = f1[:, 1] * i01 + f2[:, 1] * i11
    m00 = np.where(ok, m00, 1.0)
    m11 = np.where(ok, m11, 1.0)
    t0 = s0[:, 0] - (m00 * d0[:, 0] + m01 * d0[:, 1])
    t1 = s0[:, 1] - (m10 * d0[:, 0] + m11 * d0[:, 1])
    return np.stack([np.stack([m00, m01, t0], 1), np.stack([m10, m11, t1], 1)], 1)


class TriangleWarper:
    """Warps the moved triangles of a mesh from a neutral image, at that image's resolution.

    Parameters
    ----------
    image : ndarray, uint8, shape (H, W, 3)
        The neutral image (already cropped and scaled to the output).
    vertices : ndarray, float64, shape (V, 2)
        Neutral vertex positions in this image's pixels.
    triangles : ndarray, int, shape (T, 3)
        The mesh's triangles.

    Notes
    -----
    The backward map is written by compiled loops (:mod:`ttvs.render.kernels`) straight into the
    fixed-point form ``cv2.remap`` samples fastest, in buffers allocated once; the map is the
    same as the vectorized :func:`rasterize` + :func:`affine_to_source` would give.
    """

    def __init__(self, image: np.ndarray, vertices: np.ndarray, triangles: np.ndarray) -> None:
        self.image = np.ascontiguousarray(image)
        self.height, self.width = image.shape[:2]
        self.neutral = np.asarray(vertices, dtype=np.float64)
        self.triangles = np.asarray(triangles, dtype=np.intp)
        # map buffers for any box of the frame (a box's map is a C-contiguous prefix of them)
        self._buf1 = np.empty(self.height * self.width * 2, dtype=np.int16)
        self._buf2 = np.empty(self.height * self.width, dtype=np.uint16)
        self._xy = np.empty(self.height * self.width * 2, dtype=np.float32)

    def maps(self, w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
        """Scratch fixed-point maps for a ``w x h`` box: int16 ``(h, w, 2)`` and uint16 ``(h, w)``.

        They are views of buffers the warper reuses: valid until its next call.
        """
        return (
            self._buf1[: h * w * 2].reshape(h, w, 2),
            self._buf2[: h * w].reshape(h, w),
        )

    def moving_triangles(self, vertices: np.ndarray, tol_px: float = 1e-6) -> np.ndarray:
        """Indices of the triangles with at least one vertex away from its neutral position."""
        moved = np.abs(vertices - self.neutral).max(axis=1) > tol_px
        return np.flatnonzero(moved[self.triangles].any(axis=1))

    def fill_source(
        self,
        vertices: np.ndarray,
        tris: np.ndarray,
        m1: np.ndarray,
        m2: np.ndarray,
        x0: int,
        y0: int,
    ) -> None:
        """Write the source (neutral) position of every pixel of triangles ``tris`` into a map.

        Parameters
        ----------
        vertices : ndarray, float64, shape (V, 2)
            Vertex positions in output pixels (where the triangles are drawn).
        tris : ndarray of int
            The triangles to draw (in this order: a later one overwrites an earlier one).
        m1 : ndarray, int16, shape (h, w, 2), C-contiguous
        m2 : ndarray, uint16, shape (h, w), C-contiguous
            The fixed-point backward map (``cv2.convertMaps``' ``CV_16SC2`` form) of the output box
            whose top-left pixel is ``(x0, y0)``; the pixels inside the triangles get their
            triangle's affine map, the others are left as they are.
        """
        if tris.size == 0:
            return
        vertices = np.ascontiguousarray(vertices, dtype=np.float64)
        tris = np.ascontiguousarray(tris, dtype=np.intp)
        from ttvs.render import kernels  # numba: imported on the first frame that needs it

        kernels.fill_triangles(
            kernels.packed(m1), m2, vertices, self.neutral, self.triangles, tris, int(x0), int(y0)
        )

    def box(self, vertices: np.ndarray, tris: np.ndarray) -> tuple[int, int, int, int] | None:
        """The pixel box ``(x0, y0, x1, y1)`` (exclusive ends) that holds every pixel of ``tris``.

        A pixel's centre ``(c, r)`` is in a triangle only if ``ceil(min x) <= c < ceil(max x)``
        (and alike in y), so the box of the corners, rounded up, holds all of them. None if empty.
        """
        p = vertices[self.triangles[tris]].reshape(-1, 2)
        lo = np.ceil(p.min(axis=0))
        hi = np.ceil(p.max(axis=0))
        x0, x1 = (int(min(max(c, 0), self.width)) for c in (lo[0], hi[0]))
        y0, y1 = (int(min(max(c, 0), self.height)) for c in (lo[1], hi[1]))
        if x1 <= x0 or y1 <= y0:
            return None
        return x0, y0, x1, y1

    def warp(
        self, vertices: np.ndarray, out: np.ndarray, tris: np.ndarray | None = None
    ) -> tuple[int, int, int, int] | None:
        """Draw the moved triangles of ``vertices`` into ``out`` (a copy of the neutral image).

        Parameters
        ----------
        vertices : ndarray, float64, shape (V, 2)
            Deformed vertex positions in output pixels.
        out : ndarray, uint8, shape (H, W, 3)
            Receives the warped pixels; pixels outside the moved triangles are left as they are
            if ``out`` holds the neutral image there (the box is redrawn, those pixels from
            themselves).
        tris : ndarray of int, optional
            The triangles to warp (default: :meth:`moving_triangles`).

        Returns
        -------
        tuple or None
            The box ``(x0, y0, x1, y1)`` (exclusive ends) that was redrawn, None when nothing moved.
        """
        if tris is None:
            tris = self.moving_triangles(vertices)
        if tris.size == 0:
            return None
        box = self.box(vertices, tris)
        if box is None:
            return None
        from ttvs.render import kernels

        x0, y0, x1, y1 = box
        h, w = y1 - y0, x1 - x0
        xy = self._xy[: h * w * 2].reshape(h, w, 2)
        vertices = np.ascontiguousarray(vertices, dtype=np.float64)
        tris = np.ascontiguousarray(tris, dtype=np.intp)
        # pixels outside the triangles map to themselves (an empty field: the identity); a
        # float map (the still frame as it always was: OpenCV samples float maps exactly, fixed
        # point to 1/32 px, which moves a pixel by a level here and there)
        kernels.fill_map(
            xy, None, _NO_FIELD, _NO_CELL, _NO_WEIGHT, _NO_CELL, _NO_WEIGHT,
            vertices, self.neutral, self.triangles, tris, x0, y0,
        )  # fmt: skip
        cv2.remap(
            self.image,
            xy,
            None,
            cv2.INTER_LINEAR,
            dst=out[y0:y1, x0:x1],
            borderMode=cv2.BORDER_REPLICATE,
        )
        return box
