"""The head turn of a frame (FAPs 48-50): one backward map of the photo.

The head weights and depths of the rig's photo grid (:class:`~ttvs.kernel.headpose.HeadRig`) are
interpolated once onto a coarse grid of output pixels (every ``GRID_PX``). A frame then inverts
the forward displacement on that grid by fixed-point iteration (``p = q - F(p)``, converging fast
because the field is smooth and small) and upsamples the source positions bilinearly to every
pixel; the renderer draws the FAP-deformed triangles into the same map and samples the photo once
with ``cv2.remap``. Backward mapping gives every output pixel a source: no hole can open.
"""

from __future__ import annotations

import cv2
import numpy as np

from ttvs.kernel.headpose import HEAD_COLUMNS, HeadRig, displacement

GRID_PX = 16
ITERATIONS = 2
#: Smaller shifts (output px) are not resampled.
MIN_SHIFT_PX = 0.25


class HeadWarper:
    """Turns rendered frames of one face at one output size.

    Parameters
    ----------
    rig : HeadRig
        Weights and depths per vertex, pivot in photo pixels.
    neutral_out : ndarray, shape (V, 2)
        The neutral mesh in output pixels.
    triangles : ndarray, shape (T, 3)
    size : int
        Output side in pixels.
    scale : float
        Output pixels per photo pixel (depths and the pivot are converted with it).
    to_output : callable
        Photo pixels -> output pixels.
    """

    def __init__(self, rig: HeadRig, neutral_out, triangles, size: int, scale: float, to_output):
        self.size = int(size)
        n = -(-self.size // GRID_PX)  # ceil
        # grid point k sits at pixel (k + 0.5) G - 0.5, so that cv2.resize by G lands on pixels
        pos = (np.arange(n) + 0.5) * GRID_PX - 0.5
        self._n = n
        gx, gy = np.meshgrid(pos, pos)
        self._q = np.stack([gx, gy], axis=-1)  # (n, n, 2) output px
        # weight and depth at the grid points: bilinear in the rig's photo grid
        origin = np.asarray(to_output(np.zeros((1, 2))), dtype=np.float64)[0]
        photo = (self._q - origin) / scale  # output px -> photo px (to_output is affine)
        fx = np.interp(photo[..., 0], rig.grid_x, np.arange(rig.grid_x.size))
        fy = np.interp(photo[..., 1], rig.grid_y, np.arange(rig.grid_y.size))
        for name, grid, k in (("_w", rig.grid_weights, 1.0), ("_d", rig.grid_depth_px, scale)):
            g = np.ascontiguousarray(grid, dtype=np.float32) * np.float32(k)
            val = cv2.remap(
                g, fx.astype(np.float32), fy.astype(np.float32), cv2.INTER_LINEAR, None,
                cv2.BORDER_REPLICATE,
            )  # fmt: skip
            setattr(self, name, np.ascontiguousarray(val, dtype=np.float32))
        self._pivot = np.asarray(to_output(np.asarray(rig.pivot)[None]), dtype=np.float64)[0]
        self._axes = np.asarray(rig.axes, dtype=np.float64)
        self._wv = np.asarray(rig.weights, dtype=np.float64)
        self._dv = np.asarray(rig.depth_px, dtype=np.float64) * scale
        by, bx = np.mgrid[0 : self.size, 0 : self.size].astype(np.float32)
        base = np.stack([bx, by], axis=-1)
        # Bilinear upsampling of absolute source positions is exact for the linear part of the
        # map except in the half-cell strips along the border, where cv2.resize clamps: there the
        # correction base - resize(base) is added back (it does not depend on the frame).
        self._corr = base - self._upsample(self._q.astype(np.float32))
        # it is exactly zero inside [r0, r1) x [c0, c1): only the strips outside are added
        nz_r = np.flatnonzero(np.abs(self._corr).max(axis=(1, 2)) > 0)
        nz_c = np.flatnonzero(np.abs(self._corr).max(axis=(0, 2)) > 0)
        inner_r = np.setdiff1d(np.arange(self.size), nz_r)
        inner_c = np.setdiff1d(np.arange(self.size), nz_c)
        self._corr_inner = (
            (int(inner_r[0]), int(inner_r[-1]) + 1, int(inner_c[0]), int(inner_c[-1]) + 1)
            if inner_r.size
            and inner_c.size
            and not np.any(self._corr[inner_r[0] : inner_r[-1] + 1, inner_c[0] : inner_c[-1] + 1])
            else (0, 0, 0, 0)
        )

    def _upsample(self, coarse: np.ndarray) -> np.ndarray:
        full = cv2.resize(
            coarse, (self._n * GRID_PX, self._n * GRID_PX), interpolation=cv2.INTER_LINEAR
        )
        return full[: self.size, : self.size]

    def field(self, angles_au: np.ndarray) -> np.ndarray:
        """Source position of every coarse grid point, float32 ``(n, n, 2)`` (output px)."""
        q = self._q
        p = q.copy()
        for _ in range(ITERATIONS):
            # W and D where the source point p lies (grid coordinates of p: (p + 0.5) / G - 0.5)
            g = ((p + 0.5) / GRID_PX - 0.5).astype(np.float32)
            w = cv2.remap(
                self._w, g[..., 0], g[..., 1], cv2.INTER_LINEAR, None, cv2.BORDER_REPLICATE
            )
            d = cv2.remap(
                self._d, g[..., 0], g[..., 1], cv2.INTER_LINEAR, None, cv2.BORDER_REPLICATE
            )
            p = q - displacement(p, w, d, self._pivot, self._axes, angles_au)
        return p.astype(np.float32)

    def source_map(
        self, angles_au: np.ndarray
    ) -> tuple[np.ndarray, tuple[int, int, int, int]] | None:
        """The backward map of the moving part of the frame, and that part's box.

        Returns
        -------
        (xy, (x0, y0, x1, y1)) or None
            ``xy``: float32 ``(y1 - y0, x1 - x0, 2)`` source positions (output px); None when
            nothing moves by more than :data:`MIN_SHIFT_PX`.
        """
        src = self.field(angles_au)
        # Only the part of the frame that moves by more than a quarter pixel is resampled (the
        # background near the crop border has a weight near 0): one coarse cell of margin.
        moved = np.abs(src - self._q).max(axis=-1) > MIN_SHIFT_PX
        if not moved.any():
            return None
        rows, cols = np.flatnonzero(moved.any(axis=1)), np.flatnonzero(moved.any(axis=0))
        y0, y1 = max(0, (rows[0] - 1) * GRID_PX), min(self.size, (rows[-1] + 2) * GRID_PX)
        x0, x1 = max(0, (cols[0] - 1) * GRID_PX), min(self.size, (cols[-1] + 2) * GRID_PX)
        # upsample only the coarse cells around the box (one cell of margin each side, where
        # there is one): inside the margin bilinear resizing of the block equals resizing the
        # whole grid, and at the frame's edge both clamp alike
        r0, c0 = max(0, y0 // GRID_PX - 1), max(0, x0 // GRID_PX - 1)
        r1, c1 = min(self._n, -(-y1 // GRID_PX) + 1), min(self._n, -(-x1 // GRID_PX) + 1)
        block = np.ascontiguousarray(src[r0:r1, c0:c1])
        full = cv2.resize(
            block, ((c1 - c0) * GRID_PX, (r1 - r0) * GRID_PX), interpolation=cv2.INTER_LINEAR
        )
        oy, ox = y0 - r0 * GRID_PX, x0 - c0 * GRID_PX
        xy = np.ascontiguousarray(full[oy : oy + (y1 - y0), ox : ox + (x1 - x0)])
        self._add_corr(xy, x0, y0, x1, y1)
        return xy, (x0, y0, x1, y1)

    def _add_corr(self, xy: np.ndarray, x0: int, y0: int, x1: int, y1: int) -> None:
        """``xy += corr`` over the box, touching only the border strips where it is not 0."""
        ir0, ir1, ic0, ic1 = self._corr_inner
        corr = self._corr
        # rows above / below the zero block: the whole box width
        for r_a, r_b in ((y0, min(y1, ir0)), (max(y0, ir1), y1)):
            if r_b > r_a:
                xy[r_a - y0 : r_b - y0] += corr[r_a:r_b, x0:x1]
        # rows beside it: the columns left / right of the block
        r_a, r_b = max(y0, ir0), min(y1, ir1)
        if r_b > r_a:
            for c_a, c_b in ((x0, min(x1, ic0)), (max(x0, ic1), x1)):
                if c_b > c_a:
                    xy[r_a - y0 : r_b - y0, c_a - x0 : c_b - x0] += corr[r_a:r_b, c_a:c_b]

    def vertex_shift(self, vertices_out: np.ndarray, angles_au: np.ndarray) -> np.ndarray:
        """Forward displacement (output px) of mesh vertices (given in output px), exact."""
        return displacement(
            vertices_out, self._wv, self._dv, self._pivot, self._axes, np.asarray(angles_au)
        )

    def warp(self, image: np.ndarray, fap_values: np.ndarray) -> np.ndarray:
        """``image`` (the frame in the neutral head pose) with the head turned by FAPs 48-50."""
        angles = np.asarray(fap_values, dtype=np.float64)[HEAD_COLUMNS]
        if not np.any(angles):
            return image
        got = self.source_map(angles)
        if got is None:
            return image
        xy, (x0, y0, x1, y1) = got
        m1, m2 = cv2.convertMaps(xy, None, cv2.CV_16SC2)
        out = image.copy()
        cv2.remap(
            image, m1, m2, cv2.INTER_LINEAR, dst=out[y0:y1, x0:x1], borderMode=cv2.BORDER_REPLICATE
        )
        return out
