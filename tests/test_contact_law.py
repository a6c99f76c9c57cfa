"""Report Appendix A / memo Appendix D contact law, and its mapping onto LAMMPS (DESIGN 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granlab.physics.contact import Material, alpha_for_restitution, effective, effective_modulus, effective_shear_modulus, hill_coefficients, lammps_coeffs, restitution_for_alpha, sphere_mass
from conftest import lammps_wall_impact, run_lammps

GRANITE = Material(29e9, 0.15, 2650.0)
STEEL = Material(210e9, 0.3, 7850.0)


def coeffs_for_diameters(d1_mm: float, d2_mm: float):
    r1, r2 = d1_mm / 2000.0, d2_mm / 2000.0
    return hill_coefficients(effective_modulus(GRANITE, GRANITE), effective_shear_modulus(GRANITE, GRANITE),
                             effective(r1, r2), effective(sphere_mass(r1, 2650), sphere_mass(r2, 2650)), 0.07)


def test_memo_worked_numbers_for_two_10mm_granite_spheres():
    c = coeffs_for_diameters(10, 10)
    assert c.kn == pytest.approx(9.89e8, rel=2e-3)
    assert c.kt == pytest.approx(1.36e9, rel=3e-3)
    assert c.gn == pytest.approx(57.98, rel=2e-3)
    assert c.gt == pytest.approx(68.00, rel=2e-3)


@pytest.mark.parametrize("d1,d2,kn,kt,gn,gt", [(7, 7, 8.27e8, 1.14e9, 31.1, 36.5),
                                               (7, 22, 1.02e9, 1.40e9, 48.0, 56.3),
                                               (22, 22, 1.47e9, 2.02e9, 230.0, 271.0)])
def test_report_table3_stiffness_and_damping(d1, d2, kn, kt, gn, gt):
    c = coeffs_for_diameters(d1, d2)
    assert (c.kn, c.kt, c.gn, c.gt) == pytest.approx((kn, kt, gn, gt), rel=5e-3)


def test_coeff_restitution_input_inverts_to_alpha():
    e = restitution_for_alpha(0.07)
    assert e == pytest.approx(0.906290275461335, abs=1e-12)
    assert alpha_for_restitution(e) == pytest.approx(0.07, abs=1e-12)


def rebound_ratio_of_report_law(alpha: float) -> float:
    """Integrate m d'' = -k d^1.5 - alpha sqrt(m k) d^0.25 d' (independent of LAMMPS; units cancel)."""
    m = k = 1.0
    d, v, dt = 0.0, 1.0, 1e-4

    def acc(d, v):
        d = max(d, 0.0)
        return (-k * d**1.5 - alpha * math.sqrt(m * k) * d**0.25 * v) / m

    while True:
        k1 = (v, acc(d, v))
        k2 = (v + 0.5 * dt * k1[1], acc(d + 0.5 * dt * k1[0], v + 0.5 * dt * k1[1]))
        k3 = (v + 0.5 * dt * k2[1], acc(d + 0.5 * dt * k2[0], v + 0.5 * dt * k2[1]))
        k4 = (v + dt * k3[1], acc(d + dt * k3[0], v + dt * k3[1]))
        d += dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v += dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        if d <= 0.0:
            return -v


def two_sphere_deck(pair_args: str, speed: float, gap: float = 1e-6) -> str:
    r = 0.005
    x = r + gap / 2
    return f"""
units si
atom_style sphere
boundary f f f
comm_modify vel yes
region box block -0.05 0.05 -0.05 0.05 -0.05 0.05
create_box 1 box
create_atoms 1 single {-x} 0 0
create_atoms 1 single {x} 0 0
set type 1 diameter {2 * r}
set type 1 density 2650
velocity all set NULL 0 0
set atom 1 vx {speed / 2}
set atom 2 vx {-speed / 2}
pair_style granular
pair_coeff 1 1 {pair_args}
fix 1 all nve/sphere
timestep 2e-8
"""


@pytest.mark.parametrize("speed", [0.2, 1.0])
def test_measured_two_sphere_restitution_matches_alpha_007(tmp_path, speed):
    expected = rebound_ratio_of_report_law(0.07)
    assert expected == pytest.approx(0.906, abs=1e-3)  # DESIGN 2: alpha 0.07 -> e = 0.906
    pp = lammps_coeffs(GRANITE, GRANITE, 0.07, 0.4)
    lmp = run_lammps(two_sphere_deck(pp.pair_args(), speed) + "run 5000\n", tmp_path)
    v = np.array([lmp.numpy.extract_atom("v")[i][0] for i in range(2)])
    lmp.close()
    assert (v[1] - v[0]) / speed == pytest.approx(expected, rel=2e-3)


def test_lammps_pair_force_matches_memo_at_known_overlap(tmp_path):
    pp = lammps_coeffs(GRANITE, GRANITE, 0.07, 0.4)
    overlap = 2e-5
    lmp = run_lammps(two_sphere_deck(pp.pair_args(), 0.0, gap=-overlap) + "run 0\n", tmp_path)
    fx = float(lmp.numpy.extract_atom("f")[1][0])
    lmp.close()
    c = coeffs_for_diameters(10, 10)
    assert fx == pytest.approx(c.kn * overlap**1.5, rel=1e-6)


def test_lammps_wall_restitution_matches_alpha_007(tmp_path):
    pw = lammps_coeffs(GRANITE, STEEL, 0.07, 0.3)
    v, _ = lammps_wall_impact(tmp_path, pw.pair_args(), 0.005, 0.0, -0.5)
    assert v[2] / 0.5 == pytest.approx(rebound_ratio_of_report_law(0.07), rel=2e-3)
