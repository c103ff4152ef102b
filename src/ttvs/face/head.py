"""The head rig of a face: which mesh vertices turn with the head, and how deep each one is.

Geometry from the face's own outline (``face_oval`` contour) and feature points, so every face
(the default one, a fitted photo) gets its rig without hand work:

- weight 1 inside the head: the face oval scaled by ``HEAD_SCALE`` (1.6, which takes in the hair
  and the ears the margin rings of the mesh sit on), down to the chin; below the chin the weight
  falls off over ``NECK_ENS`` ENS0 (the neck bends, the shoulders stay) and beyond the head
  ellipse over ``FADE`` more of it; the crop box border is always 0 (the background is still);
- depth: an ellipsoid over the face oval, ``DEPTH_FRONT_ES`` ES0 at its centre (the nose) down to
  ``DEPTH_EDGE_ES`` at the outline and 0 at the edge of the head ellipse (hair, ears) and on the
  neck (``NECK_DEPTH_ENS`` below the chin: the neck is on the rotation axes);
- pivot (FDP 7.1, top of the spine): ``PIVOT_BELOW_CHIN_ENS`` ENS0 below the chin;
- the silhouette: beyond the face outline the weight is also held to the head's own silhouette
  in the photo (:func:`silhouette`: GrabCut, Rother et al. 2004, seeded with the face as sure
  head, the head ellipse as probable head and the photo's border as sure background), fading to 0
  over ``SILHOUETTE_BAND`` oval radii outside it: the background beside the head stays still
  instead of rotating with it by up to 0.9 of the turn (a roll of 3 degrees moved the background
  at the top of a portrait by 10-20 px, a window frame beside the head visibly swam); where the
  segmentation finds nothing usable the ellipse alone is used, as before.

The same function gives the values at the mesh vertices (the browser turns the mesh) and on a
grid over the photo (the video renderer interpolates it per pixel): the torso and background stay
still in the video even inside the mesh's large outer triangles.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ttvs.kernel.headpose import HeadRig
from ttvs.types import Face

HEAD_SCALE = 1.6
FADE = 0.9
NECK_ENS = 0.9
NECK_DEPTH_ENS = 0.5
DEPTH_FRONT_ES = 1.25
DEPTH_EDGE_ES = 0.45
PIVOT_BELOW_CHIN_ENS = 0.4
GRID_STEPS = 64
#: The silhouette's soft edge, in face-oval radii (a few grid cells: the video samples the weight
#: on a 1/GRID_STEPS grid): the background this close to the head stretches with its turn.
SILHOUETTE_BAND = 0.3
#: Inside this many oval radii the head moves whatever the segmentation says (the face itself),
#: fading to the segmentation's word over SILHOUETTE_BAND more.
SILHOUETTE_CORE = 1.0
#: The photo is segmented at this size (longest side, px): 0.1-0.2 s of CPU once per face.
SILHOUETTE_PX = 256


def _ellipse(face: Face) -> tuple[np.ndarray, np.ndarray]:
    """Centre and half-axes (px, in the face's axes) of the face outline."""
    v = np.asarray(face.vertices, dtype=np.float64)
    oval = v[list(face.contours["face_oval"])]
    c = oval.mean(axis=0)
    local = (oval - c) @ face.axes
    half = 0.5 * (local.max(axis=0) - local.min(axis=0))
    c = c + face.axes @ (0.5 * (local.max(axis=0) + local.min(axis=0)))
    return c, half


def _ellipse_radius(face: Face, pts: np.ndarray) -> np.ndarray:
    """Elliptic radius of photo points ``pts`` (n, 2) in face-oval radii (1 on the outline)."""
    c, half = _ellipse(face)
    local = (np.asarray(pts, dtype=np.float64) - c) @ np.asarray(face.axes, dtype=np.float64)
    return np.hypot(local[:, 0] / half[0], local[:, 1] / half[1])


@lru_cache(maxsize=8)
def silhouette(face: Face) -> tuple[np.ndarray, float] | None:
    """A soft mask of the head's silhouette (1 on the head and hair, 0 on the background).

    GrabCut (OpenCV, seeded: deterministic) on the photo scaled to :data:`SILHOUETTE_PX`: sure
    head inside the face outline, probable head inside the head ellipse (``HEAD_SCALE``),
    probable background up to where the ellipse's weight ends, sure background beyond it and on
    the photo's border. The mask then falls from 1 at the segmented head's edge to 0 over
    :data:`SILHOUETTE_BAND` oval radii outside it.

    Returns
    -------
    (mask, scale) or None
        ``mask``: float32 ``(h, w)`` at the reduced size; ``scale``: reduced px per photo px.
        None when the segmentation fails or finds no head (the ellipse weights alone are used).
    """
    import cv2

    img = np.asarray(face.image)
    if img.ndim != 3 or img.shape[2] != 3 or min(img.shape[:2]) < 16:
        return None
    h, w = img.shape[:2]
    scale = min(1.0, SILHOUETTE_PX / max(h, w))
    sw, sh = max(1, round(w * scale)), max(1, round(h * scale))
    small = cv2.resize(
        np.ascontiguousarray(img, dtype=np.uint8), (sw, sh), interpolation=cv2.INTER_AREA
    )
    gy, gx = np.mgrid[0:sh, 0:sw]
    photo = (np.stack([gx.ravel(), gy.ravel()], axis=1) + 0.5) / scale - 0.5
    r = _ellipse_radius(face, photo).reshape(sh, sw)
    seed = np.full((sh, sw), cv2.GC_PR_BGD, dtype=np.uint8)
    seed[r < HEAD_SCALE] = cv2.GC_PR_FGD
    seed[r < 0.9] = cv2.GC_FGD
    seed[r > HEAD_SCALE + FADE] = cv2.GC_BGD
    seed[[0, -1], :] = cv2.GC_BGD
    seed[:, [0, -1]] = cv2.GC_BGD
    if not (seed == cv2.GC_BGD).any() or not (seed == cv2.GC_FGD).any():
        return None
    bgd, fgd = np.zeros((1, 65)), np.zeros((1, 65))
    try:
        cv2.setRNGSeed(0)
        cv2.grabCut(small, seed, None, bgd, fgd, 4, cv2.GC_INIT_WITH_MASK)
    except cv2.error:
        return None
    head = (seed == cv2.GC_FGD) | (seed == cv2.GC_PR_FGD)
    # one piece: the part connected to the face (stray islands in the background stay still)
    n, labels = cv2.connectedComponents(head.astype(np.uint8), connectivity=8)
    face_label = labels[r < 0.9]
    if n < 2 or face_label.size == 0:
        return None
    keep = np.bincount(face_label[face_label > 0], minlength=n).argmax()
    head = labels == keep
    # distance outside the head, in oval radii (the oval's mean half-axis at the reduced size)
    half = float(np.mean(_ellipse(face)[1])) * scale
    dist = cv2.distanceTransform((~head).astype(np.uint8), cv2.DIST_L2, 5)
    mask = np.clip(1.0 - dist / max(SILHOUETTE_BAND * half, 1.0), 0.0, 1.0).astype(np.float32)
    return cv2.GaussianBlur(mask, (0, 0), max(0.25 * SILHOUETTE_BAND * half, 0.5)), scale


def _silhouette_at(face: Face, pts: np.ndarray) -> np.ndarray:
    """The soft silhouette mask at photo points ``pts`` (n, 2); ones without a silhouette."""
    got = silhouette(face)
    if got is None:
        return np.ones(len(pts))
    mask, scale = got
    import cv2

    q = ((np.asarray(pts, dtype=np.float64) + 0.5) * scale - 0.5).astype(np.float32)
    val = cv2.remap(
        mask, q[:, 0].reshape(-1, 1), q[:, 1].reshape(-1, 1), cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT, borderValue=0.0,
    )  # fmt: skip
    return val.reshape(-1).astype(np.float64)


def _fields(face: Face, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Head weight (0-1) and depth (photo px) at photo points ``pts`` (n, 2)."""
    v = np.asarray(face.vertices, dtype=np.float64)
    axes = np.asarray(face.axes, dtype=np.float64)
    c, half = _ellipse(face)
    local = (np.asarray(pts, dtype=np.float64) - c) @ axes  # face axes: x right, y down
    r = np.hypot(local[:, 0] / half[0], local[:, 1] / half[1])
    fp = face.feature_points
    chin = (v[fp["2.1"]] - c) @ axes
    ens0, es0 = float(face.fapu["ENS0"]), float(face.fapu["ES0"])
    w_head = np.clip((HEAD_SCALE + FADE - r) / FADE, 0.0, 1.0)
    # beyond the face itself, only the head's silhouette (and a soft band around it) turns
    core = np.clip((SILHOUETTE_CORE + SILHOUETTE_BAND - r) / SILHOUETTE_BAND, 0.0, 1.0)
    w_head = np.minimum(w_head, np.maximum(core, _silhouette_at(face, pts)))
    w_neck = np.clip(1.0 - (local[:, 1] - chin[1]) / (NECK_ENS * ens0), 0.0, 1.0)
    weights = w_head * np.where(local[:, 1] > chin[1], w_neck, 1.0)
    inside = np.sqrt(np.clip(1.0 - r**2, 0.0, 1.0))
    edge = DEPTH_EDGE_ES * es0 * np.clip((HEAD_SCALE - r) / (HEAD_SCALE - 1.0), 0.0, 1.0)
    depth = np.where(
        r < 1.0, DEPTH_EDGE_ES * es0 + (DEPTH_FRONT_ES - DEPTH_EDGE_ES) * es0 * inside, edge
    )
    # the neck sits on the axes (no depth): pitch and yaw do not slide it over the collar
    below = np.clip((local[:, 1] - chin[1]) / (NECK_DEPTH_ENS * ens0), 0.0, 1.0)
    return weights, depth * (1.0 - below)


def head_rig(face: Face) -> HeadRig:
    """The :class:`~ttvs.kernel.headpose.HeadRig` of ``face``: weights and depths per vertex and
    on a grid over the photo (``GRID_STEPS`` cells a side), the pivot and the face's axes."""
    v = np.asarray(face.vertices, dtype=np.float64)
    axes = np.asarray(face.axes, dtype=np.float64)
    weights, depth = _fields(face, v)
    h, w = face.image.shape[:2]
    gx = np.linspace(0.0, w - 1.0, GRID_STEPS + 1)
    gy = np.linspace(0.0, h - 1.0, GRID_STEPS + 1)
    mx, my = np.meshgrid(gx, gy)
    gw, gd = _fields(face, np.stack([mx.ravel(), my.ravel()], axis=1))
    fp = face.feature_points
    ens0 = float(face.fapu["ENS0"])
    pivot = v[fp["2.1"]] + axes @ np.array([0.0, PIVOT_BELOW_CHIN_ENS * ens0])
    return HeadRig(
        weights=weights,
        depth_px=depth,
        pivot=pivot,
        axes=axes,
        grid_x=gx,
        grid_y=gy,
        grid_weights=gw.reshape(my.shape),
        grid_depth_px=gd.reshape(my.shape),
    )
