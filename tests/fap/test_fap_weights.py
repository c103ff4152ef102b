"""The three weight functions (spec section 5, the paper's formulas 1-4)."""

from __future__ import annotations

import numpy as np
import pytest

from ttvs.errors import UsageError
from ttvs.fap import INTERPOLATORS, weight

BETAS = np.array([0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0])


def test_registry_names():
    assert set(INTERPOLATORS.names()) == {"quadratic", "hermite", "linear"}


def test_linear_and_hermite_at_sample_betas():
    assert weight("linear", BETAS).tolist() == BETAS.tolist()
    expected = [0.0, 0.028, 0.15625, 0.5, 0.84375, 0.972, 1.0]
    assert weight("hermite", BETAS) == pytest.approx(expected, abs=1e-12)
    # linear and hermite ignore beta0
    assert np.array_equal(weight("hermite", BETAS, 0.2), weight("hermite", BETAS, 0.8))


@pytest.mark.parametrize("beta0", [0.2, 0.5, 0.8])
def test_quadratic_closed_form(beta0):
    w = weight("quadratic", BETAS, beta0)
    expected = [b * b / beta0 if b <= beta0 else 1 - (1 - b) ** 2 / (1 - beta0) for b in BETAS]
    assert w == pytest.approx(expected, abs=1e-12)


def test_quadratic_hand_values():
    # beta0 = 0.2: w(0.1) = 0.01/0.2 = 0.05; w(0.5) = 1 - 0.25/0.8 = 0.6875
    assert weight("quadratic", [0.1, 0.2, 0.5], 0.2) == pytest.approx([0.05, 0.2, 0.6875])
    # beta0 = 0.8: w(0.5) = 0.25/0.8 = 0.3125; w(0.9) = 1 - 0.01/0.2 = 0.95
    assert weight("quadratic", [0.5, 0.9], 0.8) == pytest.approx([0.3125, 0.95])


@pytest.mark.parametrize("beta0", [0.1, 0.2, 0.5, 0.8, 0.95])
def test_quadratic_six_conditions(beta0):
    h = 1e-7
    f = lambda b: float(weight("quadratic", b, beta0))  # noqa: E731
    assert f(0.0) == 0.0 and f(1.0) == 1.0  # f1(0) = 0, f2(1) = 1
    assert (f(h) - f(0.0)) / h == pytest.approx(0.0, abs=1e-5)  # f1'(0) = 0
    assert (f(1.0) - f(1.0 - h)) / h == pytest.approx(0.0, abs=1e-5)  # f2'(1) = 0
    # value and slope continuous at beta0 (both pieces have slope 2 there)
    left, right = f(beta0 - h), f(beta0 + h)
    assert left == pytest.approx(beta0, abs=1e-6) and right == pytest.approx(beta0, abs=1e-6)
    assert (f(beta0) - left) / h == pytest.approx(2.0, abs=1e-5)
    assert (right - f(beta0)) / h == pytest.approx(2.0, abs=1e-5)


@pytest.mark.parametrize("kind", ["quadratic", "hermite", "linear"])
def test_monotone_and_bounded(kind):
    b = np.linspace(0, 1, 1001)
    for beta0 in (0.2, 0.5, 0.8):
        w = weight(kind, b, beta0)
        assert w[0] == 0.0 and w[-1] == 1.0
        assert np.all(np.diff(w) >= -1e-15) and w.min() >= 0 and w.max() <= 1


def test_quadratic_speed_relative_to_hermite():
    # beta0 < 0.5 gets to the target faster than Hermite, > 0.5 slower (paper 4.1)
    b = np.array([0.3, 0.5, 0.7])
    h = weight("hermite", b)
    assert np.all(weight("quadratic", b, 0.2) > h)
    assert np.all(weight("quadratic", b, 0.8) < h)
    assert np.max(np.abs(weight("quadratic", np.linspace(0, 1, 101), 0.5)
                         - weight("hermite", np.linspace(0, 1, 101)))) < 0.05  # fmt: skip


def test_vectorized_beta0_and_shapes():
    b = np.full((3, 2), 0.5)
    b0 = np.array([0.2, 0.8])
    w = weight("quadratic", b, b0)
    assert w.shape == (3, 2) and w[0] == pytest.approx([0.6875, 0.3125])


def test_bad_arguments():
    with pytest.raises(UsageError, match="cubic"):
        weight("cubic", [0.5])
    for bad in (0.0, 1.0, -0.1, 1.5):
        with pytest.raises(UsageError, match="beta0"):
            weight("quadratic", [0.5], bad)
