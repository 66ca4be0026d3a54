"""Estimation error of the fused reading (eq. 2 of the paper) and its heterogeneous form.

The quantiser is uniform with 2^S levels over [−W, W]: step Δ = 2W / (2^S − 1) and quantisation
noise variance δ² = Δ²/12 = W² / (3 (2^S − 1)²). The paper's eq. (2) prints the denominator without
the square; the square follows from its own Δ and δ² = Δ²/12, and the Monte Carlo test confirms it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def quantization_noise_var(signal_range: float, bits: int) -> float:
    """δ² of an S-bit uniform quantiser over [−W, W]."""
    step = 2.0 * signal_range / (2**bits - 1)
    return step * step / 12.0


def sensor_weight(noise_var: float, signal_range: float, bits: int) -> float:
    """w_i = 1 / (σ_i² + δ_i²): the sensor's share of the fused estimate's precision."""
    return 1.0 / (noise_var + quantization_noise_var(signal_range, bits))


def mse(k: int, noise_var: float = 1.0, signal_range: float = 1.0, bits: int = 10) -> float:
    """Eq. (2): (σ² + δ²) / K for K collected homogeneous sensors; inf when K = 0."""
    if k <= 0:
        return math.inf
    return (noise_var + quantization_noise_var(signal_range, bits)) / k


def mse_weighted(weights: ArrayLike) -> float:
    """(Σ w_i)⁻¹ given the collected sensors' precisions w_i = 1/(σ_i² + δ²); inf when none."""
    total = float(np.sum(np.asarray(weights, float)))
    return math.inf if total <= 0 else 1.0 / total


def mse_collected(noise_vars: ArrayLike, signal_range: float = 1.0, bits: int = 10) -> float:
    """Eq. (2) for the collected sensors with observation noise variances σ_i² (``noise_vars``):
    (Σ 1/(σ_i² + δ²))⁻¹, which is (σ² + δ²)/K, computed as such, when all σ_i² are equal; inf
    when none was collected."""
    var = np.asarray(noise_vars, float).reshape(-1)
    if len(var) == 0:
        return math.inf
    if np.all(var == var[0]):
        return mse(len(var), float(var[0]), signal_range, bits)
    return mse_weighted([sensor_weight(float(v), signal_range, bits) for v in var])


def quantize(y: ArrayLike, signal_range: float, bits: int) -> np.ndarray:
    """The S-bit uniform quantiser over [−W, W]: each value clipped to the range, then rounded
    to the nearest of the 2^S levels −W + iΔ, Δ = 2W / (2^S − 1)."""
    step = 2.0 * signal_range / (2**bits - 1)
    y = np.clip(np.asarray(y, float), -signal_range, signal_range)
    return -signal_range + np.round((y + signal_range) / step) * step


def simulate_mse(
    noise_vars: ArrayLike,
    theta: float = 0.0,
    signal_range: float = 1.0,
    bits: int = 10,
    trials: int = 10_000,
    seed: int = 0,
) -> float:
    """Empirical MSE of quasi-BLUE fusion over ``trials`` seeded Monte Carlo draws.

    Sensor i observes y_i = θ + n_i with n_i ~ N(0, σ_i²) (``noise_vars``), clips it to [−W, W]
    and quantises it with S bits; the fusion centre weights the readings by the BLUE weights
    w_i = 1/(σ_i² + δ²). Matches ``mse_weighted`` (and eq. (2)) where clipping is negligible and
    the noise is not much finer than the quantiser's step. inf for no sensors."""
    var = np.asarray(noise_vars, float).reshape(-1)
    if len(var) == 0:
        return math.inf
    rng = np.random.default_rng(seed)
    y = theta + rng.standard_normal((trials, len(var))) * np.sqrt(var)
    w = 1.0 / (var + quantization_noise_var(signal_range, bits))
    estimate = quantize(y, signal_range, bits) @ w / w.sum()
    return float(np.mean((estimate - theta) ** 2))
