"""Compiled per-pixel loops of a frame (numba): the backward map in OpenCV's fixed-point form.

A frame's backward map is written straight into the two arrays ``cv2.remap`` takes for its
fastest bilinear path (``CV_16SC2`` + ``CV_16UC1``, what ``cv2.convertMaps`` makes from a float
map): ``m1[r, c] = (ix >> 5, iy >> 5)`` and ``m2[r, c] = (iy & 31) * 32 + (ix & 31)`` with
``ix = rint(32 x)``, ``iy = rint(32 y)`` (1/32 px, rounding half to even as OpenCV does). Writing
them directly saves the float map, its conversion and the numpy temporaries of a vectorized
scatter; the arithmetic per pixel is the same as before (float64 span starts, float32 steps),
so the triangles' pixels get bit-identical maps.

This module imports numba, which costs about 0.25 s: it is imported on a renderer's first frame,
not with :mod:`ttvs.render`. Compiled code is cached next to this file (``cache=True``), so only
the first run after an install compiles (about 2 s).
"""

from __future__ import annotations

import sys

import numba
import numpy as np

__all__ = [
    "fill_triangles",
    "fill_identity",
    "fill_map",
    "fill_smooth",
    "head_field",
    "moving_triangles",
    "packed",
    "turn_vertices",
]

_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}
#: float32 x + 1.5 * 2**23 - 1.5 * 2**23 rounds x to an integer, half to even (|x| < 2**22),
#: as OpenCV's cvRound does, in a form the compiler vectorizes (np.rint may not be)
_MAGIC = np.float32(1.5 * 2**23)
# m1's two int16 (x, y) of a pixel are written as one uint32
_X_SHIFT, _Y_SHIFT = (0, 16) if sys.byteorder == "little" else (16, 0)


def packed(m1: np.ndarray) -> np.ndarray:
    """The int16 ``(h, w, 2)`` map ``m1`` (C-contiguous) as uint32 ``(h, w)``: one word a pixel."""
    return m1.view(np.uint32).reshape(m1.shape[:2])


@numba.njit(inline="always")
def _put(f1, f2, i, x, y):
    """Store float32 source position ``(x, y)`` of map pixel ``i`` (flat index).

    Fixed point into ``f1`` (uint32) and ``f2`` (uint16), or, when ``f2`` is None, as the float
    pair ``f1[2 i], f1[2 i + 1]`` of a float32 map (the compiler drops the other branch).
    """
    if f2 is None:
        f1[i * np.uint64(2)] = x
        f1[i * np.uint64(2) + np.uint64(1)] = y
    else:
        ix = np.int32((x * np.float32(32.0) + _MAGIC) - _MAGIC)
        iy = np.int32((y * np.float32(32.0) + _MAGIC) - _MAGIC)
        f1[i] = np.uint32(
            (np.uint32((ix >> 5) & 0xFFFF) << _X_SHIFT)
            | (np.uint32((iy >> 5) & 0xFFFF) << _Y_SHIFT)
        )
        f2[i] = np.uint16(((iy & 31) << 5) | (ix & 31))


#: columns of a triangle's setup row (:func:`_setup`)
_A00, _A01, _A02, _A10, _A11, _A12 = 0, 1, 2, 3, 4, 5
_AX, _AY, _MX, _MY, _K_LONG, _K_UP, _K_LOW, _R0, _R1, _R2 = 6, 7, 8, 9, 10, 11, 12, 13, 14, 15


@numba.njit(**_JIT)
def _setup(vertices, neutral, triangles, tris, y0, y1):
    """Per triangle: its affine map deformed -> neutral, its corners by y, its rows in ``[y0, y1)``.

    The same float64 formulas as :func:`ttvs.render.warp.affine_to_source` (term by term) and
    :func:`ttvs.render.warp.rasterize` (corners ordered by ``(y, vertex index)``, rows
    ``ceil(y_top) <= r < ceil(y_bottom)``), so the pixel sets and the maps are the same.
    """
    out = np.empty((tris.shape[0], 16), dtype=np.float64)
    for k in range(tris.shape[0]):
        t = tris[k]
        i0, i1, i2 = triangles[t, 0], triangles[t, 1], triangles[t, 2]
        d0x, d0y = vertices[i0, 0], vertices[i0, 1]
        e1x, e1y = vertices[i1, 0] - d0x, vertices[i1, 1] - d0y
        e2x, e2y = vertices[i2, 0] - d0x, vertices[i2, 1] - d0y
        det = e1x * e2y - e1y * e2x
        ok = abs(det) > 1e-12
        inv_det = 1.0 / det if ok else 0.0
        n00, n01 = e2y * inv_det, -e2x * inv_det
        n10, n11 = -e1y * inv_det, e1x * inv_det
        s0x, s0y = neutral[i0, 0], neutral[i0, 1]
        f1x, f1y = neutral[i1, 0] - s0x, neutral[i1, 1] - s0y
        f2x, f2y = neutral[i2, 0] - s0x, neutral[i2, 1] - s0y
        a00 = f1x * n00 + f2x * n10 if ok else 1.0
        a01 = f1x * n01 + f2x * n11
        a10 = f1y * n00 + f2y * n10
        a11 = f1y * n01 + f2y * n11 if ok else 1.0
        out[k, _A00], out[k, _A01] = a00, a01
        out[k, _A02] = s0x - (a00 * d0x + a01 * d0y)
        out[k, _A10], out[k, _A11] = a10, a11
        out[k, _A12] = s0y - (a10 * d0x + a11 * d0y)
        o0, o1, o2 = i0, i1, i2
        if (vertices[o1, 1] < vertices[o0, 1]) or (vertices[o1, 1] == vertices[o0, 1] and o1 < o0):
            o0, o1 = o1, o0
        if (vertices[o2, 1] < vertices[o1, 1]) or (vertices[o2, 1] == vertices[o1, 1] and o2 < o1):
            o1, o2 = o2, o1
            if (vertices[o1, 1] < vertices[o0, 1]) or (
                vertices[o1, 1] == vertices[o0, 1] and o1 < o0
            ):
                o0, o1 = o1, o0
        ax, ay = vertices[o0, 0], vertices[o0, 1]
        mx, my = vertices[o1, 0], vertices[o1, 1]
        bx, by = vertices[o2, 0], vertices[o2, 1]
        out[k, _AX], out[k, _AY], out[k, _MX], out[k, _MY] = ax, ay, mx, my
        out[k, _K_LONG] = (bx - ax) / (by - ay)
        out[k, _K_UP] = (mx - ax) / (my - ay)
        out[k, _K_LOW] = (bx - mx) / (by - my)
        out[k, _R0] = min(max(np.ceil(ay), y0), y1)
        out[k, _R1] = min(max(np.ceil(my), y0), y1)
        out[k, _R2] = min(max(np.ceil(by), y0), y1)
    return out


@numba.njit(**_JIT)
def _spans(f1, f2, w, setup, t, rb0, rb1, x0, y0):
    """Draw frame rows ``[rb0, rb1)`` of set-up triangle ``t`` (:func:`_setup`) into the map.

    ``f1``, ``f2`` are the map's flat views and ``w`` its width: no array views are made per row
    (each one costs a reference count update, more than a short span's pixels).
    """
    r_start = max(int(setup[t, _R0]), rb0)
    r_stop = min(int(setup[t, _R2]), rb1)
    if r_stop <= r_start:
        return
    r1 = int(setup[t, _R1])
    a00, a01, a02 = setup[t, _A00], setup[t, _A01], setup[t, _A02]
    a10, a11, a12 = setup[t, _A10], setup[t, _A11], setup[t, _A12]
    ax, ay, mx, my = setup[t, _AX], setup[t, _AY], setup[t, _MX], setup[t, _MY]
    k_long, k_up, k_low = setup[t, _K_LONG], setup[t, _K_UP], setup[t, _K_LOW]
    step_x = np.float32(a00)
    step_y = np.float32(a10)
    for r in range(r_start, r_stop):
        yc = float(r)
        xa = ax + (yc - ay) * k_long
        if r < r1:
            xb = ax + (yc - ay) * k_up
        else:
            xb = mx + (yc - my) * k_low
        xl = min(xa, xb)
        xr = max(xa, xb)
        c0 = int(min(max(np.ceil(xl), x0), x0 + w))
        c1 = int(min(max(np.ceil(xr), x0), x0 + w))
        if c1 <= c0:
            continue
        xs = float(c0)
        fx = np.float32(a00 * xs + a01 * yc + a02)
        fy = np.float32(a10 * xs + a11 * yc + a12)
        base = np.uint64((r - y0) * w + c0 - x0)  # unsigned: no negative-index wraparound
        for k in range(c1 - c0):
            off = np.float32(np.int32(k))
            _put(f1, f2, base + np.uint64(k), fx + step_x * off, fy + step_y * off)


@numba.njit(**_JIT)
def fill_triangles(m1, m2, vertices, neutral, triangles, tris, x0, y0):
    """Rasterize triangles into the map, each pixel getting its triangle's affine source.

    Parameters
    ----------
    m1 : ndarray, uint32, shape (h, w)
        The ``CV_16SC2`` half of the map, :func:`packed`.
    m2 : ndarray, uint16, shape (h, w)
        The map of the output box whose top-left pixel is ``(x0, y0)`` (frame pixels).
    vertices, neutral : ndarray, float64, shape (V, 2)
        Where the triangles are drawn (frame pixels; clipped to the box) and where their pixels
        are taken from.
    triangles : ndarray, intp, shape (T, 3)
        The mesh.
    tris : ndarray, intp, shape (n,)
        The triangles to draw, in this order (a later one overwrites an earlier one).
    x0, y0 : int
        The box's corner.

    Notes
    -----
    The same rule and the same float64 formulas as :func:`ttvs.render.warp.rasterize` (pixel
    ``(c, r)`` is inside when ``y_top <= r < y_bottom`` and ``xl <= c < xr``) and
    :func:`ttvs.render.warp.affine_to_source`: the pixel sets and the maps are the same.
    """
    h, w = m2.shape
    setup = _setup(vertices, neutral, triangles, tris, y0, y0 + h)
    f1, f2 = m1.reshape(-1), m2.reshape(-1)
    for k in range(setup.shape[0]):
        _spans(f1, f2, w, setup, k, y0, y0 + h, x0, y0)


@numba.njit(**_JIT)
def head_field(q, wg, dg, pivot, axes, angles, grid_px, iterations, min_shift, disp, box):
    """The head's backward displacement on the coarse grid, and the box of what moves.

    Parameters
    ----------
    q : ndarray, float64, shape (n, n, 2)
        The grid points (output px).
    wg, dg : ndarray, float32, shape (n, n)
        Head weight and depth (output px) at the grid points.
    pivot : ndarray, float64, shape (2,)
    axes : ndarray, float64, shape (2, 2)
    angles : ndarray, float64, shape (3,)
        Pitch, yaw, roll in radians.
    grid_px : int
        Grid spacing (px); point ``k`` sits at pixel ``(k + 0.5) grid_px - 0.5``.
    iterations : int
        Fixed-point iterations ``p = q - F(p)`` (``F`` the forward displacement, the weight and
        depth looked up bilinearly where ``p`` lies, the grid's edge values repeated beyond it).
    min_shift : float
        Points moving less (px, either axis) do not count as moving.
    disp : ndarray, float32, shape (n, n, 2)
        Receives ``p - q``.
    box : ndarray, int64, shape (4,)
        Receives ``(x0, y0, x1, y1)`` (px, exclusive ends; one grid cell of margin, clipped to
        ``[0, n grid_px)``), or all -1 when nothing moves.

    Notes
    -----
    ``F`` is :func:`ttvs.kernel.headpose.displacement` written out.
    """
    n = q.shape[0]
    pitch, yaw, roll = angles[0], angles[1], angles[2]
    cr, sr = np.cos(-roll), np.sin(-roll)
    sh_x = axes[0, 0] * yaw + axes[0, 1] * pitch
    sh_y = axes[1, 0] * yaw + axes[1, 1] * pitch
    px, py = pivot[0], pivot[1]
    g = float(grid_px)
    rmin, rmax, cmin, cmax = n, -1, n, -1
    for i in range(n):
        for j in range(n):
            qx, qy = q[i, j, 0], q[i, j, 1]
            x, y = qx, qy
            for _ in range(iterations):
                gx = (x + 0.5) / g - 0.5
                gy = (y + 0.5) / g - 0.5
                jx = int(np.floor(gx))
                iy = int(np.floor(gy))
                ax = gx - jx
                ay = gy - iy
                xa, xb = min(max(jx, 0), n - 1), min(max(jx + 1, 0), n - 1)
                ya, yb = min(max(iy, 0), n - 1), min(max(iy + 1, 0), n - 1)
                wt = (1.0 - ay) * ((1.0 - ax) * wg[ya, xa] + ax * wg[ya, xb]) + ay * (
                    (1.0 - ax) * wg[yb, xa] + ax * wg[yb, xb]
                )
                dp = (1.0 - ay) * ((1.0 - ax) * dg[ya, xa] + ax * dg[ya, xb]) + ay * (
                    (1.0 - ax) * dg[yb, xa] + ax * dg[yb, xb]
                )
                rx, ry = x - px, y - py
                dx = (cr * rx - sr * ry - rx + sh_x * dp) * wt
                dy = (sr * rx + cr * ry - ry + sh_y * dp) * wt
                x, y = qx - dx, qy - dy
            disp[i, j, 0] = x - qx
            disp[i, j, 1] = y - qy
            if abs(x - qx) > min_shift or abs(y - qy) > min_shift:
                rmin, rmax = min(rmin, i), max(rmax, i)
                cmin, cmax = min(cmin, j), max(cmax, j)
    if rmax < 0:
        box[:] = -1
        return
    size = n * grid_px
    box[0] = max(0, (cmin - 1) * grid_px)
    box[1] = max(0, (rmin - 1) * grid_px)
    box[2] = min(size, (cmax + 2) * grid_px)
    box[3] = min(size, (rmax + 2) * grid_px)


@numba.njit(**_JIT)
def fill_identity(m1, m2, x0, y0):
    """Every pixel of the box maps onto itself (frame pixel ``(x0 + c, y0 + r)``)."""
    _identity(m1.reshape(-1), m2.reshape(-1), m2.shape[1], x0, y0, 0, m2.shape[0])


@numba.njit(**_JIT)
def _identity(f1, f2, w, x0, y0, r_begin, r_end):
    for r in range(r_begin, r_end):
        base = np.uint64(r * w)
        if f2 is None:
            yr = np.float32(y0 + r)
            for c in range(w):
                _put(f1, f2, base + np.uint64(c), np.float32(x0 + c), yr)
        else:
            hi = np.uint32(np.uint32(y0 + r) << _Y_SHIFT)
            for c in range(w):
                f1[base + np.uint64(c)] = hi | (np.uint32(x0 + c) << _X_SHIFT)
                f2[base + np.uint64(c)] = 0


@numba.njit(**_JIT)
def fill_smooth(m1, m2, disp, col_i, col_w, row_i, row_w, x0, y0):
    """A smooth map: each pixel plus the bilinear upsampling of a coarse displacement field.

    Parameters
    ----------
    m1, m2 : ndarray
        The map of the box with top-left frame pixel ``(x0, y0)`` (see :func:`fill_triangles`).
    disp : ndarray, float32, shape (n, n, 2)
        Displacement (source minus pixel, output px) at the coarse grid points, ``n >= 2``.
    col_i, row_i : ndarray, int32, shape (size,)
        Per frame column / row: the coarse cell to its left / above, at most ``n - 2``.
    col_w, row_w : ndarray, float32, shape (size,)
        The bilinear weight of the next grid point (0 or 1 where the field is clamped at the
        edge).
    x0, y0 : int
        The box's corner.

    Notes
    -----
    Separable: the coarse rows are first interpolated to the box's columns (n x w values), then
    each pixel row blends two of those rows, a contiguous loop the compiler vectorizes.
    """
    hx, hy = _columns(disp, col_i, col_w, x0, m2.shape[1])
    _rows(m1.reshape(-1), m2.reshape(-1), m2.shape[1], hx, hy, row_i, row_w, x0, y0, 0, m2.shape[0])


@numba.njit(**_JIT)
def _columns(disp, col_i, col_w, x0, w):
    """The coarse rows of ``disp`` interpolated to the frame columns ``[x0, x0 + w)``."""
    n = disp.shape[0]
    hx = np.empty((n, w), dtype=np.float32)
    hy = np.empty((n, w), dtype=np.float32)
    for k in range(n):
        for c in range(w):
            j = col_i[x0 + c]
            a = col_w[x0 + c]
            hx[k, c] = disp[k, j, 0] + a * (disp[k, j + 1, 0] - disp[k, j, 0])
            hy[k, c] = disp[k, j, 1] + a * (disp[k, j + 1, 1] - disp[k, j, 1])
    return hx, hy


@numba.njit(**_JIT)
def _rows(f1, f2, w, hx, hy, row_i, row_w, x0, y0, r_begin, r_end):
    """Map rows ``[r_begin, r_end)`` of the box at ``(x0, y0)``: two coarse rows blended."""
    xs = np.empty(w, dtype=np.float32)
    for c in range(w):
        xs[c] = np.float32(x0 + c)
    hxf, hyf = hx.reshape(-1), hy.reshape(-1)
    for r in range(r_begin, r_end):
        i = row_i[y0 + r]
        b = row_w[y0 + r]
        yr = np.float32(y0 + r)
        base = np.uint64(r * w)
        o0 = np.uint64(i * w)
        o1 = np.uint64((i + 1) * w)
        for c in range(w):
            u = np.uint64(c)
            x = xs[u] + (hxf[o0 + u] + b * (hxf[o1 + u] - hxf[o0 + u]))
            y = yr + (hyf[o0 + u] + b * (hyf[o1 + u] - hyf[o0 + u]))
            _put(f1, f2, base + u, x, y)


@numba.njit(**_JIT)
def turn_vertices(
    v_photo, offset, scale, weights, depth, pivot, axes, angles, v_out, v_fin, mean_of
):
    """Deformed vertices in output pixels, before and after the head turn.

    Parameters
    ----------
    v_photo : ndarray, float64, shape (V, 2)
        Deformed vertices, photo pixels.
    offset : ndarray, float64, shape (2,)
        The crop's corner (photo px); ``v_out = (v_photo - offset + 0.5) scale - 0.5``.
    scale : float
        Output px per photo px.
    weights, depth : ndarray, float64, shape (V,)
        Head weight and depth (output px) per vertex.
    pivot : ndarray, float64, shape (2,)
    axes : ndarray, float64, shape (2, 2)
    angles : ndarray, float64, shape (3,)
        Pitch, yaw, roll (radians).
    v_out, v_fin : ndarray, float64, shape (V, 2)
        Receive the vertices without and with the turn (:func:`ttvs.kernel.headpose.displacement`
        written out).
    mean_of : ndarray, intp, shape (m,)
        Vertices whose mean turn ``v_fin - v_out`` is returned (0, 0 if empty).

    Returns
    -------
    (float, float)
    """
    pitch, yaw, roll = angles[0], angles[1], angles[2]
    cr, sr = np.cos(-roll), np.sin(-roll)
    sh_x = axes[0, 0] * yaw + axes[0, 1] * pitch
    sh_y = axes[1, 0] * yaw + axes[1, 1] * pitch
    for k in range(v_photo.shape[0]):
        x = (v_photo[k, 0] - offset[0] + 0.5) * scale - 0.5
        y = (v_photo[k, 1] - offset[1] + 0.5) * scale - 0.5
        v_out[k, 0] = x
        v_out[k, 1] = y
        rx, ry = x - pivot[0], y - pivot[1]
        v_fin[k, 0] = x + (cr * rx - sr * ry - rx + sh_x * depth[k]) * weights[k]
        v_fin[k, 1] = y + (sr * rx + cr * ry - ry + sh_y * depth[k]) * weights[k]
    mx, my = 0.0, 0.0
    for k in mean_of:
        mx += v_fin[k, 0] - v_out[k, 0]
        my += v_fin[k, 1] - v_out[k, 1]
    m = max(mean_of.shape[0], 1)
    return mx / m, my / m


@numba.njit(**_JIT)
def moving_triangles(vertices, neutral, triangles, out):
    """Write the indices of the triangles with a vertex off its neutral position into ``out``.

    Returns the count (``out[:count]`` are the indices, ascending).
    """
    nv = vertices.shape[0]
    moved = np.empty(nv, dtype=np.bool_)
    for k in range(nv):
        moved[k] = vertices[k, 0] != neutral[k, 0] or vertices[k, 1] != neutral[k, 1]
    count = 0
    for t in range(triangles.shape[0]):
        if moved[triangles[t, 0]] or moved[triangles[t, 1]] or moved[triangles[t, 2]]:
            out[count] = t
            count += 1
    return count


@numba.njit(**_JIT)
def fill_map(m1, m2, disp, col_i, col_w, row_i, row_w, vertices, neutral, triangles, tris, x0, y0):
    """The whole backward map of a box: smooth field (or identity) with the triangles over it.

    :func:`fill_smooth` (``disp`` of shape ``(n, n, 2)``, ``n >= 2``; the other arguments as
    there) or, when ``disp`` has no rows, :func:`fill_identity`, then :func:`fill_triangles`
    (``vertices`` to ``tris``), in one call. With ``m2`` None, ``m1`` is a float32 map
    ``(h, w, 2)`` (``cv2.remap``'s ``CV_32FC2``) and receives the same positions unrounded.
    """
    h, w = m1.shape[0], m1.shape[1]
    smooth = disp.shape[0] >= 2
    setup = _setup(vertices, neutral, triangles, tris, y0, y0 + h)
    f1 = m1.reshape(-1)
    f2 = None if m2 is None else m2.reshape(-1)
    if smooth:
        hx, hy = _columns(disp, col_i, col_w, x0, w)
        _rows(f1, f2, w, hx, hy, row_i, row_w, x0, y0, 0, h)
    else:
        _identity(f1, f2, w, x0, y0, 0, h)
    for k in range(setup.shape[0]):
        _spans(f1, f2, w, setup, k, y0, y0 + h, x0, y0)
