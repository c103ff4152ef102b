"""Head rotation (FAPs 48-50) as a 2D displacement of the picture: shared by face, render and web.

The head turns about the top of the spine (FDP 7.1), which a frontal photo shows below the chin:

- roll (FAP 50, positive = toward the face's right, the top of the head moving to the image left)
  is an exact in-plane rotation about that pivot;
- pitch (48, positive = down) and yaw (49, positive = toward the face's left, the image right) are
  rotations about axes in the picture plane: a point ``d`` pixels in front of the axis moves by
  ``d * angle`` across the picture (first order; the angles stay under 10 degrees). The depth ``d``
  is largest at the nose, smaller toward the face outline and near zero for hair and ears, so a
  turn shows parallax instead of a sliding photo;
- each point moves by its weight ``w`` times that: 1 on the head, hair and neck, falling to 0 over
  the torso and the background, which therefore stay still (the band between stretches smoothly,
  nothing tears and no hole opens).

Angles come in MPEG-4 angle units (1e-5 rad).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

#: Radians per MPEG-4 angle unit.
RAD_PER_AU = 1e-5
#: Columns of FAPs 48 (pitch), 49 (yaw), 50 (roll) in a 68-wide FAP array.
HEAD_COLUMNS = slice(47, 50)


@dataclass(frozen=True, eq=False)
class HeadRig:
    """How the picture of one face follows head rotation.

    Attributes
    ----------
    weights : ndarray, float64, shape (V,)
        Per mesh vertex: 1 = moves with the head, 0 = still (torso, background).
    depth_px : ndarray, float64, shape (V,)
        Per mesh vertex: depth in front of the rotation axes, photo pixels.
    pivot : ndarray, float64, shape (2,)
        The top of the spine in photo pixels.
    axes : ndarray, float64, shape (2, 2)
        The face's own axes in the image (columns x, y; identity for an upright photo): pitch
        moves along the face's y, yaw along its x.
    grid_x, grid_y, grid_weights, grid_depth_px : ndarray
        The same weight and depth on a regular grid over the photo (for per-pixel use).
    """

    weights: np.ndarray
    depth_px: np.ndarray
    pivot: np.ndarray
    axes: np.ndarray
    grid_x: np.ndarray  #: (nx,) photo x of the grid columns
    grid_y: np.ndarray  #: (ny,) photo y of the grid rows
    grid_weights: np.ndarray  #: (ny, nx) head weight on the grid
    grid_depth_px: np.ndarray  #: (ny, nx) depth on the grid, photo px

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form for the browser (same numbers the video uses)."""
        return {
            "weights": np.round(self.weights, 4).tolist(),
            "depth_px": np.round(self.depth_px, 3).tolist(),
            "pivot": np.round(self.pivot, 3).tolist(),
            "axes": np.round(self.axes, 6).tolist(),
            "rad_per_unit": RAD_PER_AU,
            "layout": "p' = p + w (R(roll) (p - pivot) + pivot - p + axes @ (yaw, pitch) depth)",
        }


def displacement(
    points: np.ndarray,
    weights: np.ndarray,
    depth: np.ndarray,
    pivot: np.ndarray,
    axes: np.ndarray,
    angles_au: np.ndarray,
) -> np.ndarray:
    """Displacement of ``points`` under the head angles (the same units as ``points``).

    Parameters
    ----------
    points : ndarray, shape (..., 2)
    weights, depth : ndarray, shape (...)
        Head weight (0-1) and depth in front of the axes at each point.
    pivot : ndarray, shape (2,)
    axes : ndarray, shape (2, 2)
    angles_au : ndarray, shape (3,)
        FAPs 48, 49, 50 (pitch down, yaw left, roll right) in 1e-5 rad.

    Returns
    -------
    ndarray, shape (..., 2)

    Examples
    --------
    >>> p = np.array([[0.0, -100.0]])  # 100 px above the pivot
    >>> d = displacement(p, np.ones(1), np.zeros(1), np.zeros(2), np.eye(2),
    ...                  np.array([0.0, 0.0, 0.01 / 1e-5]))
    >>> d.round(3).tolist()  # roll right: the top moves to the image left
    [[-1.0, 0.005]]
    """
    pitch, yaw, roll = (float(a) * RAD_PER_AU for a in angles_au)
    p = np.asarray(points, dtype=np.float64)
    rel = p - pivot
    # image y is down: a turn of the top toward -x is a rotation by -roll in image coordinates
    c, s = np.cos(-roll), np.sin(-roll)
    rot_x = c * rel[..., 0] - s * rel[..., 1]
    rot_y = s * rel[..., 0] + c * rel[..., 1]
    shift = axes @ np.array([yaw, pitch])
    dx = rot_x - rel[..., 0] + shift[0] * depth
    dy = rot_y - rel[..., 1] + shift[1] * depth
    return np.stack([dx, dy], axis=-1) * np.asarray(weights)[..., None]
