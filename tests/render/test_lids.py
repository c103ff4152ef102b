"""Eyelids of skin (issue 8, item 5): a blink slides the upper lid over a still eye.

Measured on the deformed mesh and on rendered frames at 512 and 1024 px, on the default face and on
a fitted face (man-047 from its hand-placed points): no triangle collapses or folds at the blink
peak, the eye opening does not move with the upper lid, the lid's skin covers the iris at the
peak, and the lid's lower edge is anti-aliased (its rendered position follows the geometric lash
line to a fraction of a pixel, where a hard raster edge would be off by up to half a pixel).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from ttvs.face import deformer, fit, load_face
from ttvs.face.mesh import signed_areas
from ttvs.render.lids import lash_alpha, lid_skin_triangles
from ttvs.render.renderer import Renderer
from ttvs.types import N_FAPS

POINTS = Path(__file__).resolve().parents[1] / "data" / "face" / "man-047-points.json"


def blink(closure: float, upper_share: float = 0.92) -> np.ndarray:
    """FAPs 19-22 of a blink at ``closure`` (0-1), shared as ttvs.fap.blink does."""
    v = np.zeros(N_FAPS)
    v[18] = v[19] = upper_share * 1024.0 * closure
    v[20] = v[21] = (1.0 - upper_share) * 1024.0 * closure
    return v


@pytest.fixture(scope="module", params=["default", "man-047"])
def face(request, shared):
    if request.param == "default":
        return load_face()
    return fit(shared / "faces" / "man-047.jpg", points=POINTS)


@pytest.mark.parametrize("size", [512, 1024])
@pytest.mark.parametrize("values", [blink(1.0), blink(1.0, upper_share=1.0), blink(0.5)])
def test_no_triangle_collapses_at_the_blink_peak(face, size, values):
    r = Renderer(face, size=size)
    v = r.to_output(deformer(face)(values))
    area = signed_areas(v, face.triangles)  # output px^2
    # Before the lid layer, 32 triangles of the eye openings had zero area at the peak.
    assert area.min() > 1.0 * (size / 512) ** 2, area.min()


def test_the_eye_opening_stays_while_the_lid_slides(face):
    d = deformer(face)
    v = d(blink(1.0, upper_share=1.0))
    rest = np.asarray(face.vertices)
    for side in ("r", "l"):
        ball = list(face.contours[f"eye_{side}_ball_upper"])
        lid = list(face.contours[f"eye_{side}_upper"])
        pupil = face.contours[f"eye_{side}_pupil"][0]
        assert np.array_equal(v[ball], rest[ball])  # the eyeball's edge never moves
        assert np.array_equal(v[pupil], rest[pupil])
        # ... while the lid's lash line comes down onto the lower lid
        lo = list(face.contours[f"eye_{side}_lower"])
        assert np.abs(v[lid[1:-1], 1] - rest[lo[1:-1], 1]).max() < 0.5
        # and the lash row above it moves by as much (the lashes travel whole)
        lash = list(face.contours[f"eye_{side}_lash"])
        np.testing.assert_allclose(v[lash] - rest[lash], v[lid[1:-1]] - rest[lid[1:-1]])
    # the lid-skin triangles are the ones that move with FAPs 19/20
    moved = np.abs(d(blink(1.0, 1.0)) - rest).max(axis=1) > 0
    lid_tris = lid_skin_triangles(face.triangles, face.contours)
    assert moved[face.triangles[lid_tris]].any(axis=1).all()


def test_the_lid_covers_the_iris_at_the_peak():
    f = load_face()  # blue eyes: the iris is bluer than red, skin is redder than blue
    r = Renderer(f, size=512)
    d = deformer(f)
    for label in ("3.5", "3.6"):
        c = np.round(r.to_output(f.vertices[f.feature_points[label]])).astype(int)
        rad = max(2, int(0.25 * f.fapu["IRISD0"] * r.scale))

        def blueness(img, c=c, rad=rad):
            patch = img[c[1] - rad : c[1] + rad + 1, c[0] - rad : c[0] + rad + 1].astype(float)
            return float((patch[..., 2] - patch[..., 0]).mean())

        assert blueness(r.neutral_frame()) > 5
        peak = r.frame(d(blink(1.0)), blink(1.0))
        assert blueness(peak) < -10  # lid skin, not a squashed iris


def test_lash_alpha_is_the_pixel_coverage():
    # A horizontal line at y = 10.3: pixel centre 10 is 0.8 covered, 11 is not.
    a = lash_alpha(np.arange(5.0), np.arange(8.0, 13.0), np.array([[0.0, 10.3], [4.0, 10.3]]))
    np.testing.assert_allclose(a[:, 2], [1.0, 1.0, 0.8, 0.0, 0.0], atol=1e-6)
    # A sloped line: the distance is measured across it.
    b = lash_alpha(np.array([2.0]), np.array([2.0]), np.array([[0.0, 0.0], [4.0, 4.0]]))
    assert float(b[0, 0]) == pytest.approx(0.5)
    # Outside the line's x range there is no edge.
    assert (
        lash_alpha(np.array([9.0]), np.array([0.0]), np.array([[0.0, -5.0], [4.0, -5.0]]))[0, 0]
        == 1
    )


def _lid_edge_photo(face):
    """``face`` with a synthetic photo: white above each upper lash line, black below it."""
    img = np.array(face.image, copy=True)
    rest = np.asarray(face.vertices)
    ys = np.arange(img.shape[0])[:, None]
    xs = np.arange(img.shape[1])[None, :]
    for side in ("r", "l"):
        lid = rest[list(face.contours[f"eye_{side}_upper"])]
        lid = lid[np.argsort(lid[:, 0])]
        line = np.interp(xs[0], lid[:, 0], lid[:, 1])
        inside = (
            (xs >= lid[0, 0]) & (xs <= lid[-1, 0]) & (np.abs(ys - line) < 0.6 * face.fapu["ES0"])
        )
        img[inside & (ys < line + 4)] = 255  # (4 px: the lid texture is white to its very edge)
        img[inside & (ys >= line + 4)] = 0
    return dataclasses.replace(face, image=img)


@pytest.mark.parametrize("size", [512, 1024])
def test_the_lid_edge_is_smooth(face, size):
    """On a synthetic photo (white above each upper lash line, black below) the rendered lid edge
    sits where the deformed lash line is, to a small fraction of a pixel, in every column."""
    r = Renderer(_lid_edge_photo(face), size=size)
    values = blink(0.4)
    v = r.to_output(deformer(face)(values))
    frame = r.frame(deformer(face)(values), values)[..., 0].astype(float) / 255.0
    errors = []
    for side in ("r", "l"):
        lid = v[list(face.contours[f"eye_{side}_upper"])]
        lid = lid[np.argsort(lid[:, 0])]
        x0, x1 = lid[0, 0], lid[-1, 0]
        for x in range(int(np.ceil(x0 + 0.2 * (x1 - x0))), int(x0 + 0.8 * (x1 - x0))):
            y = float(np.interp(x, lid[:, 0], lid[:, 1]))
            top, bottom = int(np.floor(y)) - 3, int(np.floor(y)) + 3
            col = frame[top : bottom + 1, x]
            assert col[0] > 0.95 and col[-1] < 0.05, (x, col)  # white lid above, black eye below
            edge = top - 0.5 + col.sum()  # where the white ends, in sub-pixel rows
            errors.append(edge - y)
    errors = np.abs(np.array(errors))
    # A hard (aliased) edge is off by 0.25 px on average and up to 0.5 px.
    assert errors.mean() < 0.1 and errors.max() < 0.3, (errors.mean(), errors.max())


def test_the_lid_edge_stays_smooth_while_the_head_turns():
    """With the head turned (one backward map for the whole frame) the moved lids are still drawn
    as their own anti-aliased layer: on the synthetic photo of the test above, the sub-pixel row
    of the white-to-black lid edge in each column lies on a smooth curve. In the one map it was a
    staircase: 0.08 px from the curve on average, up to 0.5 px."""
    from ttvs.face import head_rig
    from ttvs.kernel.headpose import HEAD_COLUMNS

    face = load_face()
    r = Renderer(_lid_edge_photo(face), size=512, head=head_rig(face))
    values = blink(0.4)
    values[HEAD_COLUMNS] = [3000.0, 4000.0, 5000.0]  # pitch, yaw, roll (1e-5 rad): 2-3 degrees
    frame = r.frame(deformer(face)(values), values)[..., 0].astype(float) / 255.0
    v = r.to_output(deformer(face)(values))
    off = []
    for side in ("r", "l"):
        lid = v[list(face.contours[f"eye_{side}_upper"])]
        lid = lid[np.argsort(lid[:, 0])]
        x0, x1 = lid[0, 0], lid[-1, 0]
        cols, edges = [], []
        for x in range(int(np.ceil(x0 + 0.25 * (x1 - x0))), int(x0 + 0.75 * (x1 - x0))):
            # (the window is wide: the head turn moves the edge off the unturned lash line)
            top = int(np.floor(np.interp(x, lid[:, 0], lid[:, 1]))) - 12
            col = frame[top : top + 25, x]
            if not (col[0] > 0.9 and col[-1] < 0.1):
                continue  # the turn moved this column's edge out of the window
            k = int(np.argmax(col < 0.5))
            lo = max(k - 3, 0)
            cols.append(x)
            edges.append(top + lo - 0.5 + col[lo : k + 4].sum())
        assert len(cols) >= 10
        fit_ = np.polyval(np.polyfit(cols, edges, 4), cols)
        off.extend(np.abs(np.array(edges) - fit_))
    off = np.array(off)
    assert off.mean() < 0.04 and off.max() < 0.15, (off.mean(), off.max())
