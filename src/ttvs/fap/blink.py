"""Natural eye blinks on FAPs 19-22 (eyelids, IRISD units).

Neutral MPEG-4 eyelids are tangent to the iris, so the lid gap is one iris diameter, 1024 IRISD.
A full blink moves the upper lids (FAPs 19/20, positive = down) by 0.92 of that and the lower lids
(21/22, positive = up) by the remaining 0.08: together they close the eye. Amplitudes vary a little
per blink (0.85-1.0 of full closure).

Timing (human spontaneous blinks, conversational speech): blink duration 150-250 ms, a fast close
(about 35 % of it, a smoothstep), a short hold (10 %), a slower open (55 %, ease-out). Inter-blink
intervals are ``min_gap + Gamma(shape=2)`` with the mean ``60 / rate_per_min`` seconds (17/min ->
3.5 s) and ``min_gap`` 1.0 s (or 40 % of the mean if that is smaller), from a seeded
``numpy.random.default_rng``: the same seed gives the same blinks.
"""

from __future__ import annotations

import numpy as np

from ttvs import timebase
from ttvs.errors import UsageError
from ttvs.types import FapTrack

#: Columns of FAPs 19 (close_t_l_eyelid), 20 (close_t_r), 21 (close_b_l), 22 (close_b_r).
BLINK_COLUMNS = np.array([18, 19, 20, 21], dtype=np.intp)
FULL_CLOSURE = 1024.0  #: IRISD units: one iris diameter
UPPER_SHARE = 0.92  #: of the closure done by the upper lid; the lower lid does the rest
DURATION_S = (0.15, 0.25)
CLOSE, HOLD = 0.35, 0.10  #: phase shares of a blink; opening takes the rest
MIN_GAP_S = 1.0
AMPLITUDE = (0.85, 1.0)


def blink_times(
    duration_s: float, *, seed: int = 0, rate_per_min: float = 17.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Blink onsets, durations and amplitudes within ``[0, duration_s)``.

    Returns
    -------
    starts_s, durations_s, amplitudes : ndarray, float64, shape (m,)
        Sorted onsets (s), blink lengths (s), closure fractions (0-1).
    """
    if not (np.isfinite(rate_per_min) and rate_per_min >= 0):
        raise UsageError(f"rate_per_min={rate_per_min} must be a non-negative number")
    rng = np.random.default_rng(seed)
    if rate_per_min == 0 or duration_s <= 0:
        return np.empty(0), np.empty(0), np.empty(0)
    mean = 60.0 / rate_per_min
    gap = min(MIN_GAP_S, 0.4 * mean)
    # draw enough intervals in one go (expected count + a wide margin), then extend if short
    m = int(duration_s / mean * 1.5) + 8
    intervals = gap + rng.gamma(2.0, (mean - gap) / 2.0, size=m)
    # the first blink comes after a partial interval, as if the track started mid-conversation
    first = rng.uniform(0.3, 1.0) * intervals[0]
    starts = first + np.concatenate(([0.0], np.cumsum(intervals[1:])))
    while starts[-1] < duration_s:  # rare: only for extreme draws
        more = gap + rng.gamma(2.0, (mean - gap) / 2.0, size=m)
        starts = np.concatenate((starts, starts[-1] + np.cumsum(more)))
    starts = starts[starts < duration_s]
    durs = rng.uniform(*DURATION_S, size=starts.size)
    amps = rng.uniform(*AMPLITUDE, size=starts.size)
    return starts, durs, amps


def _closure(u: np.ndarray) -> np.ndarray:
    """Closure 0..1 at blink phase ``u`` in [0, 1] (fast smoothstep close, hold, ease-out open)."""
    c = np.clip(u / CLOSE, 0.0, 1.0)
    up = c * c * (3.0 - 2.0 * c)
    o = np.clip((u - CLOSE - HOLD) / (1.0 - CLOSE - HOLD), 0.0, 1.0)
    down = 1.0 - (1.0 - (1.0 - o) ** 2)  # ease-out: opens quickly at first, settles slowly
    return np.where(u < CLOSE + HOLD, up, down)


def add_blinks(
    track: FapTrack,
    *,
    seed: int = 0,
    rate_per_min: float = 17.0,
    events: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> FapTrack:
    """A copy of ``track`` with eye blinks added on FAPs 19-22 (and those FAPs in the mask).

    Parameters
    ----------
    track : FapTrack
    seed : int
        Seeds the blink timing; the same seed gives the same track.
    rate_per_min : float
        Mean blinks per minute (>= 0; 0 adds none but still masks the eyelid FAPs).
    events : (starts_s, durations_s, amplitudes), optional
        Blinks placed by someone else (the motion stage: at pauses, after gaze shifts) instead
        of the seeded renewal process; same lid shape.

    Returns
    -------
    FapTrack
        Same fps, frames and name; ``values[:, 18:22]`` increased by the eyelid closure in IRISD.

    Examples
    --------
    >>> import numpy as np
    >>> from ttvs.types import FapTrack
    >>> tr = FapTrack(25.0, np.zeros((251, 68)), np.zeros(68, dtype=bool))
    >>> out = add_blinks(tr, seed=1)
    >>> bool(out.mask[18:22].all()), bool(out.values[:, 18].max() > 780)
    (True, True)
    """
    values = np.array(track.values, dtype=np.float64, copy=True)
    mask = np.array(track.mask, dtype=bool, copy=True)
    mask[BLINK_COLUMNS] = True
    n = values.shape[0]
    if events is None:
        starts, durs, amps = blink_times(track.duration_s, seed=seed, rate_per_min=rate_per_min)
    else:
        starts, durs, amps = (np.asarray(e, dtype=np.float64) for e in events)
    if starts.size and n:
        # shift each blink (by < half a frame) so that a frame falls on its full closure: at 25 fps
        # a 150 ms blink spans under 4 frames and would otherwise often show only half-closed lids
        peak = starts + (CLOSE + HOLD / 2) * durs
        snapped = timebase.frame_to_seconds(
            timebase.seconds_to_frame(peak + 0.5 / track.fps, track.fps), track.fps
        )
        starts = starts + (snapped - peak)
        t = timebase.frame_times(n, track.fps)
        j = np.searchsorted(starts, t, side="right") - 1  # the latest blink started by each frame
        ok = j >= 0
        jj = j[ok]
        u = (t[ok] - starts[jj]) / durs[jj]
        active = u < 1.0
        closure = np.zeros(n)
        idx = np.flatnonzero(ok)[active]
        closure[idx] = amps[jj[active]] * _closure(u[active]) * FULL_CLOSURE
        values[:, 18] += UPPER_SHARE * closure
        values[:, 19] += UPPER_SHARE * closure
        values[:, 20] += (1.0 - UPPER_SHARE) * closure
        values[:, 21] += (1.0 - UPPER_SHARE) * closure
    return FapTrack(fps=track.fps, values=values, mask=mask, name=track.name)
