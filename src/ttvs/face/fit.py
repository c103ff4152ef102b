"""Place the template mesh on a photo: with the landmark detector, or from hand-placed points.

Both ways give the default face's vertex numbering, regions, contours and FDP labels.

Hand-placed points (the paper's way) are a JSON file::

    {"photo": "me.jpg",                       # optional, relative to the JSON
     "points": {"2.1": [x, y], "2.2": [x, y], ...}}

or just the ``{"label": [x, y]}`` mapping, in photo pixels (x right, y down). Required labels:
:data:`HAND_REQUIRED` (chin 2.1, jaw angles 2.13/2.14, inner lip 2.2-2.9, outer lip 8.1-8.8,
eyelids and pupils 3.1-3.6, nose bottom 9.15, forehead top 11.1 at the hairline middle). Any other
FDP label of the template (2.10-2.12, 4.1-4.6, 5.1-5.4, 9.1-9.3) is used when given. With closed
lips put 2.2 on 2.3, 2.6 on 2.8 and 2.7 on 2.9. The template is carried onto the points by a
thin-plate spline; the lip contours go exactly through the given lip points.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from ttvs import resources
from ttvs.errors import FaceError
from ttvs.face.io import read_photo
from ttvs.face.mesh import (
    LIP_FDP_T,
    REGIONS,
    align_lid_columns,
    close_slit,
    evaluate_recipes,
    measure_fapu,
    push_out_of_holes,
    renderer_landmarks,
    triangulate,
)
from ttvs.kernel import jsonio
from ttvs.native import quiet_stderr
from ttvs.types import Face

log = logging.getLogger(__name__)

#: FDP labels a hand-placed points file must give.
HAND_REQUIRED: tuple[str, ...] = (
    "2.1", "2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9", "2.13", "2.14",
    "3.1", "3.2", "3.3", "3.4", "3.5", "3.6",
    "8.1", "8.2", "8.3", "8.4", "8.5", "8.6", "8.7", "8.8",
    "9.15", "11.1",
)  # fmt: skip

#: Inner-lip pairs that coincide on a closed mouth (merged for the spline).
_SLIT_PAIRS = (("2.2", "2.3"), ("2.6", "2.8"), ("2.7", "2.9"))

_INSTALL_HINT = "pip install 'ttvs[fit]' (mediapipe) or pass a FACE.json / a points JSON"


@cache
def default_template() -> dict[str, Any]:
    """The default face's mesh.json as a dict (recipes, contours, regions, vertices, ...)."""
    return json.loads(resources.read_text("faces/default/mesh.json"))


def have_detector() -> bool:
    """Whether the optional landmark detector (the ``[fit]`` extra, mediapipe) is importable."""
    import importlib.util

    return importlib.util.find_spec("mediapipe") is not None


def detect_landmarks(image: np.ndarray) -> np.ndarray:
    """The 478 MediaPipe FaceMesh landmarks of the largest face, pixels, shape (478, 2).

    Raises :class:`FaceError` if mediapipe is missing or no face is found.
    """
    try:
        import mediapipe as mp  # noqa: F401
        from mediapipe.python.solutions import face_mesh
    except ImportError:
        raise FaceError(f"fitting a photo needs the landmark detector: {_INSTALL_HINT}") from None
    h, w = image.shape[:2]
    with quiet_stderr():  # MediaPipe/absl and LiteRT log lines
        with face_mesh.FaceMesh(
            static_image_mode=True, refine_landmarks=True, max_num_faces=1
        ) as fm:
            res = fm.process(np.ascontiguousarray(image))
    if not res.multi_face_landmarks:
        raise FaceError(
            "no face found in the photo: give a frontal photo of one face, eyes open, mouth closed"
        )
    lm = res.multi_face_landmarks[0].landmark
    pts = np.array([[p.x * w, p.y * h] for p in lm], dtype=np.float64)
    if pts.shape != (478, 2):
        raise FaceError(
            f"landmark detector returned {len(pts)} points, expected 478 (refined irises)"
        )
    return pts


def _assemble(
    image: np.ndarray, verts: np.ndarray, crop: tuple[int, int, int], name: str, photo: str | None
) -> Face:
    tpl = default_template()
    contours = {k: tuple(v) for k, v in tpl["contours"].items()}
    fp = dict(tpl["feature_points"])
    mns = verts[fp["2.2"], 1] - verts[fp["9.15"], 1]
    close_slit(verts, contours, tol_px=0.03 * max(mns, 1.0))
    align_lid_columns(verts, contours)
    kinds = np.array([r["k"] for r in tpl["recipes"]])
    regions = np.asarray(tpl["regions"], dtype=np.int8)
    free = (kinds == "mp") & np.isin(
        regions, [REGIONS["static"], REGIONS["jaw"], REGIONS["cheek"], REGIONS["upper_lip"]]
    )
    block = {i for c in contours if c.startswith(("lip_", "eye_")) for i in contours[c]}
    free &= ~np.isin(np.arange(len(verts)), list(block))
    push_out_of_holes(verts, contours, free, margin_px=0.02 * max(mns, 1.0))
    tris = triangulate(verts, contours)
    fapu = measure_fapu(verts, fp)
    return Face(
        image=image,
        vertices=verts,
        triangles=tris,
        regions=regions,
        feature_points=fp,
        fapu=fapu,
        landmarks=renderer_landmarks(verts, fp, fapu),
        crop=crop,
        name=name,
        contours=contours,
        photo=photo,
    )


def place_on_landmarks(
    image: np.ndarray, landmarks: np.ndarray, name: str = "face", photo: str | None = None
) -> Face:
    """The template evaluated on detector landmarks (478, 2) of ``image``."""
    tpl = default_template()
    h, w = image.shape[:2]
    verts, crop = evaluate_recipes(tpl["recipes"], landmarks, (w, h), tpl["contours"]["face_oval"])
    return _assemble(image, verts, tuple(crop), name, photo)


def _read_points(points: str | Path | Mapping) -> tuple[dict[str, np.ndarray], str | None]:
    base: Path | None = None
    if isinstance(points, (str, Path)):
        p = Path(points)
        if not p.is_file():
            raise FaceError(f"points file {str(p)!r} does not exist")
        try:
            data = jsonio.loads(p.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise FaceError(f"points file {p.name!r} is not valid JSON: {exc}") from None
        base = p.parent
        where = p.name
    else:
        data, where = points, "points"
    if not isinstance(data, Mapping):
        raise FaceError(f"{where}: expected a JSON object of FDP label -> [x, y]")
    photo = data.get("photo") if isinstance(data.get("points"), Mapping) else None
    raw = data["points"] if isinstance(data.get("points"), Mapping) else data
    out: dict[str, np.ndarray] = {}
    for k, v in raw.items():
        try:
            xy = np.asarray(v, dtype=np.float64).reshape(2)
        except (TypeError, ValueError):
            raise FaceError(f"{where}: point {k!r} must be [x, y] in pixels, got {v!r}") from None
        if not np.isfinite(xy).all():
            raise FaceError(f"{where}: point {k!r} is not finite")
        out[str(k)] = xy
    missing = [k for k in HAND_REQUIRED if k not in out]
    if missing:
        raise FaceError(
            f"{where}: missing points {', '.join(missing)} (see ttvs.face.fit.HAND_REQUIRED)"
        )
    if isinstance(photo, str) and base is not None and not Path(photo).is_absolute():
        photo = str(base / photo)
    return out, photo if isinstance(photo, str) else None


def place_on_points(
    image: np.ndarray,
    points: Mapping[str, np.ndarray],
    name: str = "face",
    photo: str | None = None,
) -> Face:
    """The template carried onto hand-placed FDP points by a thin-plate spline."""
    from scipy.interpolate import RBFInterpolator

    tpl = default_template()
    tv = np.asarray(tpl["vertices"], dtype=np.float64)
    fp = tpl["feature_points"]
    h, w = image.shape[:2]
    for k, xy in points.items():
        if not (0 <= xy[0] < w and 0 <= xy[1] < h):
            raise FaceError(f"point {k} = {xy.tolist()} is outside the {w}x{h} photo")
    merged = {a: b for a, b in _SLIT_PAIRS}
    labels, seen = [], set()
    for k in points:  # one control point per vertex (2.4 = 8.3 and 2.5 = 8.4 share one)
        if k in fp and k not in merged.values() and fp[k] not in seen:
            labels.append(k)
            seen.add(fp[k])
    src = np.array(
        [tv[fp[k]] if k not in merged else 0.5 * (tv[fp[k]] + tv[fp[merged[k]]]) for k in labels]
    )
    dst = np.array(
        [points[k] if k not in merged else 0.5 * (points[k] + points[merged[k]]) for k in labels]
    )
    try:
        tps = RBFInterpolator(src, dst - src, kernel="thin_plate_spline", smoothing=0.0)
    except (np.linalg.LinAlgError, ValueError):
        raise FaceError(
            "hand-placed points are degenerate (several points coincide or all on a line)"
        ) from None
    base = tv + tps(tv)
    # The lip contours through the given points: add the hat-interpolated residual at the five
    # control points of each contour (the spline sees merged slit points).
    n = len(tpl["contours"]["lip_inner_upper"]) - 1
    t = np.arange(n + 1) / n
    tk = np.array(sorted(LIP_FDP_T))
    for col, contour in (
        (0, "lip_inner_upper"),
        (1, "lip_inner_lower"),
        (2, "lip_outer_upper"),
        (3, "lip_outer_lower"),
    ):
        idx = np.asarray(tpl["contours"][contour])
        res = np.array([points[LIP_FDP_T[x][col]] - base[fp[LIP_FDP_T[x][col]]] for x in tk])
        base[idx] += np.stack([np.interp(t, tk, res[:, 0]), np.interp(t, tk, res[:, 1])], 1)
    for k, xy in points.items():  # the other given points exactly where placed
        if k in fp and not k.startswith(
            ("2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9", "8.")
        ):
            base[fp[k]] = xy
    verts, crop = evaluate_recipes(
        tpl["recipes"], None, (w, h), tpl["contours"]["face_oval"], base=base
    )
    return _assemble(image, verts, tuple(crop), name, photo)


def fit(photo: str | Path, points: str | Path | Mapping | None = None) -> Face:
    """Place the mesh on a frontal, neutral photo.

    Parameters
    ----------
    photo : str or Path
        JPEG/PNG, at most :data:`ttvs.face.io.MAX_PIXELS` pixels.
    points : str, Path, Mapping or None
        Hand-placed FDP points (a JSON file or a mapping, see the module docstring); None to use
        the landmark detector (the ``[fit]`` extra).

    Returns
    -------
    Face

    Raises
    ------
    FaceError
        Unreadable photo, no face found, detector missing, bad points.
    """
    image = read_photo(photo)
    name = Path(photo).stem
    if points is None:
        lm = detect_landmarks(image)
        return place_on_landmarks(image, lm, name=name, photo=str(photo))
    pts, _ = _read_points(points)
    return place_on_points(image, pts, name=name, photo=str(photo))
