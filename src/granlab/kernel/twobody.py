"""Two-body part of granlab's reference kernel: one sphere against a sphere or a flat wall.

Written from the memo (report Appendix D) and DESIGN 2, not from LAMMPS: Hertz normal force
with Tsuji damping d^(1/4) (alpha taken directly), Mindlin tangential spring on the effective
tangential overlap with the memo's sliding rule (eq. 11-12, Coulomb limit on the net normal
force, zero in tension), contact point mid-way in the overlap. Velocity Verlet in time; the
tangential overlap is carried in the contact plane (the normal does not turn in these scenes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granlab.physics.contact import HillCoefficients
from granlab.kernel.dem import tangential_forces


@dataclass(frozen=True)
class Sphere:
    radius: float
    mass: float
    position: np.ndarray
    velocity: np.ndarray
    omega: np.ndarray

    @property
    def inertia(self) -> float:
        return 0.4 * self.mass * self.radius**2  # solid sphere


@dataclass
class ImpactResult:
    """What a two-body impact produced: rebound velocities, spin, peak overlap, contact time."""

    velocity: np.ndarray          # final velocity (for a pair: the separation velocity, x > 0)
    omega: np.ndarray
    max_overlap: float
    contact_time: float


def hill_force(c: HillCoefficients, mu: float, overlap: float, overlap_rate: float,
               vt: np.ndarray, xi: np.ndarray, dt: float, rule: str = "memo",
               n: np.ndarray | None = None) -> tuple[float, np.ndarray, np.ndarray]:
    """Normal force, tangential force and the new tangential overlap (memo eqs. 9, 11, 12, or
    the tangential rule asked for: dem.tangential_forces)."""
    sd, qd = math.sqrt(overlap), overlap**0.25
    fn = c.kn * overlap * sd + c.gn * qd * overlap_rate
    ftmax = np.array([mu * fn if fn > 0.0 else 0.0])
    normal = np.zeros((1, 3)) if n is None else n[None, :]
    ft, xi = tangential_forces(rule, c.kt * sd, c.gt * qd, xi[None, :], vt[None, :], normal, ftmax, dt)
    return fn, ft[0], xi[0]


def wall_impact(c: HillCoefficients, mu: float, s: Sphere, dt: float, t_max: float,
                rule: str = "memo") -> ImpactResult:
    """A sphere against the plane z = 0 (the wall has infinite mass and radius, memo eq. 17)."""
    x, v, w = s.position.astype(float), s.velocity.astype(float), s.omega.astype(float)
    n = np.array([0.0, 0.0, -1.0])            # from the sphere centre towards the wall
    xi = np.zeros(3)
    f, tq = np.zeros(3), np.zeros(3)
    dmax, t_in, t_out, t = 0.0, None, None, 0.0

    def forces(x, v, w, xi):
        overlap = s.radius - x[2]
        if overlap <= 0.0:
            return np.zeros(3), np.zeros(3), np.zeros(3), overlap
        arm = (s.radius - 0.5 * overlap) * n
        u = -(v + np.cross(w, arm))           # wall velocity (0) minus the particle's at the contact
        udn = float(u @ n)
        us = u - udn * n
        fn, ft, xi = hill_force(c, mu, overlap, -udn, us, xi, dt, rule, n)
        fwall = fn * n + ft                    # force on the wall; the sphere gets minus it
        return -fwall, np.cross(arm, -fwall), xi, overlap

    f, tq, xi_new, overlap = forces(x, v, w, xi)
    while t < t_max:
        v = v + 0.5 * dt * f / s.mass
        w = w + 0.5 * dt * tq / s.inertia
        x = x + dt * v
        xi = xi_new if overlap > 0.0 else np.zeros(3)
        f, tq, xi_new, overlap = forces(x, v, w, xi)
        v = v + 0.5 * dt * f / s.mass
        w = w + 0.5 * dt * tq / s.inertia
        t += dt
        if overlap > 0.0:
            t_in = t if t_in is None else t_in
            dmax = max(dmax, overlap)
        elif t_in is not None and t_out is None:
            t_out = t
            break
    return ImpactResult(v, w, dmax, (t_out - t_in) if t_in is not None and t_out is not None else math.nan)


def head_on_pair(c: HillCoefficients, meff: float, approach_speed: float, dt: float) -> ImpactResult:
    """Two spheres head-on: the relative motion is one body of mass meff (memo eq. 16)."""
    d, v, t = 0.0, approach_speed, 0.0          # overlap and overlap rate

    def acc(d, v):
        return -(c.kn * d**1.5 + c.gn * d**0.25 * v) / meff if d > 0.0 else 0.0

    dmax, a = 0.0, acc(d, v)
    while True:
        v_half = v + 0.5 * dt * a
        d += dt * v_half
        a = acc(d, v_half)
        v = v_half + 0.5 * dt * a
        t += dt
        dmax = max(dmax, d)
        if d <= 0.0:
            return ImpactResult(np.array([-v, 0.0, 0.0]), np.zeros(3), dmax, t)
