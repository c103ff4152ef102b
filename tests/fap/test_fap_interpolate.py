"""Keyframes -> FapTrack: frame count and times, holds, transition-specific beta0, columns."""

from __future__ import annotations

import numpy as np
import pytest

from ttvs import timebase
from ttvs.errors import UsageError
from ttvs.fap import interpolate
from ttvs.types import VISEME_COLUMNS, Keyframe


def kf(t, part, value):
    return Keyframe(t, "X", part, 0, np.full(28, float(value)))


KFS = [kf(0.2, "initial", 0.0), kf(0.6, "final", 100.0), kf(1.0, "initial", 20.0),
       kf(1.2, "rest", 0.0), kf(1.4, "final", 60.0)]  # fmt: skip


def expected_value(t, kind):
    """Independent scalar reference of the spec's formulas."""
    times = [k.t_s for k in KFS]
    vals = [float(k.faps[0]) for k in KFS]
    if t <= times[0]:
        return vals[0]
    if t >= times[-1]:
        return vals[-1]
    i = max(j for j in range(len(times)) if times[j] <= t)
    b = (t - times[i]) / (times[i + 1] - times[i])
    pair = (KFS[i].part, KFS[i + 1].part)
    b0 = 0.2 if pair == ("initial", "final") else 0.8 if pair == ("final", "initial") else 0.5
    if kind == "linear":
        w = b
    elif kind == "hermite":
        w = 3 * b * b - 2 * b**3
    else:
        w = b * b / b0 if b <= b0 else 1 - (1 - b) ** 2 / (1 - b0)
    return vals[i] + w * (vals[i + 1] - vals[i])


@pytest.mark.parametrize("fps", [24, 25, 29.97, 30, 60])
@pytest.mark.parametrize("kind", ["quadratic", "hermite", "linear"])
def test_against_reference(fps, kind):
    duration = 1.7
    tr = interpolate(KFS, duration, fps, kind=kind)
    n = timebase.n_frames(duration, fps)
    assert tr.values.shape == (n, 68) and tr.n_frames == n and tr.fps == fps
    t = np.arange(n) / fps
    ref = np.array([expected_value(x, kind) for x in t])
    for col in VISEME_COLUMNS:
        assert tr.values[:, col] == pytest.approx(ref, abs=1e-9)


def test_holds_before_first_and_after_last():
    tr = interpolate(KFS, 2.0, 25)
    t = np.arange(tr.n_frames) / 25
    col = VISEME_COLUMNS[0]
    assert np.all(tr.values[t <= 0.2, col] == 0.0)
    assert np.all(tr.values[t >= 1.4, col] == 60.0)


def test_keyframe_values_are_hit_on_frames():
    tr = interpolate(KFS, 1.5, 5)  # frames at 0, 0.2, 0.4, ...
    col = VISEME_COLUMNS[3]
    assert tr.values[[1, 3, 5, 6, 7], col] == pytest.approx([0.0, 100.0, 20.0, 0.0, 60.0])


def test_frame_count_and_mask():
    tr = interpolate(KFS, 0.28, 25)
    assert tr.n_frames == 8  # floor(0.28 * 25) + 1, despite 0.28 * 25 = 6.999...
    assert tr.mask.sum() == 28 and tr.mask[VISEME_COLUMNS].all()
    others = np.setdiff1d(np.arange(68), VISEME_COLUMNS)
    assert not tr.values[:, others].any() and tr.name == "ttvs"
    assert interpolate(KFS, 0.0, 25).n_frames == 1


def test_beta0_parameters_change_only_their_transitions():
    a = interpolate(KFS, 1.5, 100, beta0_if=0.2)
    b = interpolate(KFS, 1.5, 100, beta0_if=0.3)
    t = np.arange(a.n_frames) / 100
    diff = np.abs(a.values[:, 2] - b.values[:, 2]) > 1e-12
    # only inside the initial -> final segment (0.2, 0.6); rest -> final is an ordinary transition
    assert diff.any() and np.all((t[diff] > 0.2) & (t[diff] < 0.6))
    c = interpolate(KFS, 1.5, 100, beta0=0.3)
    diff = np.abs(a.values[:, 2] - c.values[:, 2]) > 1e-12
    assert diff.any() and np.all((t[diff] > 1.0) & (t[diff] < 1.4))
    d = interpolate(KFS, 1.5, 100, beta0_fi=0.6)
    diff = np.abs(a.values[:, 2] - d.values[:, 2]) > 1e-12
    assert diff.any() and np.all((t[diff] > 0.6) & (t[diff] < 1.0))


def test_linear_and_hermite_ignore_beta0():
    a = interpolate(KFS, 1.5, 25, kind="hermite", beta0=0.3, beta0_if=0.1, beta0_fi=0.9)
    b = interpolate(KFS, 1.5, 25, kind="hermite")
    assert np.array_equal(a.values, b.values)


def test_empty_and_single_keyframe():
    tr = interpolate([], 1.0, 25)
    assert tr.values.shape == (26, 68) and not tr.values.any()
    tr = interpolate([kf(0.5, "final", 7.0)], 1.0, 25)
    assert np.all(tr.values[:, VISEME_COLUMNS] == 7.0)


def test_long_track():
    # 60k keyframes, 180k frames through the vectorized path; keyframes sit exactly on frames
    k = 60_000
    frames = np.arange(k) * 3 + 1
    kfs = [Keyframe(float(f) / 25, "X", ("initial", "final")[i % 2], 0, np.full(28, float(i % 7)))
           for i, f in enumerate(frames)]  # fmt: skip
    tr = interpolate(kfs, 7200.0, 25)
    assert tr.n_frames == 180_001
    col = tr.values[:, VISEME_COLUMNS[0]]
    assert col[frames] == pytest.approx(np.arange(k) % 7)
    assert col[0] == 0.0 and np.all(col[frames[-1] :] == (k - 1) % 7)


@pytest.mark.parametrize(
    "kwargs,match",
    [({"kind": "cubic"}, "cubic"), ({"beta0": 0.0}, "beta0"), ({"beta0_if": 1.0}, "beta0_if"),
     ({"beta0_fi": -1}, "beta0_fi")],
)  # fmt: skip
def test_bad_arguments(kwargs, match):
    with pytest.raises(UsageError, match=match):
        interpolate(KFS, 1.0, 25, **kwargs)
    with pytest.raises(UsageError, match="fps"):
        interpolate(KFS, 1.0, 0)
