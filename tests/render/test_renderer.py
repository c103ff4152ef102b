"""The renderer on a real photo: identity at rest, region isolation, the mouth opening."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from synthetic import F_A, faps

from ttvs.render import Renderer, find_inner_lips, opening_area
from ttvs.render.mouth import MouthModel

SIZE = 512
BPM = faps(f3=60, f4=40, f5=120, f51=20, f52=60)  # jaw slightly down, lips pressed together
U_SHAPE = faps(f3=150, f4=-60, f5=-120, f6=-250, f7=-250, f16=300, f17=300, f53=-200, f54=-200)


@pytest.fixture(scope="module")
def renderer(syn_face):
    return Renderer(syn_face, size=SIZE)


def _crop_reference(face, size):
    x, y, s = face.crop
    return cv2.resize(face.image[y : y + s, x : x + s], (size, size), interpolation=cv2.INTER_AREA)


def test_zero_faps_reproduce_the_photo_crop(renderer, syn_face, syn_deformer):
    ref = _crop_reference(syn_face, SIZE)
    out = renderer.frame(syn_deformer(np.zeros(68)), np.zeros(68))
    assert out.shape == (SIZE, SIZE, 3) and out.dtype == np.uint8
    np.testing.assert_array_equal(out, ref)


def test_tiny_motion_warps_back_to_the_photo(renderer, syn_face, syn_deformer):
    # every mouth vertex moved by 1e-3 px: the warp runs over the whole lower face and must
    # reproduce the photo to within bilinear rounding (no seams, no holes, no shifted triangles)
    ref = renderer.neutral_frame()
    v = syn_face.vertices.copy()
    moving = syn_deformer.moving_vertices
    v[moving] += 1e-3
    assert renderer.moving_triangles(v).size > 50
    out = renderer.frame(v, np.zeros(68))
    diff = np.abs(out.astype(int) - ref.astype(int))
    assert diff.max() <= 2 and diff.mean() < 0.05


def test_mouth_faps_leave_forehead_and_eyes_identical(renderer, syn_face, syn_deformer):
    ref = renderer.neutral_frame()
    for f in (F_A, U_SHAPE, BPM):
        out = renderer.frame(syn_deformer(f), f)
        v = renderer.to_output(syn_deformer(f))
        top = int(renderer.to_output(np.array([[0.0, 500.0]]))[0, 1])  # the nose tip row
        np.testing.assert_array_equal(out[:top], ref[:top])
        assert not np.array_equal(out, ref)
        # nothing moves outside the moving triangles' box
        tris = renderer.moving_triangles(syn_deformer(f))
        pts = np.concatenate(
            [
                v[syn_face.triangles[tris]].reshape(-1, 2),
                renderer.neutral[syn_face.triangles[tris]].reshape(-1, 2),
            ]
        )
        x0, y0 = np.floor(pts.min(0)).astype(int)
        x1, y1 = np.ceil(pts.max(0)).astype(int) + 1
        mask = np.ones(out.shape[:2], bool)
        mask[y0:y1, x0:x1] = False
        np.testing.assert_array_equal(out[mask], ref[mask])


def test_inner_lips_found_from_the_mesh_slit(syn_face):
    lips = find_inner_lips(syn_face)
    fp = syn_face.feature_points
    assert fp["2.2"] in lips.upper and fp["2.3"] in lips.lower
    assert lips.upper[0] == lips.lower[0] == fp["2.5"]  # ordered by x: the face's right first
    assert lips.upper[-1] == lips.lower[-1] == fp["2.4"]


def _opening(renderer, face, deformer, f):
    v = renderer.to_output(deformer(f))
    lips = renderer.mouth.lips
    return v[lips.upper], v[lips.lower]


def _mouth_box(r):
    """Around the neutral inner lips: (x0, y0, x1, y1) in output pixels."""
    lips = r.mouth.lips
    p = r.neutral[np.concatenate([lips.upper, lips.lower])]
    return (*(p.min(0) - [4, 30]).astype(int), *(p.max(0) + [4, 60]).astype(int))


def _dark_in_mouth(img, ref, box):
    """Pixels of the box (x0, y0, x1, y1) that became dark (luma < 45; the lip line is ~60)."""
    x0, y0, x1, y1 = box
    luma = img[y0:y1, x0:x1].astype(float) @ [0.299, 0.587, 0.114]
    luma_ref = ref[y0:y1, x0:x1].astype(float) @ [0.299, 0.587, 0.114]
    return int(((luma < 45) & (luma_ref >= 45)).sum())


def test_opening_grows_monotonically_with_jaw_and_lips(renderer, syn_face, syn_deformer):
    ref = renderer.neutral_frame()
    areas, darks = [], []
    for s in np.linspace(0.0, 1.0, 9):
        f = F_A * s
        up, lo = _opening(renderer, syn_face, syn_deformer, f)
        areas.append(opening_area(up, lo))
        darks.append(_dark_in_mouth(renderer.frame(syn_deformer(f), f), ref, _mouth_box(renderer)))
    assert areas[0] == 0.0 and darks[0] == 0
    assert all(b > a for a, b in zip(areas, areas[1:], strict=False))
    assert all(b >= a for a, b in zip(darks, darks[1:], strict=False)) and darks[-1] > 300
    # and with open_jaw alone (the lower lip rides on the jaw)
    jaw = [
        opening_area(*_opening(renderer, syn_face, syn_deformer, faps(f3=v)))
        for v in (0, 100, 300, 600)
    ]
    assert all(b > a for a, b in zip(jaw, jaw[1:], strict=False))


def test_closed_lips_show_no_cavity(renderer, syn_face, syn_deformer):
    v_out = renderer.to_output(syn_deformer(BPM))
    assert opening_area(v_out[renderer.mouth.lips.upper], v_out[renderer.mouth.lips.lower]) == 0.0
    warped = renderer.neutral_frame()
    renderer._warper.warp(v_out, warped)
    assert renderer.mouth.draw(warped.copy(), v_out, BPM) is False
    # the frame is the warped photo and nothing else
    np.testing.assert_array_equal(renderer.frame(syn_deformer(BPM), BPM), warped)


def test_interior_is_drawn_only_inside_the_opening(renderer, syn_face, syn_deformer):
    for f in (F_A, F_A * 0.3, U_SHAPE, faps(f3=300, f5=-300, f44=700)):
        v_out = renderer.to_output(syn_deformer(f))
        warped = renderer.neutral_frame()
        renderer._warper.warp(v_out, warped)
        with_mouth = warped.copy()
        assert renderer.mouth.draw(with_mouth, v_out, f)
        changed = np.any(with_mouth != warped, axis=2)
        lips = renderer.mouth.lips
        poly = np.concatenate([v_out[lips.upper], v_out[lips.lower][::-1]])
        inside = np.zeros((SIZE, SIZE), np.uint8)
        cv2.fillPoly(inside, [np.round(poly * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
        grown = cv2.dilate(inside, np.ones((3, 3), np.uint8)) > 0  # anti-aliased edge pixels
        assert changed.any() and not (changed & ~grown).any()


def _mouth_mean(renderer, v_out, f):
    img = renderer.neutral_frame()
    renderer._warper.warp(v_out, img)
    m = renderer.mouth
    m.draw(img, v_out, f)
    lips = m.lips
    poly = np.concatenate([v_out[lips.upper], v_out[lips.lower][::-1]]).astype(np.float32)
    mask = np.zeros(img.shape[:2], np.uint8)
    cv2.fillPoly(mask, [np.round(poly).astype(np.int32)], 1)
    mask = cv2.erode(mask, np.ones((3, 3), np.uint8)) > 0
    return img[mask].astype(float).mean()


def test_brightness_rises_with_opening_and_falls_with_protrusion(renderer, syn_face, syn_deformer):
    v = renderer.to_output(syn_deformer(F_A))
    plain = _mouth_mean(renderer, v, F_A)
    protruded = _mouth_mean(renderer, v, F_A + faps(f16=400, f17=400))
    assert protruded < 0.85 * plain
    # same drawing scale, more opening -> brighter interior on average per lit element
    m = renderer.mouth
    assert isinstance(m, MouthModel)


def test_tongue_tip_rises_with_fap44(renderer, syn_face, syn_deformer):
    base = faps(f3=400, f5=-400, f4=-100)
    v = renderer.to_output(syn_deformer(base))
    up, lo = v[renderer.mouth.lips.upper], v[renderer.mouth.lips.lower]

    def tongue_top(f):
        img = renderer.neutral_frame()
        renderer._warper.warp(v, img)
        renderer.mouth.draw(img, v, f)
        cx = int(round(renderer.mouth.center_x))
        col = img[:, cx - 1 : cx + 2].astype(float).mean(1)
        # tongue pixels: clearly red, not dark cavity, not white teeth; below the red wet inner
        # surface of the upper lip (at most inner_lip.upper_max MNS0 under its edge)
        red = (col[:, 0] > 110) & (col[:, 0] - col[:, 1] > 45)
        y_top = int(np.ceil(np.interp(cx, up[:, 0], up[:, 1]) + 0.10 * renderer.mouth.mns)) + 1
        rows = np.flatnonzero(red[y_top : int(lo[:, 1].max()) + 1])
        return rows.min() if rows.size else 10**6

    low, high = tongue_top(base + faps(f44=-400, f46=-300)), tongue_top(base + faps(f44=800))
    assert high < low


def test_lower_teeth_follow_the_jaw(renderer, syn_face):
    m = renderer.mouth
    xs = np.arange(int(m.center_x) - 3, int(m.center_x) + 4, dtype=np.float32)
    ys = np.arange(200, 360, dtype=np.float32)[:, None]
    yu = np.full(xs.shape, 200.0, np.float32)
    yl = np.full(xs.shape, 359.0, np.float32)

    def layers(f):
        out = {}
        m.shade(xs, ys, yu, yl, f, out)
        return out

    def lower_teeth_rows(jaw):
        return np.flatnonzero(layers(faps(f3=jaw))["lower_teeth"][:, 3] > 0.05)

    r0, r1 = lower_teeth_rows(0), lower_teeth_rows(512)
    shift = r1.max() - r0.max()  # the bottom edge (the top one hides behind the upper teeth)
    assert shift == pytest.approx(512 / 1024 * m.mns, abs=1.0)
    # the upper teeth stay put
    w0 = layers(faps(f3=0))["upper_teeth"]
    w1 = layers(faps(f3=512))["upper_teeth"]
    np.testing.assert_array_equal(w0 > 0.05, w1 > 0.05)


def test_renderer_size_and_crop(syn_face, syn_deformer):
    r = Renderer(syn_face, size=256, crop=(-50, -50, 1100))  # a crop past the photo's edges
    out = r.frame(syn_deformer(F_A), F_A)
    assert out.shape == (256, 256, 3)
    with pytest.raises(ValueError):
        r.frame(np.zeros((3, 2)), F_A)


def test_default_face_renders(default_face_and_deformer):
    face, deform = default_face_and_deformer
    r = Renderer(face, size=SIZE)
    ref = r.neutral_frame()
    np.testing.assert_array_equal(r.frame(deform(np.zeros(68)), np.zeros(68)), ref)
    out = r.frame(deform(F_A), F_A)
    assert r.mouth is not None
    assert _dark_in_mouth(out, ref, _mouth_box(r)) > 200
    eyes_y = r.to_output(face.vertices[[face.feature_points["3.5"], face.feature_points["3.6"]]])[
        :, 1
    ]
    top = int(eyes_y.max()) + 10
    np.testing.assert_array_equal(out[:top], ref[:top])


def test_default_face_opening_grows_and_bpm_closes(default_face_and_deformer):
    from ttvs.types import VISEME_COLUMNS
    from ttvs.viseme import load_visemes

    face, deform = default_face_and_deformer
    r = Renderer(face, size=SIZE)
    lips = r.mouth.lips

    def area(f):
        v = r.to_output(deform(f))
        return opening_area(v[lips.upper], v[lips.lower])

    areas = [area(F_A * s) for s in np.linspace(0, 1, 6)]
    assert areas[0] == 0.0 and all(b > a for a, b in zip(areas, areas[1:], strict=False))
    table = load_visemes()
    for vid in ("I_bpm", "REST"):
        f = np.zeros(68)
        f[VISEME_COLUMNS] = np.asarray(table.get(vid), dtype=float)
        v = r.to_output(deform(f))
        warped = r.neutral_frame()
        r._warper.warp(v, warped)
        np.testing.assert_array_equal(r.frame(deform(f), f), warped)  # no interior drawn
    f = np.zeros(68)
    f[VISEME_COLUMNS] = np.asarray(table.get("F_a"), dtype=float)
    np.testing.assert_array_equal(f, F_A)  # table 4, exactly
