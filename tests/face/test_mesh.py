"""The default face mesh: counts, labels, regions, FAPU, triangle quality, the mouth slit."""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
import pytest

from ttvs import resources
from ttvs.face import REGIONS, REQUIRED_FDPS
from ttvs.face.mesh import LIP_CONTOURS, measure_fapu, polygon_contains, signed_areas


def edge_counts(tris: np.ndarray) -> Counter:
    e = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    return Counter(map(tuple, e.tolist()))


def test_counts_in_range(face):
    assert 200 <= len(face.vertices) <= 400
    assert 350 <= len(face.triangles) <= 700
    assert face.image.shape == (1000, 1000, 3)


def test_feature_points_present_and_labelled(face):
    fp = face.feature_points
    for label in (*REQUIRED_FDPS, "5.1", "5.2", "5.3", "5.4", "9.1", "9.2", "9.3", "4.1", "4.6"):
        assert label in fp, label
    # Distinct points are distinct vertices (the inner-lip pairs that coincide at rest are still
    # distinct vertex indices), except the lip corners: 2.4 = 8.3 and 2.5 = 8.4 (one vertex each).
    assert fp["2.4"] == fp["8.3"] and fp["2.5"] == fp["8.4"]
    assert len(set(fp.values())) == len(fp) - 2
    v = face.vertices
    # Face's left (8.3, 2.4, 3.5) is on the image right; chin below mouth below nose below eyes.
    assert v[fp["8.3"], 0] > v[fp["8.4"], 0] and v[fp["2.4"], 0] > v[fp["2.5"], 0]
    assert v[fp["2.1"], 1] > v[fp["8.2"], 1] > v[fp["2.3"], 1] >= v[fp["2.2"], 1] > v[fp["8.1"], 1]
    assert v[fp["8.1"], 1] > v[fp["9.15"], 1] > v[fp["3.5"], 1]
    assert v[fp["3.3"], 1] > v[fp["3.5"], 1] > v[fp["3.1"], 1]


def test_regions_of_feature_points(face):
    r, fp = face.regions, face.feature_points
    name = {v: k for k, v in REGIONS.items()}
    expect = {"2.1": "jaw", "2.10": "jaw", "2.2": "upper_lip", "2.6": "upper_lip",
              "8.1": "upper_lip",
              "2.3": "lower_lip", "2.9": "lower_lip", "8.2": "lower_lip", "2.4": "lip_corner",
              "8.4": "lip_corner", "3.1": "eye", "3.6": "eye", "9.15": "static", "9.3": "static",
              "5.3": "cheek", "5.2": "cheek", "4.4": "eyebrow"}  # fmt: skip
    for label, region in expect.items():
        assert name[int(r[fp[label]])] == region, label
    assert set(np.unique(r)) <= set(REGIONS.values())
    # Every region is used.
    assert set(np.unique(r)) == set(REGIONS.values())


def test_fapu_positive_plausible_and_measured(face):
    f = face.fapu
    assert all(f[k] > 0 for k in ("MNS0", "MW0", "ENS0", "ES0", "IRISD0"))
    assert 0.6 < f["MW0"] / f["ES0"] < 1.1  # mouth width ~ 0.8 x pupil distance
    assert 0.25 < f["MNS0"] / f["MW0"] < 0.6
    assert 0.5 < f["ENS0"] / f["ES0"] < 1.0
    assert 0.08 < f["IRISD0"] / f["ES0"] < 0.25
    measured = measure_fapu(face.vertices, face.feature_points)
    for k in f:
        assert f[k] == pytest.approx(measured[k], abs=0.01)
    # The default photo: 1000 px, pupils about 166 px apart.
    assert 150 < f["ES0"] < 185


def test_triangles_non_degenerate_and_oriented(face):
    area = signed_areas(face.vertices, face.triangles)
    assert (area > 1.0).all()  # px^2, all positive: one consistent orientation
    # A 2-manifold: every edge in one or two triangles.
    assert max(edge_counts(face.triangles).values()) == 2


def test_mesh_covers_the_crop_box(face):
    x0, y0, s = face.crop
    v = face.vertices
    assert v[:, 0].min() == pytest.approx(x0) and v[:, 0].max() == pytest.approx(x0 + s - 1)
    assert v[:, 1].min() == pytest.approx(y0) and v[:, 1].max() == pytest.approx(y0 + s - 1)
    # Triangle areas add up to the box exactly (the closed slit has zero area): no gap, no overlap.
    area = signed_areas(v, face.triangles).sum()
    assert area == pytest.approx((s - 1) ** 2, rel=1e-9)


def test_boundary_is_box_and_slit_only(face):
    counts = edge_counts(face.triangles)
    boundary = {e for e, n in counts.items() if n == 1}
    up, lo = face.contours["lip_inner_upper"], face.contours["lip_inner_lower"]
    slit = {tuple(sorted(e)) for c in (up, lo) for e in zip(c[:-1], c[1:], strict=True)}
    assert slit <= boundary
    # The eyelid seams: the lid skin ends at the upper lid's lash line, the still eye opening at
    # its twin chain (the eyeball's upper edge); the two coincide exactly at rest.
    for side in ("r", "l"):
        lid, ball = face.contours[f"eye_{side}_upper"], face.contours[f"eye_{side}_ball_upper"]
        assert np.array_equal(face.vertices[list(lid)], face.vertices[list(ball)])
        seam = {tuple(sorted(e)) for c in (lid, ball) for e in zip(c[:-1], c[1:], strict=True)}
        assert seam <= boundary
        slit |= seam
    x0, y0, s = face.crop
    v = face.vertices
    on_box = lambda i: (  # noqa: E731
        np.isclose(v[i, 0], x0) or np.isclose(v[i, 0], x0 + s - 1)
        or np.isclose(v[i, 1], y0) or np.isclose(v[i, 1], y0 + s - 1)
    )  # fmt: skip
    rest = boundary - slit
    assert rest and all(on_box(a) and on_box(b) for a, b in rest)


def test_no_triangle_spans_the_mouth_slit(face):
    up = set(face.contours["lip_inner_upper"][1:-1])
    lo = set(face.contours["lip_inner_lower"][1:-1])
    for t in face.triangles.tolist():
        assert not (up & set(t) and lo & set(t)), t


def test_no_triangle_inside_the_open_mouth(face, deform):
    # Open the mouth; no triangle's centroid may lie in the opening polygon.
    vals = np.zeros(68)
    vals[[2, 3, 4, 50, 51]] = [400, -300, -700, -300, -600]  # FAPs 3, 4, 5, 51, 52
    v = deform(vals)
    up, lo = face.contours["lip_inner_upper"], face.contours["lip_inner_lower"]
    poly = v[list(up) + list(lo[-2:0:-1])]
    cent = v[face.triangles].mean(axis=1)
    assert not polygon_contains(poly, cent).any()
    hole = 0.5 * abs(
        np.dot(poly[:, 0], np.roll(poly[:, 1], -1)) - np.dot(poly[:, 1], np.roll(poly[:, 0], -1))
    )
    assert hole > 0.1 * face.fapu["MW0"] * face.fapu["MNS0"]
    x0, y0, s = face.crop
    assert signed_areas(v, face.triangles).sum() + hole == pytest.approx((s - 1) ** 2, rel=1e-9)


def test_lip_contours_closed_at_rest(face):
    c = face.contours
    for name in LIP_CONTOURS:
        assert len(c[name]) == 13, name
    up, lo = np.array(c["lip_inner_upper"]), np.array(c["lip_inner_lower"])
    assert up[0] == lo[0] and up[-1] == lo[-1]  # shared corners
    assert not set(up[1:-1]) & set(lo[1:-1])  # separate vertices so the mouth can open
    gap = face.vertices[lo[1:-1], 1] - face.vertices[up[1:-1], 1]
    assert (gap >= 0).all() and gap.max() < 0.02 * face.fapu["MNS0"]
    # Ordered from the face's right corner (image left) to its left corner.
    assert (np.diff(face.vertices[up, 0]) > 0).all()
    assert face.vertices[up[0]].tolist() == face.vertices[face.feature_points["2.5"]].tolist()


def test_denser_at_the_lips(face):
    v, t = face.vertices, face.triangles
    lips = np.isin(
        face.regions, [REGIONS["upper_lip"], REGIONS["lower_lip"], REGIONS["lip_corner"]]
    )
    area = signed_areas(v, t)
    lip_tri = lips[t].all(axis=1)
    skin = np.isin(face.regions, [REGIONS["jaw"], REGIONS["cheek"]])[t].all(axis=1)
    assert lip_tri.sum() >= 130  # the lip block: 3 ring strips of 44-48 triangles
    assert np.median(area[lip_tri]) < 0.25 * np.median(area[skin])


def test_renderer_landmarks(face):
    lm = face.landmarks
    for key in (
        "mouth_center",
        "upper_teeth_edge",
        "lower_teeth_edge",
        "upper_teeth_top",
        "pupils",
    ):
        assert key in lm
    y_lip = face.vertices[face.feature_points["2.2"], 1]
    assert (
        lm["upper_teeth_top"][1, 1]
        < lm["upper_teeth_edge"][1, 1]
        < y_lip
        < lm["lower_teeth_edge"][1, 1]
    )


def test_mesh_json_is_documented_format():
    d = json.loads(resources.read_text("faces/default/mesh.json"))
    assert d["format"] == "ttvs-face" and d["version"] == 1 and d["photo"] == "face.jpg"
    assert len(d["recipes"]) == len(d["vertices"]) == len(d["regions"])
    assert resources.read_text("faces/default/LICENSE").count("CC0") >= 1


@pytest.mark.slow
def test_default_mesh_is_reproducible(tmp_path):
    pytest.importorskip("mediapipe")
    import importlib.util
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "scripts" / "make_default_face.py"
    spec = importlib.util.spec_from_file_location("make_default_face", script)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    photo = resources.data_path("faces/default/face.jpg")
    assert mod.main(["--photo", str(photo), "--out", str(tmp_path)]) == 0
    assert (tmp_path / "mesh.json").read_text() == resources.read_text("faces/default/mesh.json")
