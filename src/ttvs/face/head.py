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
- pivot (FDP 7.1, top of the spine): ``PIVOT_BELOW_CHIN_ENS`` ENS0 below the chin.

The same function gives the values at the mesh vertices (the browser turns the mesh) and on a
grid over the photo (the video renderer interpolates it per pixel): the torso and background stay
still in the video even inside the mesh's large outer triangles.
"""

from __future__ import annotations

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


def _ellipse(face: Face) -> tuple[np.ndarray, np.ndarray]:
    """Centre and half-axes (px, in the face's axes) of the face outline."""
    v = np.asarray(face.vertices, dtype=np.float64)
    oval = v[list(face.contours["face_oval"])]
    c = oval.mean(axis=0)
    local = (oval - c) @ face.axes
    half = 0.5 * (local.max(axis=0) - local.min(axis=0))
    c = c + face.axes @ (0.5 * (local.max(axis=0) + local.min(axis=0)))
    return c, half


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
