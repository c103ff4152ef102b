"""RGB -> planar 4:2:0 YUV with sharp-YUV chroma in one compiled pass per plane (numba).

The same arithmetic as the OpenCV version it replaced (``video.rgb_to_yuv420p``'s float32
passes: 2 x 2 means, the chroma matrix, three refinement steps against the decoder's bilinear
upsampling, luma chosen against the upsampled chroma), written as loops over the frame so no
full-size float temporary is made: 0.3 ms per 512 x 512 frame instead of 1.5-2.4. Results
differ from the OpenCV passes by at most one level on a few pixels (float32 sums in another
order); ``tests/export/test_video_chroma.py`` checks both against the full-resolution reference.

Compiled code is cached next to this file (``cache=True``); the functions release the GIL
(``nogil``), so the encoder thread converts while the renderer draws the next frame.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["convert"]

_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}
#: float32 x + 1.5 * 2**23 - 1.5 * 2**23 rounds to an integer, half to even, as cvRound does
_MAGIC = np.float32(1.5 * 2**23)
#: a decoder's bilinear 2x upsampling followed by the 2 x 2 mean, per axis (edge repeated)
_B_SIDE, _B_MID = np.float32(0.125), np.float32(0.75)
#: bilinear 2x upsampling weights of the nearer and the farther half-resolution sample
_NEAR, _FAR = np.float32(0.75), np.float32(0.25)


@numba.njit(inline="always")
def _u8(v):
    """float32 -> uint8, saturated and rounded half to even (OpenCV's ``saturate_cast``)."""
    v = min(max(v, np.float32(0.0)), np.float32(255.0))
    return np.uint8(np.int32((v + _MAGIC) - _MAGIC))


@numba.njit(inline="always")
def _blur_row(src, dst):
    """``dst = [1/8, 3/4, 1/8] * src`` along one row, the edge sample repeated."""
    n = src.size
    if n == 1:
        dst[0] = src[0]
        return
    dst[0] = _B_SIDE * (src[0] + src[1]) + _B_MID * src[0]
    for j in range(1, n - 1):
        dst[j] = _B_SIDE * (src[j - 1] + src[j + 1]) + _B_MID * src[j]
    dst[n - 1] = _B_SIDE * (src[n - 2] + src[n - 1]) + _B_MID * src[n - 1]


@numba.njit(**_JIT)
def _refine(c, c_box, tmp, iterations):
    """``iterations`` sharp-YUV steps ``c <- c_box + c - blur(c)`` in place, (h2, w2) float32.

    ``blur`` is the separable [1/8, 3/4, 1/8] filter with the edge sample repeated.
    """
    h2 = c.shape[0]
    for _ in range(iterations):
        for i in range(h2):
            _blur_row(c[i], tmp[i])
        for i in range(h2):
            up, mid, down = tmp[max(i - 1, 0)], tmp[i], tmp[min(i + 1, h2 - 1)]
            ci, bi = c[i], c_box[i]
            for j in range(ci.size):
                ci[j] = bi[j] + (ci[j] - (_B_SIDE * (up[j] + down[j]) + _B_MID * mid[j]))


@numba.njit(**_JIT)
def _box(rgb, m, cb_box, cr_box):
    """The chroma of each 2 x 2 block's mean RGB (chroma is linear: the mean's is the means')."""
    h, w = rgb.shape[0], rgb.shape[1]
    h2, w2 = h // 2, w // 2
    flat = rgb.reshape(h, w * 3)
    quarter = np.float32(0.25)
    m00, m01, m02, m10, m11, m12 = m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2]
    for i in range(h2):
        a, b = flat[2 * i], flat[2 * i + 1]
        ub, vb = cb_box[i], cr_box[i]
        for j in range(w2):
            k = 6 * j
            r = np.float32(a[k]) + np.float32(a[k + 3]) + np.float32(b[k]) + np.float32(b[k + 3])
            g = np.float32(a[k + 1]) + np.float32(a[k + 4])
            g += np.float32(b[k + 1]) + np.float32(b[k + 4])
            bl = np.float32(a[k + 2]) + np.float32(a[k + 5])
            bl += np.float32(b[k + 2]) + np.float32(b[k + 5])
            r *= quarter
            g *= quarter
            bl *= quarter
            ub[j] = m00 * r + m01 * g + m02 * bl
            vb[j] = m10 * r + m11 * g + m12 * bl


@numba.njit(**_JIT)
def _convert(rgb, m, luma_w, k_b, k_r, iterations, out, bufs, wide):
    h, w = rgb.shape[0], rgb.shape[1]
    h2, w2 = h // 2, w // 2
    cb_box, cr_box, cb, cr, tmp, c_luma = bufs[0], bufs[1], bufs[2], bufs[3], bufs[4], bufs[5]
    _box(rgb, m, cb_box, cr_box)
    cb[:] = cb_box
    cr[:] = cr_box
    _refine(cb, cb_box, tmp, iterations)
    _refine(cr, cr_box, tmp, iterations)
    planes = out[h:].reshape(2, h2, w2)
    off = np.float32(128.0)
    for i in range(h2):
        pu, pv, ui, vi, li = planes[0, i], planes[1, i], cb[i], cr[i], c_luma[i]
        for j in range(w2):
            pu[j] = _u8(ui[j] + off)
            pv[j] = _u8(vi[j] + off)
            li[j] = k_b * ui[j] + k_r * vi[j]
    _luma(rgb, luma_w, c_luma, iterations > 0, out[:h], wide)


@numba.njit(**_JIT)
def _luma(rgb, luma_w, c_luma, correct, out, wide):
    """The Y plane: each pixel's luma, minus (``correct``) the chroma's share of it after the
    decoder's upsampling (bilinear, centre-sited: 3/4 of the nearer half-resolution sample,
    1/4 of the farther; ``wide`` (H / 2, W) scratch holds the rows upsampled along x)."""
    h, w = rgb.shape[0], rgb.shape[1]
    h2, w2 = c_luma.shape
    flat = rgb.reshape(h, w * 3)
    wr, wg, wb, w0 = luma_w[0], luma_w[1], luma_w[2], luma_w[3]
    if correct:
        for i in range(h2):
            src, dst = c_luma[i], wide[i]
            dst[0] = src[0]
            for j in range(w2 - 1):
                dst[2 * j + 1] = _NEAR * src[j] + _FAR * src[j + 1]
                dst[2 * j + 2] = _NEAR * src[j + 1] + _FAR * src[j]
            dst[w - 1] = src[w2 - 1]
    for y in range(h):
        src, dst = flat[y], out[y]
        i = y // 2
        near, far = wide[i], wide[max(i - 1, 0) if y % 2 == 0 else min(i + 1, h2 - 1)]
        if correct:
            for x in range(w):
                k = 3 * x
                lum = wr * np.float32(src[k]) + wg * np.float32(src[k + 1])
                lum += wb * np.float32(src[k + 2]) + w0
                dst[x] = _u8(lum - (_NEAR * near[x] + _FAR * far[x]))
        else:
            for x in range(w):
                k = 3 * x
                lum = wr * np.float32(src[k]) + wg * np.float32(src[k + 1])
                dst[x] = _u8(lum + (wb * np.float32(src[k + 2]) + w0))


def convert(
    rgb: np.ndarray,
    chroma_m: np.ndarray,
    luma_w: np.ndarray,
    k_b: float,
    k_r: float,
    iterations: int,
    bufs: np.ndarray,
) -> np.ndarray:
    """One frame: uint8 ``(H, W, 3)`` RGB (H, W even) -> uint8 ``(H * 3 // 2, W)`` Y, U, V.

    ``chroma_m`` (2, 3) float32 maps RGB to scaled Cb, Cr; ``luma_w`` (4,) float32 are the
    luma weights of R, G, B and the offset; ``k_b``, ``k_r`` the luma share of the scaled
    chroma; ``bufs`` float32 ``(6, H / 2, W / 2)`` scratch.
    With ``iterations`` 0 the chroma is the plain 2 x 2 mean and the luma not corrected.
    """
    h, w = rgb.shape[:2]
    out = np.empty((h * 3 // 2, w), dtype=np.uint8)
    wide = np.empty((h // 2, w), np.float32)  # the luma correction upsampled along x
    _convert(
        rgb, chroma_m, luma_w, np.float32(k_b), np.float32(k_r), int(iterations), out, bufs, wide
    )
    return out
