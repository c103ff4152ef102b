"""ttvs.face: the 2D face model (paper section 3, spec section 7).

A triangle mesh over a frontal neutral photo, its MPEG-4 feature points (FDP labels), regions and
FAPUs, and the linear FAP -> vertex deformation.

Public API
----------
- :func:`load_face` (None -> default face, a face JSON, or a photo fitted on the fly)
- :func:`fit` (photo [+ hand-placed points] -> Face), :func:`save_face`, :func:`draw_mesh`
- :func:`deformer` -> :class:`Deformer` (``deformer(face)(values)`` -> vertex positions)
- :data:`REGIONS`, :data:`MAX_PIXELS`

Examples
--------
>>> import numpy as np
>>> face = load_face()
>>> d = deformer(face)
>>> bool(np.array_equal(d(np.zeros(68)), face.vertices))
True
"""

from __future__ import annotations

import logging
from functools import cache
from pathlib import Path

from ttvs import resources
from ttvs.errors import FaceError
from ttvs.face.deform import Deformer, deformer
from ttvs.face.draw import draw_mesh
from ttvs.face.fit import HAND_REQUIRED, fit, have_detector
from ttvs.face.head import head_rig
from ttvs.face.io import MAX_PIXELS, face_from_json, load_face_json, read_photo, save_face
from ttvs.face.mesh import REGION_NAMES, REGIONS, REQUIRED_FDPS
from ttvs.types import Face

log = logging.getLogger(__name__)

#: Photo suffixes accepted by :func:`load_face` as "fit this photo".
PHOTO_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".webp", ".tif", ".tiff")


@cache
def default_face() -> Face:
    """The packaged default face (``ttvs/data/faces/default``), cached."""
    import json

    d = json.loads(resources.read_text("faces/default/mesh.json"))
    path = resources.data_path("faces/default/face.jpg")
    from importlib.resources import as_file

    with as_file(path) as real:
        image = read_photo(real)
        face = face_from_json(d, Path(real).parent, "faces/default/mesh.json", image=image)
    for arr in (face.image, face.vertices, face.triangles, face.regions):
        arr.setflags(write=False)  # shared by every caller: never modified in place
    return Face(
        image=face.image,
        vertices=face.vertices,
        triangles=face.triangles,
        regions=face.regions,
        feature_points=face.feature_points,
        fapu=face.fapu,
        landmarks=face.landmarks,
        crop=face.crop,
        name="default",
        contours=face.contours,
        photo=str(path),
    )


def load_face(spec: str | Path | None = None) -> Face:
    """The face to animate.

    Parameters
    ----------
    spec : str, Path or None
        None or ``"default"``: the packaged default face. A ``.json`` path: our face JSON (see
        :mod:`ttvs.face.io`). A photo path (``.jpg``, ``.png``, ...): fitted on the fly with the
        landmark detector of the ``[fit]`` extra.

    Raises
    ------
    FaceError
        A missing, corrupt or huge file, a JSON with missing points, a photo without a face, or a
        photo when the detector is not installed.
    """
    if spec is None or str(spec) == "default":
        return default_face()
    p = Path(spec)
    suffix = p.suffix.lower()
    if suffix == ".json":
        return load_face_json(p)
    if suffix in PHOTO_SUFFIXES or p.is_file():
        if not p.is_file():
            raise FaceError(f"photo {str(p)!r} does not exist")
        if suffix not in PHOTO_SUFFIXES:
            raise FaceError(f"face {str(p)!r}: give a FACE.json or a photo (.jpg, .png)")
        read_photo(p)  # bad photos fail with their own message before the detector check
        if not have_detector():
            raise FaceError(
                f"fitting the photo {p.name!r} needs the landmark detector: "
                "pip install 'ttvs[fit]', "
                "or pass a FACE.json made by `ttvs fit`"
            )
        return fit(p)
    raise FaceError(
        f"face {str(p)!r} does not exist (give a FACE.json, a photo, or nothing for the default)"
    )


__all__ = [
    "Face",
    "Deformer",
    "deformer",
    "head_rig",
    "load_face",
    "default_face",
    "fit",
    "save_face",
    "draw_mesh",
    "have_detector",
    "HAND_REQUIRED",
    "REQUIRED_FDPS",
    "REGIONS",
    "REGION_NAMES",
    "MAX_PIXELS",
]
