"""Per-frame interpolation weights of keyframes: what :func:`ttvs.fap.interpolate` applies.

Other stages (the side view's articulators) get the same ``(index, weight)`` pairs from the
pipeline so their curves move on exactly the FAP track's frames and transitions.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ttvs import timebase
from ttvs.fap.interpolate import INTERPOLATORS, _check_beta0


def frame_weights(
    times_s: Sequence[float],
    parts: Sequence[str],
    n_frames: int,
    fps: float,
    *,
    kind: str = "quadratic",
    beta0: float = 0.5,
    beta0_if: float = 0.2,
    beta0_fi: float = 0.8,
) -> tuple[np.ndarray, np.ndarray]:
    """For each frame, the keyframe at or before it and the weight toward the next one.

    Parameters
    ----------
    times_s : sequence of float, length K >= 1
        Keyframe times, strictly increasing.
    parts : sequence of str, length K
        Each keyframe's part (``initial``, ``final``, ``rest``): selects the quadratic's split point
        as :func:`ttvs.fap.interpolate` does.
    n_frames, fps : int, float
        Frame ``k`` is at ``k / fps`` seconds.
    kind, beta0, beta0_if, beta0_fi
        As :func:`ttvs.fap.interpolate`.

    Returns
    -------
    index : ndarray, int, shape (n_frames,)
        Keyframe ``i`` at or before the frame (0 before the first).
    weight : ndarray, float64, shape (n_frames,)
        ``value = v[i] + weight * (v[i + 1] - v[i])``; 0 where the value holds (before the first
        keyframe, after the last).
    """
    fn = INTERPOLATORS.get(kind)
    b0s = [float(_check_beta0(v)) for v in (beta0, beta0_if, beta0_fi)]
    kt = np.asarray(times_s, dtype=np.float64)
    t = timebase.frame_times(n_frames, fps)
    i = np.clip(np.searchsorted(kt, t, side="right") - 1, 0, len(kt) - 1)
    w = np.zeros(n_frames, dtype=np.float64)
    if len(kt) < 2:
        return i, w
    is_init = np.array([p == "initial" for p in parts])
    is_fin = np.array([p == "final" for p in parts])
    seg_b0 = np.full(len(kt) - 1, b0s[0])
    seg_b0[is_init[:-1] & is_fin[1:]] = b0s[1]
    seg_b0[is_fin[:-1] & is_init[1:]] = b0s[2]
    inside = (t > kt[0]) & (i < len(kt) - 1)
    j = i[inside]
    beta = (t[inside] - kt[j]) / (kt[j + 1] - kt[j])
    w[inside] = fn(np.clip(beta, 0.0, 1.0), seg_b0[j])
    return i, w
