"""A tilted test face: a face's photo and mesh rotated together (an exact ground truth)."""

from __future__ import annotations

import cv2
import numpy as np

from ttvs.face.mesh import measure_fapu, renderer_landmarks
from ttvs.types import Face


def rotation_on_screen(face: Face, degrees: float) -> np.ndarray:
    """The 2x3 affine turning ``face``'s photo by ``degrees`` about its centre (cv2 convention:
    positive = counter-clockwise on screen)."""
    h, w = face.image.shape[:2]
    return cv2.getRotationMatrix2D((w / 2.0, h / 2.0), float(degrees), 1.0)


def rotate_face(face: Face, degrees: float) -> Face:
    """``face`` with its photo and every vertex rotated by ``degrees`` (positive: head tilted to
    the image left, i.e. counter-clockwise on screen); FAPU re-measured on the rotated mesh."""
    m = rotation_on_screen(face, degrees)
    h, w = face.image.shape[:2]
    image = cv2.warpAffine(
        np.ascontiguousarray(face.image), m, (w, h), flags=cv2.INTER_CUBIC,
        borderMode=cv2.BORDER_REPLICATE,
    )  # fmt: skip
    verts = np.asarray(face.vertices, dtype=np.float64) @ m[:, :2].T + m[:, 2]
    fp = dict(face.feature_points)
    fapu = measure_fapu(verts, fp)
    return Face(
        image=image,
        vertices=verts,
        triangles=np.asarray(face.triangles),
        regions=np.asarray(face.regions),
        feature_points=fp,
        fapu=fapu,
        landmarks=renderer_landmarks(verts, fp, fapu),
        crop=tuple(int(c) for c in face.crop),
        name=f"{face.name}-rot{degrees:g}",
        contours=face.contours,
        photo=None,
    )


def to_upright_frame(frame: np.ndarray, face: Face, degrees: float, r_up, r_tilted) -> np.ndarray:
    """A frame rendered on ``rotate_face(face, degrees)`` by ``r_tilted``, resampled onto the
    output pixels of ``r_up`` (the upright face's renderer): what the tilted render shows at each
    point of the upright face."""
    m = rotation_on_screen(face, degrees)
    a, t = m[:, :2], m[:, 2]
    s0, s1 = r_up.scale, r_tilted.scale
    o0, o1 = np.array(r_up.crop[:2], float), np.array(r_tilted.crop[:2], float)
    # upright output q -> photo p0 = (q + 0.5) / s0 + o0 - 0.5 -> rotated photo a p0 + t
    # -> tilted output (p1 - o1 + 0.5) s1 - 0.5
    lin = a * (s1 / s0)
    off = (a @ (0.5 / s0 + o0 - 0.5) + t - o1 + 0.5) * s1 - 0.5
    size = frame.shape[1], frame.shape[0]
    return cv2.warpAffine(
        frame, np.hstack([lin, off[:, None]]), size,
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE,
    )  # fmt: skip
