"""The head turn of a frame (FAPs 48-50): one backward map of the photo.

The head weights and depths of the rig's photo grid (:class:`~ttvs.kernel.headpose.HeadRig`) are
interpolated once onto a coarse grid of output pixels (every ``GRID_PX``). A frame then inverts
the forward displacement on that grid by fixed-point iteration (``p = q - F(p)``, converging fast
because the field is smooth and small) and upsamples the displacement bilinearly to every pixel
of the part that moves, straight into ``cv2.remap``'s fixed-point map
(:func:`ttvs.render.kernels.fill_smooth`); the renderer draws the FAP-deformed triangles into the
same map and samples the photo once with ``cv2.remap``. Backward mapping gives every output pixel
a source: no hole can open.
"""

from __future__ import annotations

import cv2
import numpy as np

from ttvs.kernel.headpose import HEAD_COLUMNS, RAD_PER_AU, HeadRig, displacement

GRID_PX = 16
ITERATIONS = 2
#: Smaller shifts (output px) are not resampled.
MIN_SHIFT_PX = 0.25
_NONE = np.zeros(0, dtype=np.intp)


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
        self._scale = float(scale)
        # per frame column (row): the coarse cell to its left (above) and the weight of the next
        # grid point; cv2.resize's bilinear rule (clamped to the edge points beyond them)
        g = (np.arange(self.size) + 0.5) / GRID_PX - 0.5
        i = np.floor(g)
        wgt = g - i
        if n == 1:  # a single grid point: the field is constant (upsampled from a 2 x 2 copy)
            i[:], wgt[:] = 0, 0.0
        else:
            wgt[i < 0], i[i < 0] = 0.0, 0
            last = i >= n - 1
            i[last], wgt[last] = n - 2, 1.0
        self._cell = np.ascontiguousarray(i, dtype=np.int32)
        self._cell_w = np.ascontiguousarray(wgt, dtype=np.float32)
        # per-frame buffers: the coarse displacement, the moving box, the fixed-point map
        self._disp = np.empty((n, n, 2), dtype=np.float32)
        self._box = np.empty(4, dtype=np.int64)
        self._maps = (
            np.empty(self.size * self.size * 2, dtype=np.int16),
            np.empty(self.size * self.size, dtype=np.uint16),
        )

    def field(self, angles_au: np.ndarray) -> tuple[np.ndarray, tuple[int, int, int, int] | None]:
        """The backward displacement at the coarse grid points, and the box of what moves.

        Returns
        -------
        disp : ndarray, float32, shape (n, n, 2)
            Source minus grid point (output px), after :data:`ITERATIONS` fixed-point steps
            (:func:`ttvs.render.kernels.head_field`; a buffer reused by the next call).
        box : tuple or None
            ``(x0, y0, x1, y1)`` (output px, exclusive ends) of the part that moves by more than
            :data:`MIN_SHIFT_PX`, with one coarse cell of margin (the background near the crop
            border has a weight near 0 and is not resampled); None when nothing does.
        """
        from ttvs.render import kernels  # numba: imported on the first turned frame

        angles = np.asarray(angles_au, dtype=np.float64) * RAD_PER_AU
        kernels.head_field(
            self._q, self._w, self._d, self._pivot, self._axes, angles, GRID_PX, ITERATIONS,
            MIN_SHIFT_PX, self._disp, self._box,
        )  # fmt: skip
        if self._box[0] < 0:
            return self._disp, None
        x0, y0, x1, y1 = (int(v) for v in self._box)
        return self._disp, (x0, y0, min(x1, self.size), min(y1, self.size))

    def source_map(
        self, angles_au: np.ndarray, draw: tuple | None = None
    ) -> tuple[np.ndarray, np.ndarray, tuple[int, int, int, int]] | None:
        """The backward map of the moving part of the frame, and that part's box.

        Parameters
        ----------
        angles_au : ndarray, shape (3,)
            FAPs 48-50.
        draw : tuple, optional
            ``(vertices, neutral, triangles, tris)``: triangles to draw over the smooth map (see
            :func:`ttvs.render.kernels.fill_triangles`), in the same pass.

        Returns
        -------
        (m1, m2, (x0, y0, x1, y1)) or None
            The map of the box in ``cv2.remap``'s fixed-point form (int16 ``(h, w, 2)`` and uint16
            ``(h, w)``, 1/32 px; views of buffers reused by the next call); each pixel's source is
            the pixel plus the bilinear upsampling of the coarse displacement (what
            ``cv2.resize`` of the grid gives). None when nothing moves by more than
            :data:`MIN_SHIFT_PX`.
        """
        from ttvs.render import kernels

        disp, box = self.field(angles_au)
        if box is None:
            return None
        x0, y0, x1, y1 = box
        if draw is not None and draw[3].size:
            # the whole of every drawn triangle: one clipped at the box's edge would end in a
            # seam there (the chin's triangles reach below the turning part at small angles, and
            # their vertices move by their own, exact shift, more than the field's there)
            p = draw[0][draw[2][draw[3]]].reshape(-1, 2)
            lo, hi = np.ceil(p.min(axis=0)), np.ceil(p.max(axis=0))
            x0, y0 = (int(min(max(a, 0), b)) for a, b in zip(lo, (x0, y0), strict=True))
            x1, y1 = (int(max(min(a, self.size), b)) for a, b in zip(hi, (x1, y1), strict=True))
            box = (x0, y0, x1, y1)
        if disp.shape[0] == 1:  # a single grid point: a constant field, upsampled from 2 x 2
            disp = np.repeat(np.repeat(disp, 2, axis=0), 2, axis=1)
        h, w = y1 - y0, x1 - x0
        m1 = self._maps[0][: h * w * 2].reshape(h, w, 2)
        m2 = self._maps[1][: h * w].reshape(h, w)
        if draw is None:
            kernels.fill_smooth(
                kernels.packed(m1), m2, disp, self._cell, self._cell_w, self._cell, self._cell_w,
                x0, y0,
            )  # fmt: skip
        else:
            vertices, neutral, triangles, tris = draw
            kernels.fill_map(
                kernels.packed(m1), m2, disp, self._cell, self._cell_w, self._cell, self._cell_w,
                vertices, neutral, triangles, tris, x0, y0,
            )  # fmt: skip
        return m1, m2, box

    def turn_vertices(
        self,
        vertices_photo: np.ndarray,
        offset: np.ndarray,
        angles_au: np.ndarray,
        v_out: np.ndarray,
        v_fin: np.ndarray,
        mean_of: np.ndarray = _NONE,
    ) -> tuple[float, float]:
        """Deformed vertices (photo px) -> output px before (``v_out``) and after the turn.

        ``v_out = (vertices_photo - offset + 0.5) scale - 0.5`` (the renderer's ``to_output``),
        ``v_fin = v_out +`` :meth:`vertex_shift` ``(v_out)``, in one compiled pass; both are
        float64 ``(V, 2)`` buffers filled in place. Returns the mean turn (output px) of the
        vertices ``mean_of``.
        """
        from ttvs.render import kernels

        return kernels.turn_vertices(
            vertices_photo, np.asarray(offset, dtype=np.float64), self._scale, self._wv, self._dv,
            self._pivot, self._axes, np.asarray(angles_au, dtype=np.float64) * RAD_PER_AU,
            v_out, v_fin, mean_of,
        )  # fmt: skip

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
        m1, m2, (x0, y0, x1, y1) = got
        out = image.copy()
        cv2.remap(
            image, m1, m2, cv2.INTER_LINEAR, dst=out[y0:y1, x0:x1], borderMode=cv2.BORDER_REPLICATE
        )
        return out
