"""Formula 5 on hand-made keyframes, with the bilabial and pause rules of spec section 6."""

from __future__ import annotations

import numpy as np
import pytest

from ttvs.errors import UsageError
from ttvs.fap import BILABIAL_FIXED_FAPS, coarticulate
from ttvs.types import VISEME_FAPS, Keyframe


def kf(t, vid, part, value):
    faps = np.asarray(value, dtype=np.float64)
    if faps.ndim == 0:
        faps = np.full(28, float(value))
    return Keyframe(t, vid, part, None if part == "rest" else 0, faps)


def test_formula_5_uses_original_previous_values():
    k = [kf(0.1, "F_a", "final", 100.0), kf(0.2, "I_dtn", "initial", 0.0),
         kf(0.3, "F_i", "final", 50.0)]  # fmt: skip
    out = coarticulate(k, 0.3)
    assert np.all(out[0].faps == 100.0)  # the first keyframe is not pulled
    assert np.all(out[1].faps == 30.0)  # 0 + 0.3 * (100 - 0)
    # 50 + 0.3 * (0 - 50) = 35, from the ORIGINAL 0, not the pulled 30 (no recursion)
    assert np.all(out[2].faps == 35.0)
    assert [(x.t_s, x.viseme, x.part) for x in out] == [(x.t_s, x.viseme, x.part) for x in k]
    assert np.all(k[1].faps == 0.0)  # inputs untouched


def test_alpha_zero_is_identity():
    k = [kf(0.1, "F_a", "final", 100.0), kf(0.2, "F_i", "final", 0.0)]
    out = coarticulate(k, 0.0)
    assert all(a is b for a, b in zip(out, k, strict=True))


def test_bilabial_keeps_lip_opening_faps():
    prev = np.arange(28, dtype=np.float64) * 10 + 100
    k = [kf(0.1, "F_a", "final", prev), kf(0.2, "I_bpm", "initial", 0.0)]
    out = coarticulate(k, 0.4)[1].faps
    for j, f in enumerate(VISEME_FAPS):
        if f in BILABIAL_FIXED_FAPS:
            assert out[j] == 0.0, f
        else:
            assert out[j] == pytest.approx(0.4 * prev[j]), f
    assert set(BILABIAL_FIXED_FAPS) == {4, 5, 8, 9, 10, 11, 51, 52, 55, 56, 57, 58}


def test_rest_and_after_pause_not_pulled():
    k = [
        kf(0.1, "F_a", "final", 100.0),
        kf(0.3, "REST", "rest", 0.0),  # REST itself: not pulled toward F_a
        kf(0.5, "I_gkh", "initial", 40.0),  # right after a pause: not pulled toward REST
        kf(0.6, "F_e", "final", 20.0),  # ordinary: pulled toward I_gkh's 40
    ]
    out = coarticulate(k, 0.25)
    assert np.all(out[1].faps == 0.0)
    assert np.all(out[2].faps == 40.0)
    assert np.all(out[3].faps == 25.0)


def test_vectors_are_read_only_and_long_sequences_work():
    rng = np.random.default_rng(0)
    ids = ["F_a", "I_bpm", "REST", "F_i"]
    k = [kf(i * 0.1, ids[i % 4], "rest" if ids[i % 4] == "REST" else "final", rng.normal(size=28))
         for i in range(5000)]  # fmt: skip
    out = coarticulate(k, 0.2)
    assert len(out) == 5000
    with pytest.raises(ValueError):
        out[1].faps[0] = 1.0


@pytest.mark.parametrize("alpha", [-0.1, 0.5, 0.9])
def test_alpha_out_of_range(alpha):
    with pytest.raises(UsageError, match="alpha"):
        coarticulate([kf(0.1, "F_a", "final", 1.0)], alpha)
