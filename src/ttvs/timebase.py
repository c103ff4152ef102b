"""The one place that converts seconds <-> frames <-> samples.

Frame ``k`` of a track at ``fps`` frames per second is at ``k / fps`` seconds. A track that covers
``duration_s`` has ``floor(duration_s * fps) + 1`` frames (frames 0 .. N-1, the last one at or just
before the end).

>>> n_frames(1.0, 25)
26
>>> frame_times(3, 25).tolist()
[0.0, 0.04, 0.08]
>>> seconds_to_samples(0.0125, 24000)
300
"""

from __future__ import annotations

import math

import numpy as np

# Durations like 0.28 * 25 land a hair under an integer in binary floating point; without this
# tolerance floor() would drop a frame that is really there.
_EPS = 1e-9


def n_frames(duration_s: float, fps: float) -> int:
    """Frames of a track covering ``duration_s`` seconds: ``floor(duration_s * fps) + 1``."""
    return int(math.floor(duration_s * fps + _EPS)) + 1


def frame_times(n: int, fps: float) -> np.ndarray:
    """Times in seconds of frames ``0 .. n-1``, shape ``(n,)``, float64."""
    return np.arange(n, dtype=np.float64) / float(fps)


def frame_to_seconds(frame: int | np.ndarray, fps: float) -> float | np.ndarray:
    """Time in seconds of frame index ``frame``."""
    return frame / float(fps)


def seconds_to_frame(t_s: float | np.ndarray, fps: float) -> int | np.ndarray:
    """Index of the last frame at or before ``t_s`` seconds."""
    if np.ndim(t_s) == 0:
        return int(math.floor(float(t_s) * fps + _EPS))
    return np.floor(np.asarray(t_s, dtype=np.float64) * fps + _EPS).astype(np.int64)


def seconds_to_samples(t_s: float, sample_rate: int) -> int:
    """Nearest sample index of time ``t_s`` at ``sample_rate`` Hz."""
    return int(round(t_s * sample_rate))


def samples_to_seconds(n: int | np.ndarray, sample_rate: int) -> float | np.ndarray:
    """Time in seconds of ``n`` samples at ``sample_rate`` Hz."""
    return n / float(sample_rate)


def samples_per_frame(sample_rate: int, fps: float) -> float:
    """Audio samples per video frame (not necessarily an integer)."""
    return sample_rate / float(fps)
