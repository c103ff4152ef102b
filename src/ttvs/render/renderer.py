"""Face + deformed vertices + FAP values -> an RGB frame of the head-and-shoulders crop."""

from __future__ import annotations

import logging

import cv2
import numpy as np

from ttvs.render.lids import LidLayer
from ttvs.render.mouth import MouthModel, find_inner_lips
from ttvs.render.warp import TriangleWarper
from ttvs.types import N_FAPS, Face

log = logging.getLogger(__name__)

__all__ = ["Renderer", "default_crop"]


def default_crop(face: Face) -> tuple[int, int, int]:
    """A square head-and-shoulders crop ``(x, y, size)`` in photo pixels.

    ``face.crop`` when it is set; otherwise a square around the mesh, 1.25 times its larger side,
    kept inside the photo (and no larger than the photo's shorter side).
    """
    if face.crop and int(face.crop[2]) > 0:
        return int(face.crop[0]), int(face.crop[1]), int(face.crop[2])
    h, w = face.image.shape[:2]
    v = np.asarray(face.vertices, dtype=np.float64)
    lo, hi = v.min(axis=0), v.max(axis=0)
    size = int(round(min(1.25 * float((hi - lo).max()), h, w)))
    cx, cy = (lo + hi) / 2.0
    x = int(round(np.clip(cx - size / 2.0, 0, w - size)))
    y = int(round(np.clip(cy - size / 2.0, 0, h - size)))
    return x, y, size


class Renderer:
    """Renders frames of one face at one size.

    Everything that depends only on the face is done once here: the photo is cropped and scaled to
    ``size x size``, the neutral mesh transformed to output pixels, and the mouth located. A frame
    then costs a warp of the moved triangles and the mouth interior.

    Parameters
    ----------
    face : Face
        The face model (photo, mesh, feature points, FAPU).
    size : int
        Output width and height in pixels.
    crop : tuple of int, optional
        ``(x, y, size)`` square in photo pixels; default :func:`default_crop`. It may extend past
        the photo's edges (the border pixels are repeated).
    """

    def __init__(self, face: Face, *, size: int = 512, crop: tuple | None = None) -> None:
        if int(size) < 16:
            raise ValueError(f"size={size} is too small (at least 16 px)")
        self.face = face
        self.size = int(size)
        cx, cy, cs = (int(c) for c in (crop if crop is not None else default_crop(face)))
        if cs <= 0:
            raise ValueError(f"crop size {cs} must be positive")
        self.crop = (cx, cy, cs)
        self.scale = self.size / cs
        self._offset = np.array([cx, cy], dtype=np.float64)
        self.image = self._crop_image(face.image, cx, cy, cs)
        self.neutral_photo = np.asarray(face.vertices, dtype=np.float64)
        self.neutral = self.to_output(self.neutral_photo)
        self._warper = TriangleWarper(self.image, self.neutral, face.triangles)
        lips = find_inner_lips(face)
        mns = float(face.fapu.get("MNS0", 0.0)) * self.scale
        mw = float(face.fapu.get("MW0", 0.0)) * self.scale
        self.mouth = (
            MouthModel(lips, self.neutral, mns, mw) if lips and mns > 0 and mw > 0 else None
        )
        self._tris = np.asarray(face.triangles, dtype=np.intp)
        self.lids = LidLayer(face)

    def _crop_image(self, image: np.ndarray, x: int, y: int, s: int) -> np.ndarray:
        h, w = image.shape[:2]
        pad = max(0, -x, -y, x + s - w, y + s - h)
        if pad:
            image = cv2.copyMakeBorder(image, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
            x, y = x + pad, y + pad
        region = image[y : y + s, x : x + s]
        interp = cv2.INTER_AREA if self.size < s else cv2.INTER_CUBIC
        return np.ascontiguousarray(
            cv2.resize(region, (self.size, self.size), interpolation=interp)
        )

    def to_output(self, points: np.ndarray) -> np.ndarray:
        """Photo pixel coordinates -> output pixel coordinates (pixel centres at integers)."""
        return (np.asarray(points, dtype=np.float64) - self._offset + 0.5) * self.scale - 0.5

    def neutral_frame(self) -> np.ndarray:
        """The cropped, scaled photo: uint8 ``(size, size, 3)`` RGB (a copy)."""
        return self.image.copy()

    def moving_triangles(self, vertices: np.ndarray) -> np.ndarray:
        """Indices of the triangles with a vertex away from its neutral position (photo px)."""
        moved = np.any(vertices != self.neutral_photo, axis=1)
        return np.flatnonzero(moved[self._tris].any(axis=1))

    def frame(self, vertices: np.ndarray, fap_values: np.ndarray | None = None) -> np.ndarray:
        """One frame.

        Parameters
        ----------
        vertices : ndarray, float64, shape (V, 2)
            Deformed vertex positions in the photo's pixels.
        fap_values : ndarray, shape (68,), optional
            The FAP values of this frame (FAP units) for the mouth interior; zeros if omitted.

        Returns
        -------
        ndarray, uint8, shape (size, size, 3)
            RGB.
        """
        vertices = np.asarray(vertices, dtype=np.float64)
        if vertices.shape != self.neutral_photo.shape:
            raise ValueError(
                f"vertices have shape {vertices.shape}, the face mesh {self.neutral_photo.shape}"
            )
        out = self.image.copy()
        tris = self.moving_triangles(vertices)
        if tris.size == 0:
            return out
        v_out = self.to_output(vertices)
        lid = self.lids.is_lid[tris]
        self._warper.warp(v_out, out, tris[~lid])
        # the upper lids' skin slides over the (still) eye opening: drawn last, anti-aliased
        self.lids.draw(self._warper, out, v_out, tris[lid])
        if self.mouth is not None:
            f = np.zeros(N_FAPS) if fap_values is None else np.asarray(fap_values, dtype=np.float64)
            self.mouth.draw(out, v_out, f)
        return out
