"""MP4 with audio at rates AAC does not have: resampled (avcodec_open2("aac") returned 22 before),
the duration and loudness kept."""

from __future__ import annotations

import av
import numpy as np
import pytest

from ttvs.export import write_video
from ttvs.export.video import AAC_RATES, aac_rate


def _decoded(path):
    with av.open(str(path)) as c:
        a = c.streams.audio[0]
        x = np.concatenate([f.to_ndarray().ravel() for f in c.decode(a)])
        return a.rate, x


@pytest.mark.parametrize(
    ("rate", "want"),
    [(1, 8000), (5, 8000), (100, 8000), (25000, 32000), (192000, 48000), (384000, 48000),
     (24000, 24000), (44100, 44100)],
)  # fmt: skip
def test_odd_rates_are_resampled_for_aac(tmp_path, rate, want):
    dur_s = 2.0
    n = int(rate * dur_s)
    t = np.arange(n) / rate
    tone_hz = min(rate / 4, 440.0)
    audio = (0.5 * np.sin(2 * np.pi * tone_hz * t + 0.3)).astype(np.float32)
    frames = (np.full((64, 64, 3), 128, np.uint8) for _ in range(50))
    out = tmp_path / "v.mp4"
    write_video(out, frames, fps=25, audio=audio, sample_rate=rate, progress=False)
    got_rate, x = _decoded(out)
    assert got_rate == want == aac_rate(rate) and want in AAC_RATES
    # AAC adds up to two 1024-sample frames of priming and padding
    assert dur_s <= x.size / got_rate <= dur_s + 2048 / got_rate + 1e-9
    if rate >= 100:  # a real tone: its RMS (0.354) survives resampling and coding
        assert np.sqrt(np.mean(x**2)) == pytest.approx(0.5 / np.sqrt(2), rel=0.05)
