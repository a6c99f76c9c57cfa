"""Report section 8.1 steps 1-5: the calibration, fed with the report's own fits sampled on the
Table 5 grid, gives back the report's maps (eqs. 26-29, 33-35)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from granlab.physics import calibration as cal
from granlab.physics import translation as tr

TABLE_5_TAU_KPA = (27.5, 80.5, 114.0, 250.0)
TABLE_5_MU = (0.2, 0.3, 0.4)


def table_5_members(test: str, noise: float = 0.0):
    grid = list(itertools.product(TABLE_5_MU, TABLE_5_TAU_KPA))
    mu, tau = (np.array(v) for v in zip(*grid))
    value = np.array([tr.MODEL[test](m, t) for m, t in grid])
    return mu, tau, value * (1.0 + noise * np.random.default_rng(1).standard_normal(len(value)))


def assert_maps_close(got: tr.Maps, want: tr.Maps, rel: float):
    for mu in TABLE_5_MU:
        assert got.gn(mu) == pytest.approx(want.gn(mu), rel=rel)
    for tau in TABLE_5_TAU_KPA:
        assert got.w(tau) == pytest.approx(want.w(tau), rel=rel)
    for name in ("g0", "g1", "w0", "w1", "w2"):
        assert getattr(got, name) == pytest.approx(getattr(want, name), rel=rel, abs=1e-12)


def test_the_fit_recovers_the_report_form_of_the_lwd_results_eq_24():
    fit = cal.fit_model("lwd", *table_5_members("lwd"))
    assert (fit.a, fit.b, fit.c) == pytest.approx((340.0, 3.25, 49.8), rel=1e-9) and fit.r2 == pytest.approx(1.0)


def test_the_overlap_region_gives_the_lwd_factor_2_1_of_eq_25():
    mu, tau, value = table_5_members("lwd")
    scale = cal.overlap_scale("lwd", tr.MODEL["lwd"], tr.FIELD["lwd"], mu, tau)
    assert scale.kind == "multiply" and scale.value == pytest.approx(2.1, rel=0.01)


def test_lwd_calibration_returns_the_report_maps_eqs_26_to_29():
    c = cal.calibrate("lwd", *table_5_members("lwd"))
    assert_maps_close(c.maps, tr.MAPS["lwd"], rel=0.02)
    assert c.anchor_w == pytest.approx(6.0, abs=0.05)


def test_dcp_calibration_with_the_report_shift_returns_the_maps_eqs_33_to_35():
    c = cal.calibrate("dcp", *table_5_members("dcp"), scale=tr.SCALE["dcp"])
    assert (c.model.a, c.model.b, c.model.c) == pytest.approx((12.4, 10.6, 1.36), rel=1e-9)
    assert_maps_close(c.maps, tr.MAPS["dcp"], rel=0.02)


def test_the_dcp_overlap_corners_give_a_smaller_shift_than_the_report_eq_32():
    # the report states + 5 mm; the corner rule of 8.1 applied to the DCP fit gives + 3.4 mm
    mu, tau, _ = table_5_members("dcp")
    scale = cal.overlap_scale("dcp", tr.MODEL["dcp"], tr.FIELD["dcp"], mu, tau)
    assert scale.kind == "add" and scale.value == pytest.approx(3.41, abs=0.02)


def test_noisy_sweep_results_still_calibrate_within_2_percent_of_gn():
    c = cal.calibrate("lwd", *table_5_members("lwd", noise=0.005))
    for mu in TABLE_5_MU:
        assert c.maps.gn(mu) == pytest.approx(tr.MAPS["lwd"].gn(mu), rel=0.02)


def test_a_sweep_over_one_parameter_only_is_refused():
    with pytest.raises(ValueError, match="vary both mu and tau"):
        cal.fit_model("lwd", [0.2, 0.3, 0.4], [250.0] * 3, [90.0, 80.0, 70.0])


def test_field_fit_recovers_eq_23_from_its_own_samples():
    gn, w = np.meshgrid([3.0, 4.0, 5.0, 6.0], [5.0, 7.0, 9.0, 11.0])
    f = cal.fit_field(gn.ravel(), w.ravel(), tr.FIELD["lwd"](gn.ravel(), w.ravel()))
    assert (f.a, f.b, f.c) == pytest.approx((122.0, 100.0, 46.3), rel=1e-9)
