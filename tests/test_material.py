"""The material from a sieve analysis (report eq. 1, Tables 1 and 2)."""

from __future__ import annotations

import pytest

from granlab.physics import material as mat

TABLE_2 = (100.0, 90.0, 60.0, 35.0)   # report Table 2: percent finer at 25, 19, 9.5, 4.75 mm
MID_BAND = (100.0, 95.0, 70.0, 57.5, 42.5, 22.5, 6.5)


def test_grading_number_sums_the_seven_sieves():
    assert mat.grading_number(MID_BAND) == pytest.approx(3.94)
    assert mat.coarse_grading_number(MID_BAND) == pytest.approx(3.225)


def test_table_2_gives_the_class_5_dem_mixture():
    # 22, 13, 7 mm diameters with 10, 30, 25 % of the mass and 35 % fines below 4.75 mm
    c = mat.dem_classes(TABLE_2)
    assert [round(2e3 * r) for r in c.radii_m] == [22, 13, 7]
    assert c.volume_fractions == pytest.approx((10 / 65, 30 / 65, 25 / 65))
    assert [round(v, 2) for v in c.volume_fractions] == [0.15, 0.46, 0.38] and c.fines_pct == 35.0


def test_a_curve_inside_the_class_5_band_passes_and_one_outside_is_named():
    assert mat.outside_class_5(MID_BAND) == []
    coarse = (100.0, 85.0, 45.0, 30.0, 15.0, 8.0, 2.0)
    assert mat.outside_class_5(coarse)[0].startswith("19 mm: 85 % not in 90-100 %")
    assert len(mat.outside_class_5(coarse)) == 7 - 1


def test_bad_sieve_curves_are_refused():
    with pytest.raises(ValueError, match="must not grow"):
        mat.grading_number((100, 90, 95, 50, 30, 10, 5))
    with pytest.raises(ValueError, match="give percent passing for 7 sieves"):
        mat.grading_number((100, 90))
