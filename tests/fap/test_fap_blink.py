"""Eye blinks: deterministic per seed, human rates and shapes, only FAPs 19-22."""

from __future__ import annotations

import numpy as np
import pytest

from ttvs.errors import UsageError
from ttvs.fap import add_blinks, blink_times
from ttvs.types import N_FAPS, FapTrack


def track(duration_s=60.0, fps=25.0):
    n = int(duration_s * fps) + 1
    values = np.zeros((n, N_FAPS))
    values[:, 2] = 123.0  # a mouth FAP that must stay untouched
    mask = np.zeros(N_FAPS, dtype=bool)
    mask[2] = True
    return FapTrack(fps, values, mask, "t")


def test_deterministic_per_seed():
    a, b, c = (add_blinks(track(), seed=s) for s in (3, 3, 4))
    assert np.array_equal(a.values, b.values)
    assert not np.array_equal(a.values, c.values)


def test_only_eyelids_change_and_mask_extended():
    tr = track()
    out = add_blinks(tr, seed=0)
    assert out.mask[18:22].all() and out.mask[2] and out.mask.sum() == 5
    others = np.r_[0:18, 22:N_FAPS]
    assert np.array_equal(out.values[:, others], tr.values[:, others])
    assert not tr.values[:, 18:22].any()  # input not modified
    assert out.fps == tr.fps and out.name == "t" and out.n_frames == tr.n_frames


def test_full_closure_and_symmetry():
    out = add_blinks(track(), seed=0).values
    upper_l, upper_r, lower_l, lower_r = out[:, 18], out[:, 19], out[:, 20], out[:, 21]
    assert np.array_equal(upper_l, upper_r) and np.array_equal(lower_l, lower_r)
    # a full blink: upper + lower lid travel about one iris diameter (1024 IRISD), never more
    total = upper_l + lower_l
    assert total.max() <= 1024 + 1e-9 and total.max() > 0.85 * 1024
    assert 0 < lower_l.max() < 0.2 * upper_l.max()
    assert upper_l.min() >= 0


@pytest.mark.parametrize("rate", [10.0, 17.0, 25.0])
def test_rate_and_gaps(rate):
    starts, durs, amps = blink_times(3600.0, seed=1, rate_per_min=rate)
    per_min = starts.size / 60.0
    assert per_min == pytest.approx(rate, rel=0.1)
    gaps = np.diff(starts)
    assert gaps.min() >= min(1.0, 0.4 * 60 / rate)
    assert gaps.mean() == pytest.approx(60 / rate, rel=0.1)
    assert np.all((durs >= 0.15) & (durs <= 0.25)) and np.all((amps >= 0.85) & (amps <= 1.0))


def test_default_rate_is_human():
    starts, _, _ = blink_times(600.0, seed=0)
    assert 3.0 <= np.diff(starts).mean() <= 4.0  # 17/min: one blink every ~3.5 s


def test_blink_shape_fast_close_slow_open():
    tr = add_blinks(track(30.0, fps=1000.0), seed=2)  # 1 ms frames resolve the shape
    c = tr.values[:, 18]
    starts, durs, _ = blink_times(30.0, seed=2)
    assert starts.size >= 3
    # each blink lasts 150-250 ms and closes faster than it opens
    on = c > 1e-6
    edges = np.flatnonzero(np.diff(on.astype(int)))
    spans = edges.reshape(-1, 2)
    for a, b in spans:
        seg = c[a + 1 : b + 1]
        length_ms = b - a
        assert 140 <= length_ms <= 250
        peak = int(np.argmax(seg))
        assert peak < 0.5 * length_ms


def test_visible_at_low_fps():
    # at 25 fps every blink reaches its full closure on some frame
    tr = add_blinks(track(120.0), seed=5)
    starts, _, amps = blink_times(tr.duration_s, seed=5)
    c = tr.values[:, 18]
    frames = np.flatnonzero(c > 0)
    assert c.max() == pytest.approx(0.92 * 1024 * amps.max(), rel=1e-6)
    # count separate blinks at 25 fps
    groups = np.sum(np.diff(frames) > 1) + 1
    assert groups == starts.size


def test_zero_rate_and_bad_rate():
    out = add_blinks(track(10.0), rate_per_min=0.0)
    assert not out.values[:, 18:22].any() and out.mask[18:22].all()
    with pytest.raises(UsageError):
        add_blinks(track(10.0), rate_per_min=-1)
