"""The upper eyelids' skin, drawn over the eye with an anti-aliased lash line.

A face mesh with eyeball twins (``eye_{side}_ball_upper``, see :mod:`ttvs.face.mesh`) keeps the eye
opening still in a blink: only the lid skin above the lash line (the triangles on the moving
upper-lid and lash-row vertices) slides down over it. Those triangles are warped in a second pass,
after the rest of the mesh, and blended in with an alpha that is the pixel's coverage by the lid
along its lower edge: ``clip(0.5 + d, 0, 1)`` with ``d`` the signed distance (output pixels,
positive inside the lid) from the pixel centre to the lash-line polyline. Away from the lash line
the alpha is 1 on the pixels the lid covers (the second pass simply replaces them), so the edge
is smooth at any output size instead of stair-stepped, and nothing else changes. For the fringe
pixels just below the edge the lid is warped with its lash line one output pixel lower, so there
is lid texture to blend.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ttvs.render.warp import rasterize
from ttvs.types import Face

__all__ = ["LidLayer", "lash_alpha", "lid_skin_triangles"]


def lid_skin_triangles(triangles: np.ndarray, contours: Mapping[str, Sequence[int]]) -> np.ndarray:
    """Indices of the triangles of the upper lids' skin: those on a moving upper-lid or lash vertex.

    With eyeball twins (``eye_{side}_ball_upper``) these triangles lie above the lash line and, in a
    blink, slide down over the eye opening, which stays where it is: they are drawn after
    (over) the rest of the mesh. Empty for meshes without twins.
    """
    lid: set[int] = set()
    for side in ("r", "l"):
        if f"eye_{side}_ball_upper" in contours:
            lid.update(int(i) for i in contours[f"eye_{side}_upper"][1:-1])
            lid.update(int(i) for i in contours.get(f"eye_{side}_lash", ()))
    if not lid:
        return np.zeros(0, dtype=np.intp)
    t = np.asarray(triangles)
    return np.flatnonzero(np.isin(t, list(lid)).any(axis=1))


def lash_alpha(xs: np.ndarray, ys: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Coverage by the lid above a lash line, for a grid of pixel centres.

    Parameters
    ----------
    xs : ndarray, shape (w,)
        Pixel-centre columns (output pixels).
    ys : ndarray, shape (h,)
        Pixel-centre rows.
    line : ndarray, shape (n, 2)
        The lash line (lower edge of the lid), points ordered by x.

    Returns
    -------
    ndarray, float32, shape (h, w)
        ``clip(0.5 + d, 0, 1)``, ``d`` = signed distance to the line (positive above it), measured
        across the line's local direction; 1 outside the line's x range (no edge there).

    Examples
    --------
    >>> a = lash_alpha(np.arange(3.0), np.arange(4.0), np.array([[0.0, 1.2], [2.0, 1.2]]))
    >>> [round(float(x), 2) for x in a[:, 1]]
    [1.0, 0.7, 0.0, 0.0]
    """
    lx, ly = line[:, 0], line[:, 1]
    y_line = np.interp(xs, lx, ly)
    slope = np.interp(xs, 0.5 * (lx[1:] + lx[:-1]), np.diff(ly) / np.maximum(np.diff(lx), 1e-9))
    d = (y_line[None, :] - ys[:, None]) / np.sqrt(1.0 + slope[None, :] ** 2)
    a = np.clip(0.5 + d, 0.0, 1.0)
    a[:, (xs < lx[0]) | (xs > lx[-1])] = 1.0
    return a.astype(np.float32)


class LidLayer:
    """The lid-skin triangles of one face and how to draw them over a warped frame.

    Parameters
    ----------
    face : Face
        A face whose mesh may have eyeball twins; without them :attr:`triangles` is empty and
        :meth:`draw` does nothing (older meshes close the eye opening itself).
    """

    def __init__(self, face: Face) -> None:
        tris = np.asarray(face.triangles, dtype=np.intp)
        self.triangles = lid_skin_triangles(tris, face.contours)
        self.is_lid = np.zeros(len(tris), dtype=bool)
        self.is_lid[self.triangles] = True
        self._eyes = []  # per eye: (lash line ordered by neutral x, vertices of its lid skin)
        for side in ("r", "l"):
            if f"eye_{side}_ball_upper" not in face.contours:
                continue
            chain = np.asarray(face.contours[f"eye_{side}_upper"], dtype=np.intp)
            chain = chain[np.argsort(np.asarray(face.vertices)[chain, 0])]
            moving = [*face.contours[f"eye_{side}_upper"][1:-1]]
            moving += list(face.contours.get(f"eye_{side}_lash", ()))
            mine = tris[self.triangles][np.isin(tris[self.triangles], moving).any(axis=1)]
            self._eyes.append((chain, np.unique(mine)))
        lash = [int(i) for chain, _ in self._eyes for i in chain[1:-1]]
        self._lash_line = np.asarray(lash, dtype=np.intp)
        self._layer: np.ndarray | None = None  # scratch frame of the lid pass (reused)
        self._covered: np.ndarray | None = None  # its coverage mask, all 0 between frames

    def draw(self, warper, out: np.ndarray, vertices_out: np.ndarray, tris: np.ndarray) -> None:
        """Warp the moved lid triangles ``tris`` (indices into the mesh) over ``out``, in place.

        Parameters
        ----------
        warper : ttvs.render.warp.TriangleWarper
            The frame's warper (neutral image and mesh at output resolution).
        out : ndarray, uint8, shape (H, W, 3)
            The frame with the rest of the mesh already warped.
        vertices_out : ndarray, float64, shape (V, 2)
            Deformed vertices in output pixels.
        tris : ndarray of int
            Moved lid triangles.
        """
        if tris.size == 0:
            return
        v = vertices_out.copy()
        v[self._lash_line, 1] += 1.0  # texture for the anti-aliased fringe below the lash line
        if self._layer is None or self._layer.shape != out.shape:
            self._layer = np.empty_like(out)
            self._covered = np.zeros(out.shape[:2], dtype=np.float32)
        layer, covered = self._layer, self._covered
        box = warper.warp(v, layer, tris)  # (writes only its bounding box)
        if box is None:
            return
        h, w = out.shape[:2]
        # The warper redraws its whole bounding box, so only the pixels its triangles cover are
        # the lid: elsewhere the frame keeps what the first pass drew (alpha 0).
        _, row, start, stop = rasterize(v, np.asarray(warper.triangles)[tris], w, h)
        length = stop - start
        first = np.cumsum(length) - length
        cols = np.arange(int(length.sum())) - np.repeat(first, length) + np.repeat(start, length)
        rows = np.repeat(row, length)
        covered[rows, cols] = 1.0
        for chain, skin in self._eyes:
            p = vertices_out[skin]
            x0, y0 = (int(max(np.floor(c) - 2, 0)) for c in p.min(axis=0))
            x1, y1 = (
                int(min(np.ceil(c) + 3, lim)) for c, lim in zip(p.max(axis=0), (w, h), strict=True)
            )
            if x1 <= x0 or y1 <= y0:
                continue
            line = vertices_out[chain]
            line = line[np.argsort(line[:, 0])]
            a = lash_alpha(
                np.arange(x0, x1, dtype=np.float64), np.arange(y0, y1, dtype=np.float64), line
            )
            a *= covered[y0:y1, x0:x1]
            region = out[y0:y1, x0:x1].astype(np.float32)
            region += a[..., None] * (layer[y0:y1, x0:x1].astype(np.float32) - region)
            out[y0:y1, x0:x1] = (region + 0.5).astype(np.uint8)
        covered[rows, cols] = 0.0  # clean for the next frame
