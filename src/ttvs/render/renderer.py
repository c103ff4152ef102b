"""Face + deformed vertices + FAP values -> an RGB frame of the head-and-shoulders crop."""

from __future__ import annotations

import logging

import cv2
import numpy as np

from ttvs.kernel.headpose import HEAD_COLUMNS, HeadRig
from ttvs.render.eyes import EyeLayer
from ttvs.render.framing import DEFAULT_FRAMING, framing_crop
from ttvs.render.head import HeadWarper
from ttvs.render.lids import LidLayer
from ttvs.render.mouth import MouthModel, face_colors, find_inner_lips
from ttvs.render.warp import TriangleWarper
from ttvs.types import N_FAPS, Face

log = logging.getLogger(__name__)

__all__ = ["Renderer", "default_crop"]

#: FAPs 19-22 (close_t_l_eyelid ... close_b_r_eyelid) as columns of a FAP frame
_LID_COLUMNS = slice(18, 22)

#: Margin (output px) around the frame buffer of a turned head: the mouth is drawn in a view
#: shifted by the head's displacement at the mouth, which stays well inside it.
_PAD_PX = 64
_NO_VERTICES = np.zeros(0, dtype=np.intp)


def default_crop(face: Face) -> tuple[int, int, int]:
    """The square crop ``(x, y, size)`` in photo pixels of the default framing (``portrait``).

    See :mod:`ttvs.render.framing`; a face without the feature points a framing needs gets the
    ``photo`` framing (``face.crop``, else the photo's centred square).
    """
    try:
        return framing_crop(face, DEFAULT_FRAMING)
    except KeyError:
        return framing_crop(face, "photo")


#: Below this roll the interior is drawn in image axes: its teeth would tilt by less than 1 px
#: across a 100 px mouth, and the face-aligned path resamples it once more.
UPRIGHT_ROLL_RAD = float(np.radians(0.5))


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
        ``(x, y, size)`` square in photo pixels. It may extend past the photo's edges (the border
        pixels are repeated).
    framing : str, optional
        When ``crop`` is not given: ``portrait``, ``photo`` or ``mouth`` (see
        :mod:`ttvs.render.framing`); default :func:`default_crop` (``portrait``).
    head : HeadRig, optional
        Turn the head by FAPs 48-50 (:mod:`ttvs.render.head`); without it the head stays still.

    Notes
    -----
    On a tilted photo (roll of at least :data:`UPRIGHT_ROLL_RAD`) the mouth interior is drawn in
    the face's own axes: the region around the mouth is turned upright, the interior drawn there,
    and only the change it made is turned back into the frame, so the teeth stay upright relative
    to the face.
    """

    def __init__(
        self,
        face: Face,
        *,
        size: int = 512,
        crop: tuple | None = None,
        framing: str | None = None,
        head: HeadRig | None = None,
    ) -> None:
        if int(size) < 16:
            raise ValueError(f"size={size} is too small (at least 16 px)")
        self.face = face
        self.size = int(size)
        if crop is None:
            crop = default_crop(face) if framing is None else framing_crop(face, framing)
        cx, cy, cs = (int(c) for c in crop)
        if cs <= 0:
            raise ValueError(f"crop size {cs} must be positive")
        self.crop = (cx, cy, cs)
        self.scale = self.size / cs
        self._offset = np.array([cx, cy], dtype=np.float64)
        # the irises are drawn over the warped frame, turned by the gaze: the mesh warps the
        # photo without them (sclera behind), see ttvs.render.eyes
        self.eyes = EyeLayer(face, self.scale)
        self.image = self._crop_image(self.eyes.base_image(face.image), cx, cy, cs)
        self.neutral_photo = np.asarray(face.vertices, dtype=np.float64)
        self.neutral = self.to_output(self.neutral_photo)
        self._warper = TriangleWarper(self.image, self.neutral, face.triangles)
        lips = find_inner_lips(face)
        mns = float(face.fapu.get("MNS0", 0.0)) * self.scale
        mw = float(face.fapu.get("MW0", 0.0)) * self.scale
        self._upright: tuple[np.ndarray, np.ndarray, np.ndarray, tuple[int, int]] | None = None
        self.mouth = None
        if lips and mns > 0 and mw > 0:
            neutral = self.neutral
            if abs(face.roll_rad) >= UPRIGHT_ROLL_RAD:
                neutral = self._upright_frame(lips, mns, mw)
            self.mouth = MouthModel(lips, neutral, mns, mw, face_colors(face))
        self._tris = np.asarray(face.triangles, dtype=np.intp)
        self._lips = (
            None
            if self.mouth is None
            else np.concatenate([self.mouth.lips.upper, self.mouth.lips.lower])
        )
        self._v_buf: np.ndarray | None = None  # buffers of turned frames, made on the first
        self._tri_buf = np.zeros(0, dtype=np.intp)
        self.lids = LidLayer(face)
        self._head = (
            None
            if head is None
            else HeadWarper(head, self.neutral, self._tris, self.size, self.scale, self.to_output)
        )

    def _upright_frame(self, lips, mns: float, mw: float) -> np.ndarray:
        """Set up the face-aligned patch around the mouth; the neutral mesh in its pixels.

        The patch is a fixed rectangle of the upright face around the neutral mouth, wide and deep
        enough for any opening (2 MW0 wide, from 1.5 MNS0 above to 3.5 MNS0 below the mouth
        centre); ``u = axes.T (p - c) + c - origin`` maps output pixels ``p`` into it.
        """
        axes = np.asarray(self.face.axes, dtype=np.float64)
        ring = np.concatenate([lips.upper, lips.lower])
        c = self.neutral[ring].mean(axis=0)
        up = (self.neutral - c) @ axes + c
        origin = np.floor(up[ring].mean(axis=0) - (mw, 1.5 * mns))
        shape = (int(np.ceil(2.0 * mw)) + 1, int(np.ceil(5.0 * mns)) + 1)  # (w, h)
        # patch pixel (i, j) -> output pixel: p = axes ((i, j) + origin - c) + c
        to_out = np.hstack([axes, (axes @ (origin - c) + c)[:, None]])
        self._upright = (axes, c - origin, to_out, shape)
        return up - origin

    def _draw_mouth_upright(self, out: np.ndarray, v_out: np.ndarray, f: np.ndarray) -> None:
        """Draw the interior in the face-aligned patch and add its change back into ``out``."""
        assert self._upright is not None and self.mouth is not None
        axes, shift, to_out, (pw, ph) = self._upright
        c = shift  # the pivot in patch pixels: u = axes.T (p - c_out) + c
        c_out = to_out[:, 2] + axes @ c  # the pivot in output pixels
        v_patch = (v_out - c_out) @ axes + c
        patch = cv2.warpAffine(
            out,
            to_out,
            (pw, ph),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )
        if not self.mouth.draw(patch, v_patch, f):
            return
        # back into the frame over the opening (dilated by a pixel: its anti-aliased edge); the
        # rest of the frame keeps its own pixels, so only the interior is resampled twice
        up, lo = v_out[self.mouth.lips.upper], v_out[self.mouth.lips.lower]
        ring = np.concatenate([up, lo[::-1]])
        x0, y0 = np.maximum(np.floor(ring.min(axis=0)).astype(int) - 2, 0)
        x1, y1 = np.minimum(np.ceil(ring.max(axis=0)).astype(int) + 3, (self.size, self.size))
        if x1 <= x0 or y1 <= y0:
            return
        mask = np.zeros((int(y1 - y0), int(x1 - x0)), dtype=np.uint8)
        pts = np.round((ring - (x0, y0)) * 16.0).astype(np.int32)  # 1/16 px (shift=4)
        cv2.fillPoly(mask, [pts], 1, lineType=cv2.LINE_8, shift=4)
        mask = cv2.dilate(mask, np.ones((3, 3), np.uint8)).astype(bool)
        # output pixel (x0 + i, y0 + j) -> patch pixel
        back = np.hstack([axes.T, (axes.T @ (np.array([x0, y0], float) - c_out) + c)[:, None]])
        drawn = cv2.warpAffine(
            patch,
            back,
            (int(x1 - x0), int(y1 - y0)),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )
        region = out[y0:y1, x0:x1]
        region[mask] = drawn[mask]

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
        """The cropped, scaled photo: uint8 ``(size, size, 3)`` RGB (a copy), irises at rest."""
        out = self.image.copy()
        self.eyes.draw(out, self.neutral, np.zeros(N_FAPS))
        return out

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
        vertices = np.ascontiguousarray(vertices, dtype=np.float64)
        if vertices.shape != self.neutral_photo.shape:
            raise ValueError(
                f"vertices have shape {vertices.shape}, the face mesh {self.neutral_photo.shape}"
            )
        if self._head is not None and fap_values is not None:
            f = np.asarray(fap_values, dtype=np.float64)
            if np.any(f[HEAD_COLUMNS]):
                return self._frame_turned(vertices, f)
        out = self.image.copy()
        f = np.zeros(N_FAPS) if fap_values is None else np.asarray(fap_values, dtype=np.float64)
        tris = self.moving_triangles(vertices)
        v_out = self.to_output(vertices)
        if tris.size == 0:
            self.eyes.draw(out, v_out, f)
            return out
        lid = self.lids.is_lid[tris]
        self._warper.warp(v_out, out, tris[~lid])
        # the irises, in the eye opening up to the lid's lash line (and a pixel under a lowered
        # lid: its anti-aliased edge is blended over them)
        self.eyes.draw(out, v_out, f, under_lid_px=1.0)
        # the upper lids' skin slides over the (still) eye opening: drawn last, anti-aliased
        self.lids.draw(self._warper, out, v_out, tris[lid])
        if self.mouth is not None:
            if self._upright is None:
                self.mouth.draw(out, v_out, f)
            else:
                self._draw_mouth_upright(out, v_out, f)
        return out

    def _frame_turned(self, vertices: np.ndarray, f: np.ndarray) -> np.ndarray:
        """A frame with the head turned (FAPs 48-50): one backward map, one remap.

        The head's smooth backward map (:mod:`ttvs.render.head`) covers the moving part of the
        frame; the triangles the FAPs deform are drawn into the same map at their turned positions
        (each vertex moved exactly by the head displacement), so the photo is resampled once.
        The mouth interior is drawn in a view of the frame shifted by the head's (whole-pixel)
        displacement at the mouth, where the mouth model's neutral geometry is valid.
        """
        from ttvs.render import kernels  # numba: imported on the first turned frame

        head = self._head
        assert head is not None
        angles = f[HEAD_COLUMNS]
        size, pad = self.size, _PAD_PX
        if self._v_buf is None:  # buffers reused by every turned frame
            self._v_buf = np.empty((2, len(self.neutral), 2), dtype=np.float64)
            self._tri_buf = np.empty(len(self._tris), dtype=np.intp)
        # The frame lives in a flat buffer with `pad` rows (and pixels) of margin before and
        # after it: the frame itself is a C-contiguous view, and the mouth's shifted view of it
        # (below) is a strided view of the same memory.
        row = size * 3
        margin = pad * row + pad * 3
        buf = np.empty(2 * margin + size * row, dtype=np.uint8)
        out = buf[margin : margin + size * row].reshape(size, size, 3)
        v_out, v_fin = self._v_buf
        lips = self._lips if self._lips is not None else _NO_VERTICES
        shift = head.turn_vertices(
            np.ascontiguousarray(vertices), self._offset, angles, v_out, v_fin, lips
        )
        tris = self._tri_buf[
            : kernels.moving_triangles(vertices, self.neutral_photo, self._tris, self._tri_buf)
        ]
        warper = self._warper
        # while the lids close (FAPs 19-22), as in a still frame, they are drawn last as their
        # own anti-aliased layer (in the one map their sliding edge was stair-stepped); the map
        # keeps the eye open under them. Otherwise they stay in the map (cheaper: no layer).
        if np.any(f[_LID_COLUMNS]):
            lid = self.lids.is_lid[tris]
            lid_tris, tris = tris[lid], tris[~lid]
        else:
            lid_tris = tris[:0]
        got = head.source_map(angles, (v_fin, warper.neutral, warper.triangles, tris))
        if got is not None:
            m1, m2, (x0, y0, x1, y1) = got
            cv2.remap(
                self.image,
                m1,
                m2,
                cv2.INTER_LINEAR,
                dst=out[y0:y1, x0:x1],
                borderMode=cv2.BORDER_REPLICATE,
            )
            # the rest of the frame is the photo
            out[:y0] = self.image[:y0]
            out[y1:] = self.image[y1:]
            out[y0:y1, :x0] = self.image[y0:y1, :x0]
            out[y0:y1, x1:] = self.image[y0:y1, x1:]
        else:  # the head barely moves: the deformed triangles alone, where they are
            out[:] = self.image
            if tris.size:
                warper.warp(v_fin, out, tris)
        self.eyes.draw(out, v_fin, f, under_lid_px=1.0)
        self.lids.draw(warper, out, v_fin, lid_tris)
        if self.mouth is not None:
            dx, dy = (int(min(max(round(c), -pad), pad)) for c in shift)
            self._draw_mouth_shifted(buf, margin, out, v_fin - (dx, dy), dx, dy, f)
        return out

    def _draw_mouth_shifted(
        self,
        buf: np.ndarray,
        margin: int,
        out: np.ndarray,
        shifted: np.ndarray,
        dx: int,
        dy: int,
        f: np.ndarray,
    ) -> None:
        """Draw the interior in a view of ``out`` whose pixel ``(x, y)`` is ``out[y + dy, x + dx]``.

        The view is a strided view of ``buf`` (``out`` with its margins); its pixel rows run on
        into the next frame row past the left and right edges, so it is used only when the
        mouth's region (the lips' box with a mouth width around it) stays inside the frame.
        Otherwise (a mouth at the frame's edge) the frame is copied into a padded canvas.
        """
        assert self.mouth is not None
        size, pad = self.size, _PAD_PX
        draw = self.mouth.draw if self._upright is None else self._draw_mouth_upright
        if self._mouth_inside(shifted, dx, dy):
            start = margin + (dy * size + dx) * 3
            view = np.lib.stride_tricks.as_strided(
                buf[start:], shape=(size, size, 3), strides=(size * 3, 3, 1), writeable=True
            )
            draw(view, shifted, f)
            return
        canvas = np.empty((size + 2 * pad, size + 2 * pad, 3), dtype=np.uint8)
        canvas[pad : pad + size, pad : pad + size] = out
        draw(canvas[pad + dy : pad + dy + size, pad + dx : pad + dx + size], shifted, f)
        out[:] = canvas[pad : pad + size, pad : pad + size]

    def _mouth_inside(self, shifted: np.ndarray, dx: int, dy: int) -> bool:
        """Whether the lips' box, a mouth width (MW0) around it, lies inside the frame once shifted
        by ``(dx, dy)``: the interior draws only there."""
        assert self.mouth is not None and self._lips is not None
        lips = shifted[self._lips]
        reach = float(self.mouth.mw) + 4.0
        lo = lips.min(axis=0) - reach + (dx, dy)
        hi = lips.max(axis=0) + reach + (dx, dy)
        return bool(lo.min() >= 0 and hi.max() <= self.size - 1)
