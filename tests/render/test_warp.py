"""The scanline rasterizer and the affine maps: exact partitions, exact maps."""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay

from ttvs.render.warp import TriangleWarper, affine_to_source, rasterize


def _coverage(v, tris, w, h):
    tri, row, start, stop = rasterize(v, tris, w, h)
    cov = np.zeros((h, w), np.int32)
    for r, a, b in zip(row, start, stop, strict=True):
        cov[r, a:b] += 1
    return cov, tri, row, start, stop


def test_jittered_mesh_partitions_the_square_exactly():
    # a Delaunay mesh of a jittered grid over [0, 60]^2 with the corners fixed: every pixel centre
    # inside the square belongs to exactly one triangle (no seams, no overlaps)
    rng = np.random.default_rng(3)
    g = np.stack(np.meshgrid(np.linspace(0, 60, 9), np.linspace(0, 60, 9)), -1).reshape(-1, 2)
    inner = (g > 0).all(1) & (g < 60).all(1)
    g[inner] += rng.uniform(-2.5, 2.5, (inner.sum(), 2))
    tris = Delaunay(g).simplices
    cov, *_ = _coverage(g, tris, 80, 80)
    assert cov[:60, :60].min() == 1 and cov[:60, :60].max() == 1
    assert cov[60:, :].sum() == 0 and cov[:, 60:].sum() == 0


def test_shared_edge_with_fractional_vertices_has_no_seam():
    v = np.array([[0.3, 0.2], [20.7, 1.1], [3.3, 17.9], [19.1, 18.6]])
    t = np.array([[0, 2, 1], [1, 2, 3]])
    cov, tri, *_ = _coverage(v, t, 32, 32)
    assert cov.max() == 1
    # pixels on both sides of the diagonal, each counted once; area close to the quad's area
    area = 0.5 * abs(np.cross(v[1] - v[0], v[2] - v[0])) + 0.5 * abs(
        np.cross(v[2] - v[1], v[3] - v[1])
    )
    assert abs(cov.sum() - area) < 0.1 * area
    assert set(np.unique(tri)) == {0, 1}


def test_spans_are_clipped_to_the_image():
    v = np.array([[-10.0, -10.0], [50.0, -10.0], [-10.0, 50.0]])
    _, row, start, stop = rasterize(v, np.array([[0, 2, 1]]), 16, 16)
    assert row.min() == 0 and row.max() == 15 and start.min() == 0 and stop.max() <= 16


def test_affine_maps_corners_onto_corners():
    rng = np.random.default_rng(0)
    dst = rng.uniform(0, 100, (50, 3, 2))
    src = rng.uniform(0, 100, (50, 3, 2))
    a = affine_to_source(dst, src)
    mapped = np.einsum("nij,nkj->nki", a[:, :, :2], dst) + a[:, None, :, 2]
    np.testing.assert_allclose(mapped, src, atol=1e-8)


def test_translated_triangle_moves_its_pixels():
    img = np.zeros((40, 40, 3), np.uint8)
    img[10:20, 10:20] = 200
    v = np.array(
        [[5.0, 5.0], [30.0, 5.0], [5.0, 30.0], [30.0, 30.0], [0, 0], [39, 0], [0, 39], [39, 39]]
    )
    tris = np.array([[0, 2, 1], [1, 2, 3]])
    w = TriangleWarper(img, v, tris)
    moved = v.copy()
    moved[:4] += [3.0, 2.0]  # whole quad shifted by an integer offset
    out = img.copy()
    box = w.warp(moved, out)
    assert box is not None
    # the square moved by (3, 2) inside the redrawn quad
    assert (out[12:22, 13:23] == 200).all()
    assert (out[25:30, 25:30] == 0).all()
