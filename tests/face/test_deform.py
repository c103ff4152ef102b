"""FAP -> mesh deformation: exact feature-point motion, linearity, region isolation, symmetry."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.sparse as sp

from ttvs import resources
from ttvs.face import REGIONS
from ttvs.face.mesh import polygon_contains, signed_areas
from ttvs.types import N_FAPS

#: Viseme-like FAP sets: F_a (the paper's table 4 plus Crystal's upper lip), F_u (rounded).
F_A = {3: 510, 4: -100, 5: -690, 10: -620, 11: -620, 8: -220, 9: -220, 12: -160, 13: -160, 6: -30,
       7: -30, 16: -30, 17: 70, 51: -260, 52: -510, 53: -40, 54: -40, 55: -230, 56: -230, 57: -520,
       58: -520, 59: -20, 60: -20}  # fmt: skip
F_U = {3: 100, 5: -100, 10: -80, 11: -80, 6: -180, 7: -180, 16: 170, 17: 180, 53: -180, 54: -180,
       51: -40, 52: -100, 57: -80, 58: -80}  # fmt: skip

MOUTH_FAPS = list(range(3, 19)) + list(range(51, 61))
LOWER_LIP_FAPS = [5, 10, 11, 16, 52, 57, 58]


def vec(values: dict[int, float]) -> np.ndarray:
    v = np.zeros(N_FAPS)
    for k, x in values.items():
        v[k - 1] = x
    return v


def single(fap: int, value: float = 500.0) -> np.ndarray:
    return vec({fap: value})


def in_face(face, d: np.ndarray) -> np.ndarray:
    """Image displacements or positions (..., 2) in the face's own axes (x along the eye line)."""
    return np.asarray(d) @ face.axes


def test_zero_faps_give_neutral_exactly(face, deform):
    assert np.array_equal(deform(np.zeros(N_FAPS)), face.vertices)
    batch = deform(np.zeros((3, N_FAPS)))
    assert batch.shape == (3, len(face.vertices), 2)
    assert np.array_equal(batch[1], face.vertices)


def test_matrix_shape_and_linearity(face, deform):
    m = deform.matrix
    assert sp.issparse(m) and m.shape == (2 * len(face.vertices), N_FAPS)
    a, b = vec(F_A), vec(F_U)
    n = deform.neutral
    lhs = deform(a + 2 * b) - n
    rhs = (deform(a) - n) + 2 * (deform(b) - n)
    assert np.allclose(lhs, rhs, atol=1e-9)
    both = deform(np.stack([a, b]))
    assert np.allclose(both[0], deform(a)) and np.allclose(both[1], deform(b))
    with pytest.raises(ValueError):
        deform(np.zeros(28))


def test_open_jaw_512_moves_chin_half_mns_down(face, deform):
    chin = face.feature_points["2.1"]
    d = in_face(face, deform(single(3, 512))[chin] - face.vertices[chin])
    assert d[0] == pytest.approx(0.0, abs=1e-12)
    assert d[1] == pytest.approx(0.5 * face.fapu["MNS0"], rel=1e-12)


@pytest.mark.parametrize("fap", [3, 4, 5, 8, 9, 10, 11, 15, 51, 52, 55, 56, 57, 58, 31, 32])
def test_each_fap_moves_its_feature_point_by_value_times_fapu(face, deform, fap):
    info = resources.fap_table()[fap - 1]
    unit = face.fapu[info.unit + "0"] / 1024.0
    i = face.feature_points[info.fdp]
    d = in_face(face, deform(single(fap, 300))[i] - face.vertices[i])
    assert d == pytest.approx(np.array([info.dx, info.dy]) * 300 * unit, abs=1e-9)


#: Inner corner FAP -> its outer twin (2.4/8.3, 2.5/8.4 move together by the mean of the two).
CORNER_TWINS = {6: 53, 7: 54, 12: 59, 13: 60}


@pytest.mark.parametrize("inner,outer", CORNER_TWINS.items())
def test_lip_corners_move_by_the_mean_of_inner_and_outer_corner_faps(face, deform, inner, outer):
    tab = resources.fap_table()
    for fap in (inner, outer):
        info = tab[fap - 1]
        unit = face.fapu[info.unit + "0"] / 1024.0
        expect = np.array([info.dx, info.dy]) * 300 * unit
        for label in (tab[inner - 1].fdp, tab[outer - 1].fdp):
            i = face.feature_points[label]
            assert in_face(face, deform(single(fap, 300))[i] - face.vertices[i]) == pytest.approx(
                0.5 * expect, abs=1e-9
            )
    # Equal inner and outer values move both corners by exactly value x FAPU / 1024.
    both = vec({inner: 300, outer: 300})
    i = face.feature_points[tab[inner - 1].fdp]
    info = tab[inner - 1]
    expect = np.array([info.dx, info.dy]) * 300 * face.fapu[info.unit + "0"] / 1024.0
    assert in_face(face, deform(both)[i] - face.vertices[i]) == pytest.approx(expect, abs=1e-9)


def moved(face, deform, faps, value=600.0) -> np.ndarray:
    """Vertices moved by any of ``faps`` (each alone, +value and -value)."""
    out = np.zeros(len(face.vertices), bool)
    for f in faps:
        for s in (value, -value):
            out |= np.hypot(*(deform(single(f, s)) - face.vertices).T) > 1e-9
    return out


def test_mouth_faps_leave_skull_eyes_and_brows(face, deform):
    m = moved(face, deform, MOUTH_FAPS)
    r = face.regions
    for region in ("static", "eye", "eyebrow"):
        assert not m[r == REGIONS[region]].any(), region
    assert m[face.feature_points["2.1"]] and m[face.feature_points["8.2"]]
    # Nothing above the lower eyelids' skin moves (cheeks beside the nose may, a little).
    fp = face.feature_points
    assert not m[face.vertices[:, 1] < face.vertices[fp["3.3"], 1] + 0.3 * face.fapu["ENS0"]].any()


def test_upper_lip_not_dragged_by_lower_lip_or_jaw(face, deform):
    up = face.regions == REGIONS["upper_lip"]
    assert not moved(face, deform, [*LOWER_LIP_FAPS, 3, 14, 15, 18])[up].any()
    lo = face.regions == REGIONS["lower_lip"]
    assert not moved(face, deform, [4, 8, 9, 17, 51, 55, 56])[lo].any()


def test_lower_lip_contours_do_not_add_open_jaw(face, deform):
    c = face.contours
    lips = [
        i for name in ("lip_inner_lower", "lip_mid_lower", "lip_outer_lower") for i in c[name][1:-1]
    ]
    d = deform(single(3, 500)) - face.vertices
    assert np.abs(d[lips]).max() == 0.0
    # The skin between the lower lip and the chin blends jaw and lip.
    skin = list(c["lip_skin_lower"][1:-1])
    assert (d[skin, 1] > 0).all()
    chin_dy = d[face.feature_points["2.1"], 1]
    assert (d[skin, 1] < chin_dy).all()


def test_static_and_eye_vertices_for_all_faps(face, deform):
    static = face.regions == REGIONS["static"]
    # the skull never moves, except the forehead above the brows, which follows the brow raise
    # (FAPs 31-36) and nothing else, never by more than the brows themselves
    not_brow = [f for f in range(1, 69) if not 31 <= f <= 36]
    assert not moved(face, deform, not_brow)[static].any()
    forehead = static & deform.moving_vertices
    assert forehead.any()
    brows = list(face.contours["brow_l"]) + list(face.contours["brow_r"])
    assert (face.vertices[forehead, 1] < face.vertices[brows, 1].mean()).all()  # above the brows
    lift = face.vertices[:, 1] - deform(vec({f: 200 for f in range(31, 37)}))[:, 1]
    assert lift[forehead].max() <= lift[brows].min() + 1e-9
    assert deform.moving_vertices[face.feature_points["3.1"]]
    eye_faps = moved(face, deform, range(19, 27))
    assert not eye_faps[
        np.isin(face.regions, [REGIONS[k] for k in ("upper_lip", "lower_lip", "jaw", "lip_corner")])
    ].any()
    # Nose, ear, head, tongue and high-level FAPs do not move the mesh.
    assert not moved(
        face, deform, [1, 2, 43, 44, 45, 46, 47, 48, 49, 50, 61, 62, 63, 64, 65, 66, 67, 68]
    ).any()


def test_blink_closes_the_upper_lid_onto_the_lower(face, deform):
    v = deform(vec({19: 1024, 20: 1024}))
    for side in ("l", "r"):
        up = np.array(face.contours[f"eye_{side}_upper"])
        lo = np.array(face.contours[f"eye_{side}_lower"])
        lx, ly = face.vertices[lo, 0], face.vertices[lo, 1]
        order = np.argsort(lx)
        target = np.interp(v[up, 0], lx[order], ly[order])
        assert np.abs(v[up, 1] - target).max() < 0.5  # px
    # Half a blink: the upper lid centre 3.1 halfway down.
    i = face.feature_points["3.1"]
    half = deform(vec({19: 512}))[i, 1] - face.vertices[i, 1]
    assert 0.35 * face.fapu["IRISD0"] < half < 0.65 * face.fapu["IRISD0"]


PAIRS = [(6, 7), (8, 9), (10, 11), (12, 13), (53, 54), (55, 56), (57, 58), (59, 60), (19, 20),
         (21, 22), (39, 40), (41, 42), (31, 32), (33, 34), (35, 36)]  # fmt: skip


@pytest.mark.parametrize("left,right", PAIRS)
def test_symmetric_pairs_mirror(face, deform, left, right):
    dl = in_face(face, deform(single(left, 400)) - face.vertices)
    dr = in_face(face, deform(single(right, 400)) - face.vertices)
    info_l, info_r = resources.fap_table()[left - 1], resources.fap_table()[right - 1]
    # Feature points: exact mirror images (the same FAPU on both sides), up to the eyelid profile.
    pl, pr = face.feature_points[info_l.fdp], face.feature_points[info_r.fdp]
    # (the lids close along their columns, perpendicular to the eye line to within the 1/1000 px
    # precision of the stored mesh: a sideways component of that size)
    floor = 1e-3 if left in (19, 21) else 1e-9
    assert dl[pl, 0] == pytest.approx(-dr[pr, 0], abs=0.1 * max(abs(dl[pl, 0]), 1e-9) + floor)
    assert dl[pl, 1] == pytest.approx(dr[pr, 1], rel=0.25, abs=1e-9)
    # Whole mesh: as much motion on each side, mirrored about the face's midline.
    ml, mr = np.hypot(*dl.T), np.hypot(*dr.T)
    assert ml.sum() == pytest.approx(mr.sum(), rel=0.25)
    x = in_face(face, face.vertices)[:, 0]
    mid = 0.5 * (x[face.feature_points["3.5"]] + x[face.feature_points["3.6"]])
    cl = (ml * x).sum() / ml.sum() - mid
    cr = (mr * x).sum() / mr.sum() - mid
    assert cl > 0 > cr  # the face's left is on the image right
    assert cl == pytest.approx(-cr, abs=0.12 * face.fapu["MW0"])


@pytest.mark.parametrize(
    "values",
    [
        F_A,
        F_U,
        {3: 1080},
        {19: 1024, 20: 1024},
        {5: -1000, 52: -900, 3: 900, 4: -400, 51: -400},
        {6: 300, 7: 300, 53: 300, 54: 300, 12: 200, 13: 200, 59: 200, 60: 200},
        {16: 600, 17: 600},
    ],
    ids=["F_a", "F_u", "jaw_max", "blink", "wide_open", "smile", "protrude"],
)
def test_no_triangle_flips(face, deform, values):
    v = deform(vec(values))
    area = signed_areas(v, face.triangles)
    assert (area > -1e-9).all()
    assert (area[signed_areas(face.vertices, face.triangles) > 0] > -1e-9).all()


def test_mouth_opening_grows_with_opening(face, deform):
    up, lo = face.contours["lip_inner_upper"], face.contours["lip_inner_lower"]
    ring = list(up) + list(lo[-2:0:-1])
    areas = []
    for s in np.linspace(0, 1, 6):
        v = deform(s * vec(F_A))[ring]
        areas.append(
            0.5 * abs(np.dot(v[:, 0], np.roll(v[:, 1], -1)) - np.dot(v[:, 1], np.roll(v[:, 0], -1)))
        )
    assert areas[0] == pytest.approx(0.0, abs=1.0)
    assert all(b > a for a, b in zip(areas, areas[1:], strict=False))


def test_protrusion_narrows_and_thickens(face, deform):
    fp = face.feature_points
    v = deform(vec({16: 500, 17: 500}))
    w0 = face.vertices[fp["8.3"], 0] - face.vertices[fp["8.4"], 0]
    w1 = v[fp["8.3"], 0] - v[fp["8.4"], 0]
    assert w1 < w0
    assert v[fp["8.1"], 1] < face.vertices[fp["8.1"], 1]  # upper lip's top edge rises
    assert v[fp["8.2"], 1] > face.vertices[fp["8.2"], 1]  # lower lip's bottom edge drops


def test_to_dict_round_trip(face, deform):
    d = json.loads(json.dumps(deform.to_dict()))
    m = d["matrix"]
    rebuilt = sp.coo_matrix((m["data"], (m["row"], m["col"])), shape=tuple(m["shape"])).toarray()
    assert np.allclose(rebuilt, deform.matrix.toarray(), atol=1e-6)
    assert len(d["vertices"]) == len(face.vertices) and d["triangles"] == face.triangles.tolist()
    assert d["feature_points"]["2.1"] == face.feature_points["2.1"]
    assert set(d["fapu"]) == {"MNS0", "MW0", "ENS0", "ES0", "IRISD0"}
    assert "lip_inner_upper" in d["contours"] and "upper_teeth_edge" in d["landmarks"]


def test_open_mouth_hole_has_no_centroids(face, deform):
    v = deform(vec(F_A))
    up, lo = face.contours["lip_inner_upper"], face.contours["lip_inner_lower"]
    poly = v[list(up) + list(lo[-2:0:-1])]
    assert not polygon_contains(poly, v[face.triangles].mean(axis=1)).any()
