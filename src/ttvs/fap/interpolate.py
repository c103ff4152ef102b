"""Keyframes -> a FAP value for every video frame (spec section 5, the paper's formulas 1-4).

Between keyframes at ``t1 < t2``, with ``beta = (t - t1) / (t2 - t1)``::

    F(t) = F(t1) + w(beta) * (F(t2) - F(t1))

with one of three weight functions (:data:`INTERPOLATORS`):

- ``linear``: ``w = beta`` (formula 1)
- ``hermite``: ``w = 3 beta^2 - 2 beta^3`` (formula 2)
- ``quadratic``: two parabolas meeting at ``beta0`` (formulas 3-4 under the paper's six
  conditions), ``w = beta^2 / beta0`` for ``beta <= beta0`` and
  ``w = 1 - (1 - beta)^2 / (1 - beta0)`` above.

>>> weight("quadratic", [0.0, 0.25, 0.5, 0.75, 1.0], beta0=0.5).tolist()
[0.0, 0.125, 0.5, 0.875, 1.0]
>>> weight("hermite", [0.5]).tolist()
[0.5]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ttvs import timebase
from ttvs.errors import RangeError, UsageError
from ttvs.registry import Registry
from ttvs.types import N_FAPS, VISEME_COLUMNS, FapTrack, Keyframe

#: A weight function ``w(beta, beta0) -> ndarray`` (beta0 is ignored by linear and hermite).
WeightFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

#: Interpolation kinds by name; the CLI's ``--interp`` choices.
INTERPOLATORS: Registry[WeightFn] = Registry("interpolation")

_BLOCK = 16384  # frames per vectorized block in interpolate()


@INTERPOLATORS.register("quadratic")
def _quadratic(beta: np.ndarray, beta0: np.ndarray) -> np.ndarray:
    # f1(0)=0, f1'(0)=0, f2(1)=1, f2'(1)=0, f1=f2 and f1'=f2' at beta0 (both slopes are 2 there)
    return np.where(beta <= beta0, beta**2 / beta0, 1.0 - (1.0 - beta) ** 2 / (1.0 - beta0))


@INTERPOLATORS.register("hermite")
def _hermite(beta: np.ndarray, beta0: np.ndarray) -> np.ndarray:
    return beta * beta * (3.0 - 2.0 * beta)


@INTERPOLATORS.register("linear")
def _linear(beta: np.ndarray, beta0: np.ndarray) -> np.ndarray:
    return beta.copy()


def _check_beta0(beta0: float | np.ndarray, name: str = "beta0") -> np.ndarray:
    b0 = np.asarray(beta0, dtype=np.float64)
    if not np.all((b0 > 0.0) & (b0 < 1.0)):
        raise RangeError(name, beta0, "a number between 0 and 1, both excluded")
    return b0


def weight(
    kind: str, beta: float | Sequence[float] | np.ndarray, beta0: float | np.ndarray = 0.5
) -> np.ndarray:
    """Transition weight ``w(beta)`` of interpolation ``kind``, vectorized.

    Parameters
    ----------
    kind : {"quadratic", "hermite", "linear"}
    beta : array_like, any shape
        Normalized time in ``[0, 1]`` between two keyframes (values outside are clipped).
    beta0 : float or array_like broadcastable to ``beta``
        Split point of the quadratic, inside ``(0, 1)``; ignored by the others.

    Returns
    -------
    ndarray, float64, shape of ``beta``
        ``w(0) = 0``, ``w(1) = 1``, non-decreasing.

    Raises
    ------
    UsageError
        Unknown ``kind`` or ``beta0`` outside ``(0, 1)``.
    """
    fn = INTERPOLATORS.get(kind)
    b = np.clip(np.asarray(beta, dtype=np.float64), 0.0, 1.0)
    return fn(b, _check_beta0(beta0))


def interpolate(
    keyframes: Sequence[Keyframe],
    duration_s: float,
    fps: float,
    *,
    kind: str = "quadratic",
    beta0: float = 0.5,
    beta0_if: float = 0.2,
    beta0_fi: float = 0.8,
    name: str = "ttvs",
) -> FapTrack:
    """Sample keyframes at ``fps``: a :class:`~ttvs.types.FapTrack` of the 28 viseme FAPs.

    Parameters
    ----------
    keyframes : sequence of Keyframe
        In strictly increasing ``t_s`` (as :func:`ttvs.viseme.keyframes` makes them).
    duration_s : float
        Length covered; the track has ``timebase.n_frames(duration_s, fps)`` frames, frame ``k``
        at ``k / fps`` seconds.
    fps : float
        Frames per second, > 0.
    kind : {"quadratic", "hermite", "linear"}
        Weight function (see module docstring).
    beta0, beta0_if, beta0_fi : float
        Quadratic split point for ordinary transitions, for initial -> final and for
        final -> initial transitions (spec section 5); each inside ``(0, 1)``.
    name : str
        Track name (written into ``.fap`` headers).

    Returns
    -------
    FapTrack
        ``values`` float64 ``(n_frames, 68)`` with the 28 viseme columns filled (others 0), ``mask``
        True on those 28. Before the first and after the last keyframe the values hold.

    Examples
    --------
    >>> import numpy as np
    >>> from ttvs.types import Keyframe
    >>> kf = [Keyframe(0.0, "REST", "rest", None, np.zeros(28)),
    ...       Keyframe(1.0, "F_a", "final", 0, np.full(28, 100.0))]
    >>> tr = interpolate(kf, 1.0, 4, kind="linear")
    >>> tr.values[:, 2].tolist()
    [0.0, 25.0, 50.0, 75.0, 100.0]
    """
    if not (np.isfinite(fps) and fps > 0):
        raise UsageError(f"fps={fps} must be a positive number")
    if not (np.isfinite(duration_s) and duration_s >= 0):
        raise UsageError(f"duration_s={duration_s} must be a non-negative number")
    fn = INTERPOLATORS.get(kind)
    b0s = [_check_beta0(v, n) for v, n in ((beta0, "beta0"), (beta0_if, "beta0_if"),
                                          (beta0_fi, "beta0_fi"))]  # fmt: skip
    n = timebase.n_frames(duration_s, fps)
    values = np.zeros((n, N_FAPS), dtype=np.float64)
    mask = np.zeros(N_FAPS, dtype=bool)
    mask[VISEME_COLUMNS] = True
    if not keyframes:
        return FapTrack(fps=float(fps), values=values, mask=mask, name=name)

    kt = np.fromiter((k.t_s for k in keyframes), dtype=np.float64, count=len(keyframes))
    if np.any(np.diff(kt) <= 0):
        raise ValueError("keyframes must be in strictly increasing time")
    kv = np.stack([np.asarray(k.faps, dtype=np.float64) for k in keyframes])  # (K, 28)
    # per-segment split point: segment i runs from keyframe i to i + 1
    is_init = np.fromiter((k.part == "initial" for k in keyframes), dtype=bool, count=len(kt))
    is_fin = np.fromiter((k.part == "final" for k in keyframes), dtype=bool, count=len(kt))
    seg_b0 = np.full(max(len(kt) - 1, 0), float(b0s[0]))
    seg_b0[is_init[:-1] & is_fin[1:]] = float(b0s[1])
    seg_b0[is_fin[:-1] & is_init[1:]] = float(b0s[2])

    dv = np.diff(kv, axis=0)  # (K-1, 28) per-segment change
    t_all = timebase.frame_times(n, fps)
    # frames in blocks: temporaries stay bounded (a few MB) however long the track is
    for a in range(0, n, _BLOCK):
        t = t_all[a : a + _BLOCK]
        # index of the keyframe at or before each frame; -1 before the first
        i = np.searchsorted(kt, t, side="right") - 1
        np.clip(i, 0, len(kt) - 1, out=i)
        block = kv[i]  # holds: the first keyframe before it, the last one after it
        inside = (t > kt[0]) & (i < len(kt) - 1)
        if np.any(inside):
            j = i[inside]
            beta = (t[inside] - kt[j]) / (kt[j + 1] - kt[j])
            w = fn(np.clip(beta, 0.0, 1.0), seg_b0[j])
            block[inside] += w[:, None] * dv[j]
        values[a : a + _BLOCK, VISEME_COLUMNS] = block
    return FapTrack(fps=float(fps), values=values, mask=mask, name=name)
