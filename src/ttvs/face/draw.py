"""Debug drawing: the mesh, its regions and FDP labels over the photo (for looking at fits)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ttvs.face.mesh import REGIONS
from ttvs.types import Face

#: RGB colour of each region's vertex dots.
REGION_COLORS = {
    REGIONS["static"]: (170, 170, 170),
    REGIONS["upper_lip"]: (255, 40, 40),
    REGIONS["lower_lip"]: (40, 80, 255),
    REGIONS["lip_corner"]: (255, 0, 255),
    REGIONS["jaw"]: (0, 220, 0),
    REGIONS["cheek"]: (255, 220, 0),
    REGIONS["eye"]: (0, 230, 230),
    REGIONS["eyebrow"]: (255, 128, 0),
}


def draw_mesh(
    face: Face,
    path: str | Path | None = None,
    *,
    vertices: np.ndarray | None = None,
    box: tuple[int, int, int, int] | None = None,
    scale: float = 1.0,
    labels: bool = True,
    image: np.ndarray | None = None,
) -> np.ndarray:
    """RGB image (uint8) of the mesh drawn over the photo (or ``image``); saved if ``path``.

    Triangles white, the mouth opening red, vertex dots coloured by region
    (:data:`REGION_COLORS`), FDP labels yellow.

    Parameters
    ----------
    path : str or Path, optional
        Write the drawing there as PNG.
    vertices : ndarray (V, 2), optional
        Deformed positions to draw (default: the neutral mesh).
    box : (x0, y0, x1, y1), optional
        Region of the photo to draw, in pixels; default the whole photo.
    scale : float
        Zoom of the output.
    """
    import cv2

    v = np.asarray(face.vertices if vertices is None else vertices, dtype=np.float64)
    img = np.asarray(face.image if image is None else image)
    x0, y0, x1, y1 = box or (0, 0, img.shape[1], img.shape[0])
    out = cv2.resize(
        np.ascontiguousarray(img[y0:y1, x0:x1]),
        None,
        fx=scale,
        fy=scale,
        interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR,
    )
    out = np.ascontiguousarray(out)
    p = (v - (x0, y0)) * scale
    sh = 4
    pi = np.round(p * (1 << sh)).astype(np.int32)
    polys = [pi[t].reshape(-1, 1, 2) for t in np.asarray(face.triangles)]
    cv2.polylines(out, polys, True, (255, 255, 255), 1, cv2.LINE_AA, shift=sh)
    slit = (
        list(face.contours.get("lip_inner_upper", ()))
        + list(face.contours.get("lip_inner_lower", ()))[-2:0:-1]
    )
    if slit:
        cv2.polylines(
            out, [pi[slit].reshape(-1, 1, 2)], True, (255, 0, 0), 1, cv2.LINE_AA, shift=sh
        )
    r = max(1, int(round(1.5 * scale**0.5)))
    for i, q in enumerate(np.round(p).astype(int)):
        cv2.circle(
            out,
            (int(q[0]), int(q[1])),
            r,
            REGION_COLORS.get(int(face.regions[i]), (255, 255, 255)),
            -1,
        )
    if labels:
        for k, i in face.feature_points.items():
            q = np.round(p[i]).astype(int)
            cv2.putText(
                out,
                k,
                (int(q[0]) + 3, int(q[1]) - 3),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.3 + 0.05 * scale,
                (255, 255, 0),
                1,
                cv2.LINE_AA,
            )
    if path is not None:
        save_png(out, path)
    return out


def save_png(rgb: np.ndarray, path: str | Path) -> Path:
    """Write an RGB uint8 image as PNG, atomically (:class:`OutputError` if that fails)."""
    from ttvs.face.io import save_png_atomic

    return save_png_atomic(rgb, path, "mesh preview")
