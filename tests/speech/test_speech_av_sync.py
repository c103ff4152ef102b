"""A/V sanity: the mouth opens when the voice is loud (ttvs fap vs ttvs speak timing)."""

from __future__ import annotations

import numpy as np
import pytest
from speech_helpers import PARAGRAPH

from ttvs import pipeline, timebase


@pytest.mark.parametrize("engine", ["fastspeech2", "espeak"])
def test_open_jaw_follows_audio_envelope(engine):
    sp = pipeline.speak(PARAGRAPH, engine=engine)
    anim = pipeline.animate(sp, pipeline.AnimationParams(fps=25.0, blink=False))
    jaw = anim.track.values[:, 2]  # FAP 3 open_jaw
    hop = timebase.samples_per_frame(sp.sample_rate, 25.0)
    env = np.empty(len(jaw))
    for k in range(len(jaw)):
        a = sp.audio[int(round((k - 0.5) * hop)) if k else 0 : int(round((k + 0.5) * hop))]
        env[k] = np.sqrt(np.mean(a.astype(np.float64) ** 2)) if len(a) else 0.0
    r = float(np.corrcoef(jaw, env)[0, 1])
    assert r > 0.3, r  # measured: fastspeech2 0.52, espeak 0.34 (2026-12-15, deterministic)
