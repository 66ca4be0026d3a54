"""Estimation: eq. (2) and its heterogeneous form against a Monte Carlo of quasi-BLUE fusion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mavplan.estimation import (
    mse,
    mse_collected,
    mse_weighted,
    quantization_noise_var,
    quantize,
    sensor_weight,
    simulate_mse,
)


def test_quantizer_levels_and_noise_variance():
    # 2 bits over [−1, 1]: levels −1, −1/3, 1/3, 1; out-of-range values are clipped
    q = quantize([-5.0, -0.4, -0.2, 0.2, 0.9, 3.0], 1.0, 2)
    np.testing.assert_allclose(q, [-1, -1 / 3, -1 / 3, 1 / 3, 1, 1])
    assert quantization_noise_var(1.0, 2) == pytest.approx((2 / 3) ** 2 / 12)
    # δ² = W² / (3 (2^S − 1)²), the paper's Δ²/12
    assert quantization_noise_var(2.0, 4) == pytest.approx(4 / (3 * 15**2))


def test_mse_formula_edges():
    assert math.isinf(mse(0)) and math.isinf(mse_weighted([]))
    assert mse(4, 0.5, 1.0, 10) == pytest.approx((0.5 + quantization_noise_var(1, 10)) / 4)
    assert mse_weighted([sensor_weight(0.5, 1.0, 10)] * 4) == pytest.approx(mse(4, 0.5, 1, 10))


def test_mse_of_collected_noise_variances():
    assert math.isinf(mse_collected([]))
    # equal variances: eq. (2) as printed, to the bit
    assert mse_collected([0.5] * 3, 2.0, 6) == mse(3, 0.5, 2.0, 6)
    d2 = 4.0 / (3 * 63**2)  # δ² = W²/(3(2^S − 1)²), W = 2, S = 6
    assert mse_collected([0.5, 2.0], 2.0, 6) == pytest.approx(1 / (1 / (0.5 + d2) + 1 / (2 + d2)))


@pytest.mark.parametrize("k", [1, 5, 20])
def test_monte_carlo_matches_eq_2_with_the_square(k):
    # noise as coarse as the 4-bit step: quantisation noise uniform, δ² is 8 % of σ² + δ²
    w, bits = 1.0, 4
    sigma = 2 * w / (2**bits - 1)
    emp = simulate_mse([sigma**2] * k, theta=0.3, signal_range=w, bits=bits, trials=40_000)
    assert emp == pytest.approx(mse(k, sigma**2, w, bits), rel=0.03)
    # the paper prints W²/(3(2^S − 1)) without the square: the simulation rejects that form
    printed = (sigma**2 + w**2 / (3 * (2**bits - 1))) / k
    assert abs(emp - printed) / printed > 0.3


def test_monte_carlo_matches_the_heterogeneous_form_and_is_seeded():
    var = np.array([0.01, 0.04, 0.02, 0.09, 0.05])
    w, bits = 1.0, 5
    emp = simulate_mse(var, theta=-0.2, signal_range=w, bits=bits, trials=40_000, seed=3)
    expect = mse_weighted([sensor_weight(v, w, bits) for v in var])
    assert emp == pytest.approx(expect, rel=0.03)
    assert emp == simulate_mse(var, theta=-0.2, signal_range=w, bits=bits, trials=40_000, seed=3)
    assert math.isinf(simulate_mse([]))


def test_monte_carlo_shows_the_clipping_bias_the_formula_ignores():
    # θ at the edge of the range: half the readings are clipped and the estimate is biased
    emp = simulate_mse([0.04] * 40, theta=1.0, signal_range=1.0, bits=10, trials=20_000)
    bias = 0.2 / math.sqrt(2 * math.pi)  # −E[min(n, 0)] for n ~ N(0, 0.2²)
    assert emp > 3 * mse(40, 0.04, 1.0, 10)
    assert emp == pytest.approx(bias**2 + mse(40, 0.04, 1.0, 10) / 2, rel=0.1)
