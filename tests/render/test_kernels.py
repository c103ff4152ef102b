"""The compiled map loops against the vectorized (numpy / OpenCV) forms they replace."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy.spatial import Delaunay

from ttvs import face as face_mod
from ttvs.kernel.headpose import HEAD_COLUMNS, RAD_PER_AU, displacement
from ttvs.render import Renderer, kernels
from ttvs.render.head import GRID_PX, ITERATIONS
from ttvs.render.warp import affine_to_source, rasterize


def _reference_map(v, neutral, tris_mesh, tris, x0, y0, w, h, base_xy, fixed=True):
    """The map the numpy path made: rasterize + affine_to_source + scatter (then convertMaps)."""
    xy = base_xy.copy()
    sel = tris_mesh[tris]
    span_tri, row, start, stop = rasterize(v - (x0, y0), sel, w, h)
    aff = affine_to_source(v[sel], neutral[sel])
    for t, r, a, b in zip(span_tri, row, start, stop, strict=True):
        a_t = aff[t]
        first = (
            np.float32(a_t[0, 0] * (a + x0) + a_t[0, 1] * (r + y0) + a_t[0, 2]),
            np.float32(a_t[1, 0] * (a + x0) + a_t[1, 1] * (r + y0) + a_t[1, 2]),
        )
        off = np.arange(b - a, dtype=np.float32)
        xy[r, a:b, 0] = first[0] + np.float32(a_t[0, 0]) * off
        xy[r, a:b, 1] = first[1] + np.float32(a_t[1, 0]) * off
    return cv2.convertMaps(xy, None, cv2.CV_16SC2) if fixed else xy


@pytest.fixture(scope="module")
def mesh():
    rng = np.random.default_rng(7)
    g = np.stack(np.meshgrid(np.linspace(0, 90, 10), np.linspace(0, 90, 10)), -1).reshape(-1, 2)
    inner = (g > 0).all(1) & (g < 90).all(1)
    g[inner] += rng.uniform(-3.0, 3.0, (inner.sum(), 2))
    tris = Delaunay(g).simplices.astype(np.intp)
    moved = g.copy()
    moved[inner] += rng.uniform(-2.5, 2.5, (inner.sum(), 2))
    return g, moved, tris


@pytest.mark.parametrize("box", [(0, 0, 96, 96), (13, 21, 70, 88)])
def test_compiled_triangle_map_is_the_numpy_one_bit_for_bit(mesh, box):
    neutral, moved, tris_mesh = mesh
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    tris = np.arange(len(tris_mesh), dtype=np.intp)[::-1].copy()  # order matters where they meet
    gy, gx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
    want1, want2 = _reference_map(
        moved, neutral, tris_mesh, tris, x0, y0, w, h, np.dstack([gx, gy])
    )
    m1 = np.empty((h, w, 2), np.int16)
    m2 = np.empty((h, w), np.uint16)
    kernels.fill_identity(kernels.packed(m1), m2, x0, y0)
    kernels.fill_triangles(kernels.packed(m1), m2, moved, neutral, tris_mesh, tris, x0, y0)
    np.testing.assert_array_equal(m1, want1)
    np.testing.assert_array_equal(m2, want2)
    # the fused call gives the same
    f1, f2 = np.empty_like(m1), np.empty_like(m2)
    empty = np.zeros(0, np.int32), np.zeros(0, np.float32)
    kernels.fill_map(
        kernels.packed(f1), f2, np.zeros((0, 0, 2), np.float32), *empty, *empty,
        moved, neutral, tris_mesh, tris, x0, y0,
    )  # fmt: skip
    np.testing.assert_array_equal(f1, m1)
    np.testing.assert_array_equal(f2, m2)
    # and the float map of the still frame, unrounded
    xy = np.empty((h, w, 2), np.float32)
    kernels.fill_map(
        xy, None, np.zeros((0, 0, 2), np.float32), *empty, *empty,
        moved, neutral, tris_mesh, tris, x0, y0,
    )  # fmt: skip
    want = _reference_map(
        moved, neutral, tris_mesh, tris, x0, y0, w, h, np.dstack([gx, gy]), fixed=False
    )
    np.testing.assert_array_equal(xy, want)


def test_smooth_map_is_the_resized_field_within_a_32nd_of_a_pixel():
    rng = np.random.default_rng(1)
    n, size = 20, 20 * GRID_PX - 5
    disp = rng.uniform(-4, 4, (n, n, 2)).astype(np.float32)
    g = (np.arange(size) + 0.5) / GRID_PX - 0.5
    i = np.floor(g)
    wgt = g - i
    wgt[i < 0], i[i < 0] = 0.0, 0
    last = i >= n - 1
    i[last], wgt[last] = n - 2, 1.0
    cell, cell_w = i.astype(np.int32), wgt.astype(np.float32)
    x0, y0, x1, y1 = 7, 30, size, size - 11
    m1 = np.empty((y1 - y0, x1 - x0, 2), np.int16)
    m2 = np.empty((y1 - y0, x1 - x0), np.uint16)
    kernels.fill_smooth(kernels.packed(m1), m2, disp, cell, cell_w, cell, cell_w, x0, y0)
    # the old path: cv2.resize of the field (edges clamped), plus the pixel grid, convertMaps
    up = cv2.resize(disp, (n * GRID_PX, n * GRID_PX), interpolation=cv2.INTER_LINEAR)
    gy, gx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
    xy = np.dstack([gx, gy]) + up[y0:y1, x0:x1]
    w1, w2 = cv2.convertMaps(xy, None, cv2.CV_16SC2)
    got = m1 * 32 + np.stack([m2 & 31, m2 >> 5], -1)
    want = w1.astype(np.int64) * 32 + np.stack([w2 & 31, w2 >> 5], -1)
    assert np.abs(got - want).max() <= 1  # float rounding: at most one 1/32 px step
    assert (got == want).mean() > 0.999


def _old_field(hw, angles_au):
    """The coarse inversion as the numpy path did it (cv2.remap lookups of weight and depth)."""
    q = hw._q
    p = q.copy()
    for _ in range(ITERATIONS):
        g = ((p + 0.5) / GRID_PX - 0.5).astype(np.float32)
        w = cv2.remap(hw._w, g[..., 0], g[..., 1], cv2.INTER_LINEAR, None, cv2.BORDER_REPLICATE)
        d = cv2.remap(hw._d, g[..., 0], g[..., 1], cv2.INTER_LINEAR, None, cv2.BORDER_REPLICATE)
        p = q - displacement(p, w, d, hw._pivot, hw._axes, angles_au)
    return p - q


@pytest.fixture(scope="module")
def turned():
    face = face_mod.load_face()
    r = Renderer(face, size=256, head=face_mod.head_rig(face))
    return face, face_mod.deformer(face), r


def test_head_field_and_vertex_turn_match_the_displacement_formula(turned):
    face, deform, r = turned
    hw = r._head
    angles = np.array([3.0, -4.0, 2.5]) / RAD_PER_AU * np.pi / 180.0
    disp, box = hw.field(angles)
    np.testing.assert_allclose(disp, _old_field(hw, angles), atol=2e-3)  # px
    assert box is not None and box[2] > box[0] and box[3] > box[1]
    v = np.ascontiguousarray(deform(np.zeros(68)))
    v_out, v_fin = np.empty_like(v), np.empty_like(v)
    lips = np.array([3, 5, 8], dtype=np.intp)
    mean = hw.turn_vertices(v, r._offset, angles, v_out, v_fin, lips)
    np.testing.assert_allclose(v_out, r.to_output(v), atol=1e-9)
    np.testing.assert_allclose(v_fin - v_out, hw.vertex_shift(v_out, angles), atol=1e-9)
    np.testing.assert_allclose(mean, (v_fin - v_out)[lips].mean(axis=0), atol=1e-9)


def test_moving_triangles_kernel_matches_numpy(turned):
    face, deform, r = turned
    f = np.zeros(68)
    f[2], f[18] = 300.0, 600.0
    v = np.ascontiguousarray(deform(f))
    buf = np.empty(len(r._tris), np.intp)
    n = kernels.moving_triangles(v, r.neutral_photo, r._tris, buf)
    np.testing.assert_array_equal(buf[:n], r.moving_triangles(v))


def test_mouth_drawn_in_the_strided_view_equals_the_padded_canvas(turned, monkeypatch):
    face, deform, r = turned
    f = np.zeros(68)
    f[2], f[3], f[4] = 500.0, -100.0, -200.0  # an open mouth
    f[HEAD_COLUMNS] = np.array([2.0, 3.0, -2.0]) / RAD_PER_AU * np.pi / 180.0
    v = deform(f)
    fast = r.frame(v, f)
    assert fast.flags.c_contiguous and fast.shape == (256, 256, 3)
    monkeypatch.setattr(r, "_mouth_inside", lambda *a: False)
    np.testing.assert_array_equal(r.frame(v, f), fast)
