"""Time-step policy (DESIGN 5): the Rayleigh time and the Hertz impact (Johnson, Contact
Mechanics, 1985, ch. 11; the Rayleigh step as in EDEM and LIGGGHTS's fix check/timestep/gran)."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from granlab.physics.contact import Material, effective_modulus, sphere_mass

GRAVITY = 9.81  # m/s2


def rayleigh_time(radius: float, m: Material) -> float:
    """T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (the Rayleigh wave speed, as EDEM and LIGGGHTS take it)."""
    return (math.pi * radius * math.sqrt(m.density_kg_m3 / m.shear_modulus_pa)
            / (0.1631 * m.poisson_ratio + 0.8766))


def hertz_contact_time(meff: float, reff: float, eeff: float, speed: float) -> float:
    """Head-on Hertz contact duration t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5) (Johnson 1985, ch. 11;
    2.868 by integrating the Hertz law)."""
    return 2.868 * (meff**2 / (reff * eeff**2 * speed)) ** 0.2


def hertz_max_overlap(meff: float, reff: float, eeff: float, speed: float) -> float:
    """d_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) (Johnson 1985, ch. 11)."""
    return (15.0 * meff * speed**2 / (16.0 * eeff * math.sqrt(reff))) ** 0.4


@dataclass(frozen=True)
class TimestepChoice:
    dt_s: float
    rayleigh_s: float
    contact_time_s: float
    impact_speed_m_s: float
    source: str  # 'auto' or 'user'


def choose_timestep(r_min: float, particle: Material, wall: Material, impact_speed: float,
                    rayleigh_fraction: float, steps_per_contact: float, user_dt: float = 0.0,
                    max_dt: float = 0.0) -> TimestepChoice:
    """dt from the smallest particle: a fraction of its Rayleigh time, and enough steps per
    Hertz contact (particle-particle and particle-wall) at the scene's largest impact speed; at
    most max_dt when it is set (the PFC macros' 'set dt max 1e-6', report Appendix C)."""
    m = sphere_mass(r_min, particle.density_kg_m3)
    speed = max(impact_speed, 0.05)
    tc_pp = hertz_contact_time(m / 2.0, r_min / 2.0, effective_modulus(particle, particle), speed)
    tc_pw = hertz_contact_time(m, r_min, effective_modulus(particle, wall), speed)
    tc = min(tc_pp, tc_pw)
    tr = rayleigh_time(r_min, particle)
    auto = min(rayleigh_fraction * tr, tc / steps_per_contact, max_dt or math.inf)
    if user_dt > 0.0:
        if user_dt > tc / 6.0:
            warnings.warn(f"numerics.timestep_s = {user_dt:g} s leaves fewer than 6 steps per Hertz "
                          f"contact ({tc:.3g} s at {speed:.3g} m/s); results may be inaccurate or unstable",
                          stacklevel=2)
        return TimestepChoice(user_dt, tr, tc, speed, "user")
    return TimestepChoice(auto, tr, tc, speed, "auto")


@dataclass(frozen=True)
class FreeFall:
    """A body let go with downward speed ``v0`` (m/s; negative: upward) under gravity alone:
    v^2 = v0^2 + 2 g h after falling h, reached (v - v0) / g later (constant acceleration)."""

    v0: float = 0.0

    def speed_after(self, drop: float) -> float:
        return math.sqrt(self.v0 * self.v0 + 2.0 * GRAVITY * max(drop, 0.0))

    def time_to(self, drop: float) -> float:
        return (self.speed_after(drop) - self.v0) / GRAVITY


def hertz_oscillation_period(meff: float, kn: float, overlap: float) -> float:
    """Period of small oscillations about a Hertz overlap d: stiffness dF/dd = 1.5 kn d^(1/2)."""
    return 2.0 * math.pi * math.sqrt(meff / (1.5 * kn * math.sqrt(overlap)))


def blow_timestep(r_min: float, particle: Material, body: Material, tip_radius: float, overlap_fraction: float,
                  blow_speed: float, rise_time: float, steps_per_contact: float, chain_dt: float,
                  user_dt: float = 0.0) -> TimestepChoice:
    """dt of a DCP blow (DESIGN 5): the stiffest contact the blow can reach stays resolved.

    The stiffest contacts are the smallest particle on the 1 mm tip sphere (R_eff = r rt/(r+rt))
    and two smallest particles, at the largest overlap the guard allows (overlap_fraction of the
    radius); half an oscillation period there, the Hertz contact of a particle hit by the cone at
    the blow speed, and the load's rise, each get at least ``steps_per_contact`` steps (rise: 50).
    """
    m = sphere_mass(r_min, particle.density_kg_m3)
    d = overlap_fraction * r_min
    e_pb, e_pp = effective_modulus(particle, body), effective_modulus(particle, particle)
    r_tip = r_min * tip_radius / (r_min + tip_radius)
    half_periods = [0.5 * hertz_oscillation_period(m, 4.0 / 3.0 * math.sqrt(r_tip) * e_pb, d),
                    0.5 * hertz_oscillation_period(m / 2.0, 4.0 / 3.0 * math.sqrt(r_min / 2.0) * e_pp, d)]
    tc = hertz_contact_time(m, r_min, e_pb, max(blow_speed, 0.05))
    auto = min(chain_dt, min(half_periods) / steps_per_contact, tc / steps_per_contact, rise_time / 50.0)
    if user_dt > 0.0:
        if user_dt > 2.0 * auto:
            warnings.warn(f"blows.timestep_s = {user_dt:g} s is more than twice the blow's safe step "
                          f"{auto:.3g} s; the overlap guard will stop the run if it becomes unstable",
                          stacklevel=2)
        return TimestepChoice(user_dt, rayleigh_time(r_min, particle), min(half_periods), blow_speed, "user")
    return TimestepChoice(auto, rayleigh_time(r_min, particle), min(half_periods), blow_speed, "auto")
