"""Chapter 8 of the report: field targets, model fits and the parameter maps (Tables 6-9)."""

from __future__ import annotations

import pytest

from granlab.physics import translation as tr


@pytest.mark.parametrize("mu,gn", [(0.2, 4.38), (0.3, 3.43), (0.4, 3.10)])
def test_lwd_grading_number_of_each_friction_is_table_6(mu, gn):
    assert tr.gn_from_mu("lwd", mu) == pytest.approx(gn, abs=0.006)


@pytest.mark.parametrize("tau,w", [(27.5, 11.0), (80.5, 8.58), (114, 7.80), (250, 6.02)])
def test_lwd_moisture_of_each_suction_is_table_7(tau, w):
    assert tr.w_from_tau("lwd", tau) == pytest.approx(w, abs=0.02)
    assert tr.tau_from_w("lwd", tr.w_from_tau("lwd", tau)) == pytest.approx(tau, rel=1e-12)


@pytest.mark.parametrize("mu,gn", [(0.2, 3.85), (0.3, 3.72), (0.4, 3.67)])
def test_dcp_grading_number_of_each_friction_is_table_8(mu, gn):
    assert tr.gn_from_mu("dcp", mu) == pytest.approx(gn, abs=0.006)


@pytest.mark.parametrize("tau,w", [(27.5, 11.7), (80.5, 7.87), (114, 7.16), (250, 6.01)])
def test_dcp_moisture_of_each_suction_is_table_9_and_inverts(tau, w):
    assert tr.w_from_tau("dcp", tau) == pytest.approx(w, abs=0.05)  # the table rounds to 3 digits
    assert tr.tau_from_w("dcp", tr.w_from_tau("dcp", tau)) == pytest.approx(tau, rel=1e-9)


def test_friction_map_inverts():
    for test in ("lwd", "dcp"):
        assert tr.mu_from_gn(test, tr.gn_from_mu(test, 0.3)) == pytest.approx(0.3, rel=1e-12)
    with pytest.raises(ValueError, match="outside the LWD map"):
        tr.mu_from_gn("lwd", 2.5)


def test_report_overlap_region_of_the_lwd_translation():
    # report 8.1: the stiffest model case (tau 250, mu 0.4) stands for w 6 %, GN 3.3, and the
    # softest (tau 27.5, mu 0.2) for w 10 %, GN 4.3: Delta_expt ~ 2.1 Delta_DEM at both ends
    for (mu, tau), (gn, w) in (((0.4, 250.0), (3.3, 6.0)), ((0.2, 27.5), (4.3, 10.0))):
        ratio = tr.delta_expt_um(gn, w) / tr.delta_dem_um(mu, tau)
        assert ratio == pytest.approx(2.1, rel=0.35)


def test_predict_translates_a_material_both_ways():
    p = tr.predict("lwd", 3.43, 8.58)
    assert p.mu == pytest.approx(0.3, abs=0.002) and p.tau_kpa == pytest.approx(80.5, rel=0.01)
    assert p.field == pytest.approx(2.1 * p.model) and p.target == pytest.approx(122 + 43 + 46.3 * 3.58)
    assert p.e_lwd_mpa == pytest.approx(2 * 0.1 * 0.2 * (1 - 0.35**2) * 1e6 * 0.79 / p.field)
    d = tr.predict("dcp", 3.72, 7.87)
    assert d.mu == pytest.approx(0.3, abs=0.003) and d.field == pytest.approx(d.model + 5.0)


def test_predict_takes_the_moisture_in_percent_as_its_option_says():
    from conftest import granlab_cli
    proc = granlab_cli("predict", "--test", "lwd", "--gn", "3.43", "--moisture-pct", "8.58")
    assert proc.returncode == 0, proc.stderr
    assert "gravimetric moisture 8.58 %" in proc.stdout
    assert f"{tr.predict('lwd', 3.43, 8.58).mu:.4g}" in proc.stdout
