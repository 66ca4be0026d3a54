"""The International Standard Atmosphere (troposphere) and airspeed conversions, shared by the
client that sets a fixed wing's airspeed parameters and the built-in vehicle that flies them.

One function per transform, SI units: altitudes in metres above mean sea level, pressures in
pascals, temperatures in kelvin.
"""

from __future__ import annotations

import math

SEA_LEVEL_DENSITY_KG_M3 = 1.225
SEA_LEVEL_PRESSURE_PA = 101325.0
SEA_LEVEL_TEMPERATURE_K = 288.15
LAPSE_RATE_K_M = 0.0065
GAS_CONSTANT_J_KG_K = 287.053
PRESSURE_EXPONENT = 9.80665 / (GAS_CONSTANT_J_KG_K * LAPSE_RATE_K_M)


def isa(alt_amsl_m: float) -> tuple[float, float]:
    """Pressure (Pa) and temperature (K) of the standard atmosphere at ``alt_amsl_m`` metres."""
    t = SEA_LEVEL_TEMPERATURE_K - LAPSE_RATE_K_M * alt_amsl_m
    return SEA_LEVEL_PRESSURE_PA * (t / SEA_LEVEL_TEMPERATURE_K) ** PRESSURE_EXPONENT, t


def eas2tas(pressure_pa: float, temperature_k: float, climb_m: float = 0.0) -> float:
    """True over equivalent airspeed, sqrt(ρ0/ρ) (dimensionless), ``climb_m`` metres above air
    of ``pressure_pa`` pascals and ``temperature_k`` kelvin (standard lapse rate above it)."""
    t = temperature_k - LAPSE_RATE_K_M * climb_m
    p = pressure_pa * (t / temperature_k) ** PRESSURE_EXPONENT
    return math.sqrt(SEA_LEVEL_DENSITY_KG_M3 * GAS_CONSTANT_J_KG_K * t / p)
