"""Reference kernel, many-body part (granlab.kernel.dem): the same law as its two-body part and
the analytic values, walls, discs, moisture, both integrators (DESIGN 6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granlab.physics.contact import Material, effective_modulus, effective_shear_modulus, hill_coefficients, sphere_mass
from granlab.kernel.dem import Bed, Disc, Kernel, Law, Moisture
from granlab.kernel.twobody import Sphere, head_on_pair, wall_impact

GRANITE, STEEL = Material(29e9, 0.15, 2650.0), Material(210e9, 0.3, 7850.0)
R = 0.005
M = sphere_mass(R, 2650.0)
PP = Law(effective_modulus(GRANITE, GRANITE), effective_shear_modulus(GRANITE, GRANITE), 0.07, 0.4)
PW = Law(effective_modulus(GRANITE, STEEL), effective_shear_modulus(GRANITE, STEEL), 0.07, 0.3)


def bed(x, v, r=R) -> Bed:
    x, v = np.array(x, dtype=float), np.array(v, dtype=float)
    n = len(x)
    return Bed(x, v, np.zeros((n, 3)), np.full(n, r), np.full(n, sphere_mass(r, 2650.0)))


@pytest.mark.parametrize("vx", [0.05, 2.0])  # sticking and sliding
def test_sphere_on_the_base_equals_the_two_body_kernel(vx):
    b = bed([[0, 0, R + 1e-7]], [[vx, 0, -0.5]])
    Kernel(b, PP, PW, dt=1e-7, gravity=0.0).run(6e-5)
    c = hill_coefficients(PW.e_eff, PW.g_eff, R, M, 0.07)
    ref = wall_impact(c, 0.3, Sphere(R, M, np.array([0, 0, R + 1e-7]), np.array([vx, 0, -0.5]), np.zeros(3)),
                      1e-7, 6e-5)
    assert b.v[0][2] > 0.0  # rebounded
    np.testing.assert_allclose(b.v[0], ref.velocity, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.w[0], ref.omega, rtol=1e-9, atol=1e-9)


def head_on(integrator: str, dt: float, moisture: Moisture = Moisture(), gap: float = 1e-9, speed: float = 0.5,
            seconds: float = 8e-5) -> tuple[Bed, float]:
    """The pair after the run and the smallest centre distance it reached."""
    b = bed([[0, 0, 0], [2 * R + gap, 0, 0]], [[speed, 0, 0], [-speed, 0, 0]])
    k = Kernel(b, PP, PW, dt=dt, base=False, gravity=0.0, integrator=integrator, moisture=moisture)
    closest = [np.inf]
    k.run(seconds, every=1, sample=lambda k: closest.append(k.bed.x[1, 0] - k.bed.x[0, 0]))
    return b, min(closest)


def test_head_on_pair_rebounds_with_the_restitution_of_the_damping_law():
    b, _ = head_on("verlet", 1e-7)
    e = (b.v[1, 0] - b.v[0, 0]) / 1.0
    ref = head_on_pair(hill_coefficients(PP.e_eff, PP.g_eff, R / 2, M / 2, 0.07), M / 2, 1.0, 1e-7)
    # same law; the pair's two bodies against the one-body relative motion: to 1e-5 at this dt
    assert e == pytest.approx(ref.velocity[0], rel=1e-5) and e == pytest.approx(0.906, abs=1e-3)


def test_runge_kutta_and_velocity_verlet_agree_at_small_steps():
    (verlet, _), (rk4, _) = head_on("verlet", 2e-8), head_on("rk4", 1e-7)
    np.testing.assert_allclose(rk4.v, verlet.v, rtol=1e-3, atol=1e-5)


def test_moist_pair_inside_rupture_comes_together_and_beyond_it_stays():
    m = Moisture("exponential", fmax=0.8, rm=6e-3, scr=1e-3)
    _, closest = head_on("verlet", 2e-6, m, gap=1.5e-3, speed=0.0, seconds=0.004)
    beyond, _ = head_on("verlet", 2e-6, m, gap=2.05e-3, speed=0.0, seconds=0.001)
    assert closest < 2 * R  # they touched
    assert beyond.x[1, 0] - beyond.x[0, 0] == 2 * R + 2.05e-3 and np.all(beyond.v == 0.0)


def test_a_disc_on_a_sphere_carries_its_weight_and_load():
    # a 5 g disc pressed with 0.2 N on a sphere on the base: static balance once damped out
    # (the damping of a wall contact uses the particle's mass: alpha 0.5 here to damp it fast)
    b = bed([[0, 0, R]], np.zeros((1, 3)))
    law = Law(PW.e_eff, PW.g_eff, 0.5, 0.3)
    disc = Disc(radius=0.02, mass=0.005, z=2 * R, load=lambda t: 0.2)
    Kernel(b, PP, law, dt=2e-6, discs=[disc]).run(0.008)
    assert disc.force == pytest.approx(0.005 * 9.81 + 0.2, rel=1e-3)
    assert abs(disc.vz) < 1e-4
    # Hertz on both faces (flat walls: R_eff = R): the overlaps carry the disc, and the base the sphere too
    kn = 4 / 3 * math.sqrt(R) * PW.e_eff
    top, bottom = b.x[0, 2] + R - disc.z, R - b.x[0, 2]
    assert kn * top**1.5 == pytest.approx(disc.force, rel=1e-3)
    assert kn * bottom**1.5 == pytest.approx(disc.force + M * 9.81, rel=1e-3)
