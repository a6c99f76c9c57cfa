"""Moisture Models I, II and III as calculators (report Chapters 5-7)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granlab.physics import moisture

# report Table 4: (w_v %, silt %) -> empirical suction (kPa), tau_DEM,eq (kPa)
TABLE_4 = [((10, 10), 50.0, 250.0), ((15, 30), 50.0, 250.0), ((15, 20), 22.8, 114.0), ((15, 10), 10.6, 53.0),
           ((20, 30), 16.1, 80.5), ((20, 20), 8.3, 41.5), ((20, 10), 5.5, 27.5)]


def test_model_two_reproduces_report_table_4_within_3_percent_for_6_of_7_rows():
    errors = [moisture.suction_kpa(w / 100, 100 - silt, silt) / ref - 1.0 for (w, silt), ref, _ in TABLE_4]
    assert sum(abs(e) < 0.03 for e in errors) >= 6
    assert errors[0] == pytest.approx(-0.03, abs=0.005)  # (10, 10): 48.5 against the report's 50.0


def test_dem_suction_is_five_times_the_prototype_suction():
    # report eq. 18 (the (15, 10) row prints 530 for 53: a misplaced digit)
    for (w, silt), _, tau in TABLE_4:
        assert moisture.model_two(w / 100, silt) == pytest.approx(tau, rel=0.035)


def test_gupta_larson_water_content_falls_as_suction_rises():
    _, theta = moisture.retention_curve(80, 20)
    assert np.all(np.diff(theta) < 0)


def test_model_two_refuses_moisture_outside_the_table():
    with pytest.raises(ValueError, match="outside the Gupta-Larson range"):
        moisture.suction_kpa(0.6, 90, 10)


def test_report_eq_12_is_the_volume_of_the_toroidal_bridge():
    for phi in (0.05, 0.3, 0.8):
        for s in (0.0, 1e-4, 6e-4):
            assert moisture.report_eq12_volume(phi, s, 5e-3, 0.0) == pytest.approx(
                moisture.toroid_volume(phi, s, 5e-3, 0.0), rel=1e-9)


def test_a_small_bridge_at_contact_pulls_with_2_pi_r_gamma():
    # the toroidal bridge tends to the Willett et al. 2000 contact value 2 pi R gamma cos(theta)
    # as the volume vanishes (V / R^3 = 1e-3 ... 1e-8: 0.92 ... 0.996 of it)
    r, gamma = 5e-3, 7.56
    ratio = [moisture.bridge_force(0.0, r, r, v * r**3, 0.0, gamma) / (2 * math.pi * r * gamma)
             for v in (1e-3, 1e-5, 1e-8)]
    assert np.all(np.diff(ratio) > 0) and 0.9 < ratio[0] and ratio[-1] == pytest.approx(1.0, abs=0.005)


def test_a_bridge_breaks_at_the_lian_rupture_distance():
    v, theta = 8e-9, 0.2
    gap = (1 + 0.5 * theta) * v ** (1 / 3)
    assert moisture.rupture_gap(v, theta) == pytest.approx(gap)
    assert moisture.bridge_force(0.5 * gap * 0.999, 5e-3, 4e-3, v, theta, 7.56) > 0.0
    assert moisture.bridge_force(0.5 * gap * 1.001, 5e-3, 4e-3, v, theta, 7.56) == 0.0


def test_bridge_force_falls_with_the_gap():
    f = [moisture.bridge_force(s, 5e-3, 5e-3, 8e-9, 0.0, 7.56) for s in np.linspace(0, 9e-4, 10)]
    assert np.all(np.diff(f) < 0)


def test_surface_tension_scales_with_the_square_of_the_size_ratio():
    # report eq. 13: 10 mm model, 1 mm prototype -> gamma* = 7.56 N/m
    assert moisture.scaled_surface_tension(10e-3, 1e-3) == pytest.approx(7.56)


def lattice(r: float, gap: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Radii and centres of n^3 equal spheres on a cubic lattice, neighbours ``gap`` apart."""
    sites = np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"), -1).reshape(-1, 3) * (2 * r + gap)
    return np.full(len(sites), r), sites


def test_model_one_shares_the_water_equally_among_the_near_pairs():
    # a cubic lattice of equal spheres 0.4 mm apart: every lattice bond holds a bridge once the
    # rupture distance exceeds the gap, and the iteration settles on V = water / bonds
    r, gap, n = 5e-3, 4e-4, 6
    radii, sites = lattice(r, gap, n)
    gaps = moisture.bed_pair_gaps(radii, sites, 2 * r)
    bonds = 3 * n * n * (n - 1)
    assert np.count_nonzero(np.isclose(gaps, gap)) == bonds
    b = moisture.model_one(0.05, radii, gaps, 7.56)
    water = 0.05 * 2650 * len(radii) * 4 / 3 * math.pi * r**3 / 1000
    assert b.bridges == bonds and b.volume_m3 == pytest.approx(water / bonds)
    assert 2 * b.scr_m == pytest.approx(b.volume_m3 ** (1 / 3)) and 2 * b.scr_m > gap
    assert b.fmax_n == pytest.approx(moisture.bridge_force(0.0, r, r, b.volume_m3, 0.0, 7.56))


def test_model_one_counted_at_both_ends_gives_each_bridge_half_the_water():
    # moisture.bridge_count = "ends": each particle's near pairs summed (every bridge twice); on
    # the lattice every bond still holds a bridge, each of water / (2 bonds)
    from granlab.config.chain import MoistureSection
    r, gap, n = 5e-3, 4e-4, 6
    radii, sites = lattice(r, gap, n)
    gaps = moisture.bed_pair_gaps(radii, sites, 2 * r)
    bonds = 3 * n * n * (n - 1)
    pairs, ends = (moisture.model_one(0.05, radii, gaps, 7.56, count=c) for c in ("pairs", "ends"))
    assert ends.bridges == pairs.bridges == bonds
    assert ends.volume_m3 == pytest.approx(pairs.volume_m3 / 2)
    assert ends.scr_m == pytest.approx(pairs.scr_m / 2 ** (1 / 3))
    section = MoistureSection(model="liquid_bridge", moisture_gravimetric=0.05, bridge_law="toroidal",
                              bridge_count="ends")
    form = moisture.pair_moisture(section, radii, lambda: (radii, sites))
    assert float(form.args.split()[1]) == pytest.approx(ends.volume_m3)
    with pytest.raises(ValueError, match="bridge count"):
        moisture.model_one(0.05, radii, gaps, 7.56, count="bonds")


def test_model_one_water_is_the_moisture_times_the_mass_of_the_particles_as_given():
    # report 5.1: w_g is the water's mass over the solids' mass; a lighter stone holds less water
    # at the same w_g (particle.density_kg_m3, not a fixed 2650 kg/m3)
    from granlab.config.chain import MoistureSection
    r, gap, n = 5e-3, 4e-4, 6
    radii, sites = lattice(r, gap, n)
    section = MoistureSection(model="liquid_bridge", moisture_gravimetric=0.05, bridge_law="toroidal")
    volume = {}
    for rho in (2650.0, 1325.0):
        form = moisture.pair_moisture(section, radii, lambda: (radii, sites), rho)
        volume[rho] = float(form.args.split()[1])
    bonds = 3 * n * n * (n - 1)
    assert volume[2650.0] == pytest.approx(0.05 * 2650 * len(radii) * 4 / 3 * math.pi * r**3 / 1000 / bonds)
    assert volume[1325.0] == pytest.approx(0.5 * volume[2650.0])


def test_model_three_takes_tau_and_friction():
    m = moisture.model_three(80.5, 0.3)
    assert (m.tau_kpa, m.friction) == (80.5, 0.3)
    with pytest.raises(ValueError, match="friction"):
        moisture.model_three(80.5, -0.1)


def test_bridges_on_contact_is_passed_to_the_pair_style_and_off_by_default():
    import numpy as np
    from granlab.config.chain import MoistureSection
    radii = np.array([0.005, 0.003])
    default = moisture.pair_moisture(MoistureSection(model="hybrid", tau_kpa=80.5, friction_fines=0.3), radii)
    assert default.args == "suction 80500.0" and default.friction == 0.3
    contact = moisture.pair_moisture(MoistureSection(model="hybrid", tau_kpa=80.5, friction_fines=0.3,
                                                     bridges="contact"), radii)
    assert contact.args == "suction 80500.0 bridges contact" and "formed on contact" in contact.note


def test_friction_on_the_elastic_force_is_passed_to_the_pair_style_and_off_by_default():
    # the memo's rule (mu times the net normal force) unless asked; test_hill checks both rules
    import numpy as np
    from granlab.config.chain import MoistureSection
    radii = np.array([0.005, 0.003])
    assert "coulomb" not in moisture.pair_moisture(MoistureSection(model="hybrid", tau_kpa=80.5), radii).args
    elastic = moisture.pair_moisture(MoistureSection(model="hybrid", tau_kpa=80.5, bridges="contact",
                                                     friction_force="elastic"), radii)
    assert elastic.args == "suction 80500.0 coulomb elastic bridges contact" and elastic.held
