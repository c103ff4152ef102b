"""The motion stage's Gaussian filter is SciPy's, bit for bit (without importing scipy.ndimage,
which costs 0.3-0.4 s of every cold ``ttvs say``)."""

from __future__ import annotations

import numpy as np
import pytest

from ttvs.motion.layers import gaussian_filter1d

ndimage = pytest.importorskip("scipy.ndimage")


def test_the_same_bits_as_scipy():
    rng = np.random.default_rng(0)
    for _ in range(600):
        n = int(rng.integers(1, 400))
        # the motion layers' sigmas (0.4 s and the sway's at 12.5-60 fps) and random ones; also
        # shorter signals than the filter (several reflections) and a radius of 0
        sigma = float(rng.choice([rng.uniform(1e-6, 30.0), 10.0, 24.0, 1e-6]))
        x = rng.standard_normal(n)
        assert np.array_equal(gaussian_filter1d(x, sigma), ndimage.gaussian_filter1d(x, sigma))


def test_only_reflect():
    with pytest.raises(ValueError, match="reflect"):
        gaussian_filter1d(np.zeros(4), 1.0, mode="nearest")
