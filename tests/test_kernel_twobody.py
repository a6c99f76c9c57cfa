"""Reference kernel, two-body part: analytic Hertz values and cross-checks with LAMMPS (DESIGN 6)."""

from __future__ import annotations

import numpy as np
import pytest

from granlab.physics.contact import Material, effective_modulus, effective_shear_modulus, hill_coefficients, lammps_coeffs, sphere_mass
from granlab.kernel.twobody import Sphere, head_on_pair, wall_impact
from granlab.physics.numerics import hertz_contact_time, hertz_max_overlap
from conftest import lammps_wall_impact

GRANITE = Material(29e9, 0.15, 2650.0)
STEEL = Material(210e9, 0.3, 7850.0)
R = 0.005
M = sphere_mass(R, 2650.0)


def pair_coeffs(alpha: float):
    return hill_coefficients(effective_modulus(GRANITE, GRANITE), effective_shear_modulus(GRANITE, GRANITE),
                             R / 2, M / 2, alpha)


@pytest.mark.parametrize("speed", [0.1, 1.0, 3.0])
def test_kernel_head_on_elastic_impact_matches_hertz_overlap_and_contact_time(speed):
    res = head_on_pair(pair_coeffs(0.0), M / 2, speed, dt=1e-9)
    e_eff = effective_modulus(GRANITE, GRANITE)
    assert res.max_overlap == pytest.approx(hertz_max_overlap(M / 2, R / 2, e_eff, speed), rel=1e-4)
    assert res.contact_time == pytest.approx(hertz_contact_time(M / 2, R / 2, e_eff, speed), rel=2e-3)
    assert res.velocity[0] == pytest.approx(speed, rel=1e-6)  # elastic: separation speed = approach


def test_kernel_head_on_restitution_is_0906_for_alpha_007_at_every_speed():
    e = [head_on_pair(pair_coeffs(0.07), M / 2, v, dt=2e-9).velocity[0] / v for v in (0.1, 1.0, 3.0)]
    assert e == pytest.approx([0.906] * 3, abs=1e-3)


@pytest.mark.parametrize("vx", [0.05, 2.0])  # sticking and sliding through the impact
def test_oblique_wall_impact_kernel_agrees_with_lammps(tmp_path, vx):
    vz = -0.5
    c = hill_coefficients(effective_modulus(GRANITE, STEEL), effective_shear_modulus(GRANITE, STEEL), R, M, 0.07)
    s = Sphere(R, M, np.array([0.0, 0.0, R + 1e-7]), np.array([vx, 0.0, vz]), np.zeros(3))
    kern = wall_impact(c, 0.3, s, dt=1e-8, t_max=1e-3)
    v, w = lammps_wall_impact(tmp_path, lammps_coeffs(GRANITE, STEEL, 0.07, 0.3).pair_args(), R, vx, vz)
    assert kern.velocity[2] == pytest.approx(v[2], rel=2e-3)            # normal rebound
    assert kern.velocity[0] == pytest.approx(v[0], rel=2e-2, abs=2e-3)  # tangential rebound
    assert kern.omega[1] == pytest.approx(w[1], rel=2e-2, abs=0.5)      # spin
