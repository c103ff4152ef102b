"""Reading photos safely and reading/writing our face JSON format.

Face JSON (``format: "ttvs-face"``, ``version: 1``)::

    {
      "format": "ttvs-face", "version": 1, "name": "default",
      "photo": "face.jpg",               # path relative to the JSON file (or absolute)
      "image_size": [W, H],
      "crop": [x, y, side],
      "vertices": [[x, y], ...],         # pixels, x right, y down
      "triangles": [[a, b, c], ...],     # positive signed area in image coordinates
      "regions": [code, ...],            # per vertex, see "region_names"
      "region_names": ["static", ...],   # code -> name
      "feature_points": {"2.1": vertex, ...},
      "fapu": {"MNS0": px, "MW0": px, "ENS0": px, "ES0": px, "IRISD0": px},
      "contours": {"lip_inner_upper": [vertex, ...], ...},
      "landmarks": {"upper_teeth_edge": [[x, y], ...], ...},
      "recipes": [...]                   # optional: how each vertex is built from landmarks
    }
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ttvs.errors import FaceError
from ttvs.face.mesh import FAPU_NAMES, REGION_NAMES, REQUIRED_FDPS, renderer_landmarks, signed_areas
from ttvs.kernel import atomic, jsonio
from ttvs.types import Face

log = logging.getLogger(__name__)

#: Largest photo accepted, in pixels (width x height), checked from the header before decoding.
MAX_PIXELS = 40_000_000

FORMAT = "ttvs-face"
VERSION = 1


def read_photo(path: str | Path) -> np.ndarray:
    """Read a photo as RGB uint8 (H, W, 3), refusing what cannot be a usable face photo.

    The header is read first (PIL's lazy open): images over :data:`MAX_PIXELS` are refused
    before any pixel is decoded, which also defeats decompression bombs.

    Raises
    ------
    FaceError
        Missing file, not an image, corrupt/truncated data, too large, or too small.
    """
    from PIL import Image, ImageOps, UnidentifiedImageError

    p = Path(path)
    if not p.is_file():
        raise FaceError(f"photo {str(p)!r} does not exist (give a JPEG or PNG file)")
    try:
        with Image.open(p) as im:
            w, h = im.size
            if w * h > MAX_PIXELS:
                raise FaceError(
                    f"photo {p.name!r} is {w}x{h} = {w * h / 1e6:.1f} megapixels, over the "
                    "limit of "
                    f"{MAX_PIXELS / 1e6:.0f}; scale it down first"
                )
            if min(w, h) < 64:
                raise FaceError(
                    f"photo {p.name!r} is only {w}x{h} pixels; give at least 64x64 "
                    "(256x256 or more works best)"
                )
            # PIL's own bomb guard would only warn below 2x its limit; ours is stricter.
            im.draft("RGB", (w, h))
            # phone photos are often stored sideways with an EXIF orientation tag
            rgb = ImageOps.exif_transpose(im).convert("RGB")
            arr = np.asarray(rgb, dtype=np.uint8)
    except FaceError:
        raise
    except Image.DecompressionBombError:
        raise FaceError(
            f"photo {p.name!r} is far over the limit of {MAX_PIXELS / 1e6:.0f} megapixels; "
            "scale it down first"
        ) from None
    except UnidentifiedImageError as exc:
        raise FaceError(
            f"photo {p.name!r} is not a readable image ({exc.__class__.__name__})"
        ) from None
    except (OSError, ValueError, SyntaxError) as exc:
        raise FaceError(f"photo {p.name!r} is corrupt or truncated: {exc}") from None
    if arr.ndim != 3 or arr.shape[2] != 3:
        raise FaceError(f"photo {p.name!r} did not decode to an RGB image")
    return np.ascontiguousarray(arr)


def _num(x: float) -> float:
    return round(float(x), 3)


def face_to_json(
    face: Face, photo_ref: str | None = None, extra: Mapping[str, Any] | None = None
) -> dict:
    """The JSON-able dict of a face (see the module docstring)."""
    d: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "name": face.name,
        "photo": photo_ref if photo_ref is not None else face.photo,
        "image_size": [int(face.image.shape[1]), int(face.image.shape[0])],
        "crop": [int(c) for c in face.crop],
        "vertices": [[_num(x), _num(y)] for x, y in face.vertices],
        "triangles": face.triangles.astype(int).tolist(),
        "regions": face.regions.astype(int).tolist(),
        "region_names": list(REGION_NAMES),
        "feature_points": {k: int(v) for k, v in face.feature_points.items()},
        "fapu": {k: _num(v) for k, v in face.fapu.items()},
        "contours": {k: [int(i) for i in v] for k, v in face.contours.items()},
        "landmarks": {
            k: [[_num(x), _num(y)] for x, y in np.asarray(v)] for k, v in face.landmarks.items()
        },
    }
    if extra:
        d.update(extra)
    return d


def dumps_face(d: Mapping[str, Any]) -> str:
    """Compact but diff-friendly JSON: one top-level key per line, lists on one line each row."""
    lines = ["{"]
    items = list(d.items())
    for n, (k, v) in enumerate(items):
        comma = "," if n < len(items) - 1 else ""
        if isinstance(v, list) and v and isinstance(v[0], (list, dict)):
            rows = [json.dumps(r, ensure_ascii=False, separators=(",", ":")) for r in v]
            body = ",\n    ".join(rows)
            lines.append(f'  "{k}": [\n    {body}\n  ]{comma}')
        elif isinstance(v, dict) and v and all(isinstance(x, list) for x in v.values()):
            rows = [
                f"{json.dumps(kk)}: {json.dumps(vv, separators=(',', ':'))}" for kk, vv in v.items()
            ]
            body = ",\n    ".join(rows)
            lines.append(f'  "{k}": {{\n    {body}\n  }}{comma}')
        else:
            lines.append(f'  "{k}": {json.dumps(v, ensure_ascii=False)}{comma}')
    lines.append("}")
    return "\n".join(lines) + "\n"


def save_png_atomic(rgb: np.ndarray, path: str | Path, what: str = "image") -> Path:
    """Write an RGB uint8 image as PNG, atomically (:class:`OutputError` if that fails)."""
    from PIL import Image

    from ttvs.errors import OutputError

    try:
        with atomic.atomic_output(path, suffix=".png") as tmp:
            Image.fromarray(rgb).save(tmp, format="PNG")
    except (OSError, ValueError) as exc:
        raise OutputError(f"cannot write the {what} {str(path)!r}: {exc}") from None
    return Path(path)


def save_face(face: Face, path: str | Path) -> Path:
    """Write ``face`` as our face JSON at ``path``, referencing its photo.

    The photo reference is made relative to the JSON's folder when possible. If the face has no
    photo path (fitted from an in-memory image), the image is written beside the JSON as
    ``<stem>.png``. The file appears atomically (written to a temporary name, then renamed).
    """
    from ttvs.errors import OutputError

    out = Path(path)
    if out.suffix.lower() != ".json":
        raise OutputError(f"face output {str(out)!r} must end in .json")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        photo = face.photo
        if photo is None or not Path(photo).is_file():
            img_path = out.with_suffix(".png")
            save_png_atomic(face.image, img_path)
            photo = str(img_path)
        photo_abs = Path(photo).resolve()
        try:
            ref = str(photo_abs.relative_to(out.parent.resolve()))
        except ValueError:
            import os

            ref = os.path.relpath(photo_abs, out.parent.resolve())
        atomic.write_text(out, dumps_face(face_to_json(face, ref)))
    except OSError as exc:
        raise OutputError(f"cannot write face file {str(out)!r}: {exc.strerror or exc}") from None
    return out


def _arr(d: Mapping[str, Any], key: str, file: str, shape_tail: int, dtype) -> np.ndarray:
    try:
        a = np.asarray(d[key], dtype=dtype)
    except KeyError:
        raise FaceError(f"face file {file}: missing {key!r}") from None
    except (TypeError, ValueError):
        raise FaceError(f"face file {file}: {key!r} is not a numeric table") from None
    if a.ndim != 2 or a.shape[1] != shape_tail or len(a) == 0:
        raise FaceError(f"face file {file}: {key!r} must be a non-empty list of {shape_tail}-lists")
    return a


def face_from_json(
    d: Mapping[str, Any], base: Path, file: str, image: np.ndarray | None = None
) -> Face:
    """Build and validate a :class:`Face` from a face-JSON dict; photos relative to ``base``."""
    if not isinstance(d, Mapping) or d.get("format") != FORMAT:
        raise FaceError(f'face file {file}: not a ttvs face (expected "format": "{FORMAT}")')
    verts = _arr(d, "vertices", file, 2, np.float64)
    tris = _arr(d, "triangles", file, 3, np.int64)
    if not np.isfinite(verts).all():
        raise FaceError(f"face file {file}: vertices contain NaN or infinity")
    nv = len(verts)
    if tris.min() < 0 or tris.max() >= nv:
        raise FaceError(f"face file {file}: a triangle refers to a vertex outside 0..{nv - 1}")
    regions = np.asarray(d.get("regions", [0] * nv), dtype=np.int8)
    if regions.shape != (nv,) or regions.min() < 0 or regions.max() >= len(REGION_NAMES):
        raise FaceError(
            f"face file {file}: 'regions' must give one code 0..{len(REGION_NAMES) - 1} per vertex"
        )
    fp_raw = d.get("feature_points")
    if not isinstance(fp_raw, Mapping):
        raise FaceError(f"face file {file}: missing 'feature_points'")
    missing = [k for k in REQUIRED_FDPS if k not in fp_raw]
    if missing:
        raise FaceError(f"face file {file}: missing feature points {', '.join(missing)}")
    try:
        fp = {str(k): int(v) for k, v in fp_raw.items()}
    except (TypeError, ValueError):
        raise FaceError(
            f"face file {file}: feature points must map labels to vertex indices"
        ) from None
    bad = [k for k, v in fp.items() if not 0 <= v < nv]
    if bad:
        raise FaceError(f"face file {file}: feature points {', '.join(bad)} refer to no vertex")
    contours = {str(k): tuple(int(i) for i in v) for k, v in d.get("contours", {}).items()}
    from ttvs.face.mesh import LIP_CONTOURS

    need = [*LIP_CONTOURS, *(f"eye_{s}_{p}" for s in "rl" for p in ("upper", "lower", "pupil"))]
    miss_c = [c for c in need if c not in contours]
    if miss_c:
        raise FaceError(f"face file {file}: missing contours {', '.join(miss_c)}")
    if any(not 0 <= i < nv for c in contours.values() for i in c):
        raise FaceError(f"face file {file}: a contour refers to a vertex outside 0..{nv - 1}")
    area = signed_areas(verts, tris)
    if (area <= 0).any():
        raise FaceError(
            f"face file {file}: {(area <= 0).sum()} triangles are degenerate or flipped "
            "(all must have positive area in image coordinates)"
        )
    photo_ref = d.get("photo")
    if image is None:
        if not isinstance(photo_ref, str) or not photo_ref:
            raise FaceError(f"face file {file}: missing 'photo' (path of the face photo)")
        photo_path = Path(photo_ref)
        if not photo_path.is_absolute():
            photo_path = base / photo_path
        image = read_photo(photo_path)
        photo_str: str | None = str(photo_path)
    else:
        photo_str = None
    h, w = image.shape[:2]
    crop_raw = d.get("crop") or [0, 0, min(w, h)]
    try:
        crop = tuple(int(c) for c in crop_raw)
    except (TypeError, ValueError):
        raise FaceError(f"face file {file}: 'crop' must be [x, y, side]") from None
    if len(crop) != 3 or not 0 < crop[2] <= 3 * max(w, h):
        raise FaceError(
            f"face file {file}: 'crop' must be [x, y, side] with 0 < side <= 3 x photo size"
        )
    # The mesh lies on the photo, or on the crop box where it reaches past the photo's edges.
    lo = np.minimum([0.0, 0.0], crop[:2]) - 1.0
    hi = np.maximum([w, h], np.add(crop[:2], crop[2])) + 1.0
    if (verts < lo).any() or (verts > hi).any():
        raise FaceError(
            f"face file {file}: vertices fall outside the {w}x{h} photo and its crop box"
        )
    from ttvs.face.mesh import measure_fapu

    fapu_raw = d.get("fapu")
    fapu = measure_fapu(verts, fp)
    if isinstance(fapu_raw, Mapping) and all(k in fapu_raw for k in FAPU_NAMES):
        try:
            fapu = {k: float(fapu_raw[k]) for k in FAPU_NAMES}
        except (TypeError, ValueError):
            raise FaceError(f"face file {file}: 'fapu' values must be numbers") from None
        if not all(math.isfinite(v) and v > 0 for v in fapu.values()):
            raise FaceError(f"face file {file}: 'fapu' values must be positive")
    lms = renderer_landmarks(verts, fp, fapu)
    for k, v in (d.get("landmarks") or {}).items():
        try:
            lms[str(k)] = np.asarray(v, dtype=np.float64).reshape(-1, 2)
        except (TypeError, ValueError):
            raise FaceError(f"face file {file}: landmark {k!r} is not a list of [x, y]") from None
    return Face(
        image=image,
        vertices=verts,
        triangles=tris.astype(np.int32),
        regions=regions,
        feature_points=fp,
        fapu=fapu,
        landmarks=lms,
        crop=crop,  # type: ignore[arg-type]
        name=str(d.get("name") or Path(file).stem),
        contours=contours,
        photo=photo_str,
    )


def load_face_json(path: str | Path) -> Face:
    """Read our face JSON (its photo path relative to the JSON's folder)."""
    p = Path(path)
    if not p.is_file():
        raise FaceError(f"face file {str(p)!r} does not exist")
    try:
        d = jsonio.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FaceError(f"face file {p.name!r} is not valid JSON: {exc}") from None
    return face_from_json(d, p.parent, p.name)
