"""A hand-made face on the real photo, for testing the renderer without ``ttvs.face``.

The mesh is a Delaunay triangulation of points placed by eye on ``woman-001.jpg`` (1000 x 1000):
a slit along the closed lips (upper and lower inner-lip vertices coincide, corners shared), lip
rings, jaw and chin, a coarse grid elsewhere. :class:`SyntheticDeformer` is a crude linear
deformer (displacement = matrix @ FAP values) good enough to open, round and close the mouth.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from matplotlib.path import Path as MplPath
from scipy.spatial import Delaunay

from ttvs.types import N_FAPS, Face

# measured on the photo (pixels)
R_CORNER = (432.0, 579.0)  # the face's right mouth corner (image left), FDP 2.5
L_CORNER = (575.0, 578.0)  # FDP 2.4
MNS0 = 67.0
MW0 = 143.0
N_LIP = 11  # points per lip contour, corners included


def _lip_x() -> np.ndarray:
    return np.linspace(R_CORNER[0], L_CORNER[0], N_LIP)


def _lip_profile(x: np.ndarray) -> np.ndarray:
    """0 at the corners, 1 in the middle."""
    u = (x - R_CORNER[0]) / (L_CORNER[0] - R_CORNER[0])
    return np.sin(np.pi * u)


def build_face(photo: Path) -> Face:
    bgr = cv2.imread(str(photo))
    image = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    xs = _lip_x()
    prof = _lip_profile(xs)
    line_y = np.interp(xs, [R_CORNER[0], L_CORNER[0]], [R_CORNER[1], L_CORNER[1]])
    pts: list[tuple[float, float]] = []
    region: list[int] = []
    fdp: dict[str, int] = {}

    def add(x: float, y: float, reg: int) -> int:
        pts.append((float(x), float(y)))
        region.append(reg)
        return len(pts) - 1

    # regions: 0 static, 1 upper lip, 2 lower lip + jaw, 3 corners
    corner_r = add(*R_CORNER, 3)
    corner_l = add(*L_CORNER, 3)
    upper_in, lower_in = [corner_r], [corner_r]
    gap = 8.0  # temporary opening for the triangulation
    for x, y in zip(xs[1:-1], line_y[1:-1], strict=True):
        upper_in.append(add(x, y, 1))
    for x, y, p in zip(xs[1:-1], line_y[1:-1], prof[1:-1], strict=True):
        lower_in.append(add(x, y + gap * p, 2))
    upper_in.append(corner_l)
    lower_in.append(corner_l)
    # outer lips
    for x, p in zip(xs[1:-1], prof[1:-1], strict=True):
        u = (x - 503.0) / 71.0
        bow = 556.0 + 6.0 * abs(u) ** 0.5 * (1 - abs(u)) + 0.0
        add(x, 579.0 - (579.0 - bow) * p**0.6, 1)
    for x, p in zip(xs[1:-1], prof[1:-1], strict=True):
        add(x, 579.0 + 30.0 * p**0.8, 2)
    # rings around the mouth
    for scale, n in ((1.35, 16), (1.8, 18)):
        for t in np.linspace(0, 2 * np.pi, n, endpoint=False):
            x = 503.5 + 72.0 * scale * np.cos(t)
            y = 580.0 + 32.0 * scale * np.sin(t) * (1.3 if np.sin(t) > 0 else 1.0)
            add(x, y, 2 if np.sin(t) > 0.15 else (1 if np.sin(t) < -0.15 else 3))
    # jaw and chin
    for t in np.linspace(0.1 * np.pi, 0.9 * np.pi, 11):
        x = 503.0 + 165.0 * np.cos(t)
        y = 560.0 + 128.0 * np.sin(t)
        add(x, y, 2)
    # static grid, away from the face points above
    face_pts = np.array(pts)
    for gy in np.arange(0, 1001, 62.5):
        for gx in np.arange(0, 1001, 62.5):
            if np.min(np.hypot(face_pts[:, 0] - gx, face_pts[:, 1] - gy)) > 30:
                add(gx, gy, 0)
    v = np.array(pts)
    tri = Delaunay(v).simplices.astype(np.int32)
    opening = np.array([v[i] for i in upper_in] + [v[i] for i in lower_in[::-1]])
    cent = v[tri].mean(axis=1)
    inside = MplPath(opening).contains_points(cent)
    tri = tri[~inside]
    # counter-clockwise in image coordinates (y down): positive cross product
    a, b, c = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    tri[cross < 0] = tri[cross < 0][:, ::-1]
    # close the lips: the lower inner lip back on the lip line
    for i, x, y in zip(lower_in[1:-1], xs[1:-1], line_y[1:-1], strict=True):
        v[i] = (x, y)
    mid = N_LIP // 2
    fdp = {
        "2.5": corner_r,
        "2.4": corner_l,
        "2.2": upper_in[mid],
        "2.3": lower_in[mid],
        "2.7": upper_in[mid // 2],
        "2.6": upper_in[mid + mid // 2],
        "2.9": lower_in[mid // 2],
        "2.8": lower_in[mid + mid // 2],
    }
    return Face(
        image=image,
        vertices=v,
        triangles=tri,
        regions=np.array(region, dtype=np.int8),
        feature_points=fdp,
        fapu={"MNS0": MNS0, "MW0": MW0, "ENS0": 80.0, "ES0": 175.0, "IRISD0": 30.0},
        landmarks={},
        crop=(125, 200, 750),
        name="synthetic",
    )


class SyntheticDeformer:
    """``vertices = neutral + (matrix @ values).reshape(V, 2)`` with hand-set weights."""

    def __init__(self, face: Face) -> None:
        v = face.vertices
        n_v = v.shape[0]
        m = np.zeros((n_v, 2, N_FAPS))
        reg = face.regions
        mns, mw = face.fapu["MNS0"] / 1024.0, face.fapu["MW0"] / 1024.0
        cx = 503.5
        half = (L_CORNER[0] - R_CORNER[0]) / 2
        u = np.clip((v[:, 0] - cx) / half, -1.6, 1.6)  # -1 right corner, +1 left corner
        d_mouth = np.hypot((v[:, 0] - cx) / 120.0, (v[:, 1] - 580.0) / 60.0)
        near = np.clip(1.6 - d_mouth, 0, 1)  # 1 at the lips, 0 far away
        lower = (reg == 2) | ((reg == 3) & (v[:, 1] > 585))
        upper = reg == 1
        is_lip_l = lower & (d_mouth < 1.05)
        is_lip_u = upper & (d_mouth < 1.05)
        # jaw: everything in the lower region, full at the chin, less near the sides
        jaw_w = np.where(
            lower,
            np.clip((v[:, 1] - 560.0) / 60.0, 0, 1)
            * np.clip(1.3 - np.abs(v[:, 0] - cx) / 170.0, 0, 1),
            0,
        )
        jaw_w[is_lip_l] = 1.0
        m[:, 1, 2] = jaw_w * mns  # FAP 3 down
        bell = np.clip(1 - u**2, 0, 1)
        side_l = np.clip(1 - (u - 0.5) ** 2 * 4, 0, 1)
        side_r = np.clip(1 - (u + 0.5) ** 2 * 4, 0, 1)
        lw = is_lip_l * 1.0 + (lower & ~is_lip_l) * near * 0.5
        uw = is_lip_u * 1.0 + (upper & ~is_lip_u) * near * 0.4
        # lower lip (up positive -> y negative)
        m[:, 1, 4] += -lw * bell * mns  # 5
        m[:, 1, 9] += -lw * side_l * 0.5 * mns  # 10
        m[:, 1, 10] += -lw * side_r * 0.5 * mns  # 11
        m[:, 1, 51] += -lw * bell * 0.3 * mns  # 52
        # upper lip (down positive)
        m[:, 1, 3] += uw * bell * mns  # 4
        m[:, 1, 7] += uw * side_l * 0.5 * mns  # 8
        m[:, 1, 8] += uw * side_r * 0.5 * mns  # 9
        m[:, 1, 50] += uw * bell * 0.3 * mns  # 51
        # corners: stretch (outward +) and raise (up +)
        lips = np.clip(near, 0, 1) * ((reg != 0) * 1.0)
        wl = lips * np.clip(u, 0, 1)
        wr = lips * np.clip(-u, 0, 1)
        m[:, 0, 5] += wl * mw  # 6 left corner moves +x
        m[:, 0, 6] += -wr * mw  # 7
        m[:, 1, 11] += -wl * mns  # 12
        m[:, 1, 12] += -wr * mns  # 13
        m[:, 0, 52] += wl * 0.5 * mw
        m[:, 0, 53] += -wr * 0.5 * mw
        self.neutral = v.copy()
        self.matrix = m.reshape(n_v * 2, N_FAPS)
        self.moving_vertices = np.flatnonzero(
            np.abs(self.matrix).sum(axis=1).reshape(n_v, 2).sum(1) > 0
        )

    def __call__(self, values: np.ndarray) -> np.ndarray:
        return self.neutral + (self.matrix @ values).reshape(-1, 2)


def faps(**kw: float) -> np.ndarray:
    """A 68-wide FAP vector from keywords ``f3=510, f44=-400``."""
    out = np.zeros(N_FAPS)
    for k, val in kw.items():
        out[int(k[1:]) - 1] = val
    return out


F_A = faps(
    f3=510, f4=-100, f5=-690, f6=-30, f7=-30, f8=-90, f9=-90, f10=-620, f11=-620, f12=-160,
    f13=-160, f16=-30, f44=-400, f45=-100, f46=-300, f51=-100, f52=-510, f53=-45, f54=-45,
    f55=-40, f56=-40, f57=-520, f58=-520, f59=-260, f60=-260,
)  # fmt: skip
