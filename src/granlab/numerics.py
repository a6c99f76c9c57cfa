"""Time-step policy (DESIGN 5; formulas in shared/reference/physics-data.md section 4)."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from .contact import Material, effective_modulus, sphere_mass

GRAVITY = 9.81  # m/s2


def rayleigh_time(radius: float, m: Material) -> float:
    """T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (physics-data 4)."""
    return (math.pi * radius * math.sqrt(m.density_kg_m3 / m.shear_modulus_pa)
            / (0.1631 * m.poisson_ratio + 0.8766))


def hertz_contact_time(meff: float, reff: float, eeff: float, speed: float) -> float:
    """Head-on Hertz contact duration t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5) (physics-data 4)."""
    return 2.868 * (meff**2 / (reff * eeff**2 * speed)) ** 0.2


def hertz_max_overlap(meff: float, reff: float, eeff: float, speed: float) -> float:
    """d_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) (physics-data 4)."""
    return (15.0 * meff * speed**2 / (16.0 * eeff * math.sqrt(reff))) ** 0.4


@dataclass(frozen=True)
class TimestepChoice:
    dt_s: float
    rayleigh_s: float
    contact_time_s: float
    impact_speed_m_s: float
    source: str  # 'auto' or 'user'


def choose_timestep(r_min: float, particle: Material, wall: Material, impact_speed: float,
                    rayleigh_fraction: float, steps_per_contact: float, user_dt: float = 0.0) -> TimestepChoice:
    """dt from the smallest particle: a fraction of its Rayleigh time, and enough steps per
    Hertz contact (particle-particle and particle-wall) at the scene's largest impact speed."""
    m = sphere_mass(r_min, particle.density_kg_m3)
    speed = max(impact_speed, 0.05)
    tc_pp = hertz_contact_time(m / 2.0, r_min / 2.0, effective_modulus(particle, particle), speed)
    tc_pw = hertz_contact_time(m, r_min, effective_modulus(particle, wall), speed)
    tc = min(tc_pp, tc_pw)
    tr = rayleigh_time(r_min, particle)
    auto = min(rayleigh_fraction * tr, tc / steps_per_contact)
    if user_dt > 0.0:
        if user_dt > tc / 6.0:
            warnings.warn(f"numerics.timestep_s = {user_dt:g} s leaves fewer than 6 steps per Hertz "
                          f"contact ({tc:.3g} s at {speed:.3g} m/s); results may be inaccurate or unstable",
                          stacklevel=2)
        return TimestepChoice(user_dt, tr, tc, speed, "user")
    return TimestepChoice(auto, tr, tc, speed, "auto")


def free_fall_speed(height: float) -> float:
    return math.sqrt(2.0 * GRAVITY * max(height, 0.0))


def free_fall_time(height: float) -> float:
    return math.sqrt(2.0 * max(height, 0.0) / GRAVITY)
