"""The chaos floor as a test (studies/floor.py) against closed forms and tables of Student's t, and
the report's Tables 13 and 14 as granlab holds them (studies/published.py) against the report's
own arithmetic."""

from __future__ import annotations

import math

import pytest

from granlab.physics.analysis import e_lwd_mpa
from granlab.studies import floor
from granlab.studies.floor import Sample, difference, nearer
from granlab.studies.published import TABLE13, TABLE14


@pytest.mark.parametrize("t", [0.3, 1.0, 2.0, 7.5])
def test_the_t_tail_on_one_and_two_degrees_of_freedom_is_the_closed_form(t):
    # df 1 (Cauchy): 1 - 2 atan(t) / pi; df 2: 1 - t / sqrt(2 + t^2)
    assert floor.t_two_sided(t, 1) == pytest.approx(1.0 - 2.0 * math.atan(t) / math.pi, rel=1e-12)
    assert floor.t_two_sided(t, 2) == pytest.approx(1.0 - t / math.sqrt(2.0 + t * t), rel=1e-12)


@pytest.mark.parametrize("df, t975", [(1, 12.7062), (4, 2.77645), (8, 2.30600), (30, 2.04227), (1e7, 1.95996)])
def test_the_tail_beyond_the_tables_5_percent_points_is_5_percent(df, t975):
    # Student's t table, two-sided 5 % (e.g. Abramowitz and Stegun Table 26.10)
    assert floor.t_two_sided(t975, df) == pytest.approx(0.05, abs=2e-6)


def test_two_runs_with_copies_are_compared_by_welchs_t():
    a, b = Sample((1.0, 2.0, 3.0, 4.0, 5.0)), Sample((2.0, 4.0, 6.0, 8.0, 10.0))
    v = difference(a, b)
    # by hand: s_a^2/n = 0.5, s_b^2/n = 2; t = -3/sqrt(2.5); df = 2.5^2 / (0.5^2/4 + 2^2/4)
    assert v.t == pytest.approx(-3.0 / math.sqrt(2.5), rel=1e-12)
    assert v.df == pytest.approx(6.25 / 1.0625, rel=1e-12)
    assert v.p == pytest.approx(floor.t_two_sided(v.t, v.df)) and not v.beyond


def test_a_single_run_is_judged_by_the_prediction_interval_of_one_more_copy():
    copies = Sample((1.0, 2.0, 3.0, 4.0, 5.0))
    v = difference(Sample((10.0,)), copies)
    assert v.t == pytest.approx(7.0 / (math.sqrt(2.5) * math.sqrt(1.2)), rel=1e-12) and v.df == 4
    assert v.beyond and difference(copies, Sample((10.0,))).t == pytest.approx(-v.t)
    assert not difference(Sample((4.0,)), copies).beyond


def test_two_ways_of_running_the_same_beds_are_compared_pair_by_pair():
    # differences 1, 2, 3: mean 2, s.d. 1, t = 2 sqrt(3), df 2, p = 1 - t / sqrt(2 + t^2)
    v = floor.paired(Sample((10.0, 20.0, 30.0)), Sample((11.0, 22.0, 33.0)))
    t = 2.0 * math.sqrt(3.0)
    assert v.t == pytest.approx(t) and v.df == 2 and v.p == pytest.approx(1.0 - t / math.sqrt(2.0 + t * t))
    assert floor.paired(Sample((1.0,)), Sample((2.0,))).p is None


def test_without_copies_that_differ_there_is_no_verdict():
    shared = Sample((0.17, 0.17, 0.17))
    v = difference(shared, Sample((0.18,)))
    assert v.p is None and not v.beyond and "share the stage" in v.text() and "a single run" in v.text()


def test_nearer_is_judged_as_a_ratio_against_the_two_codes_geometric_midpoint():
    codes = {"DEMP-3D": 137.0, "PFC3D": 590.0}          # midpoint sqrt(137 x 590) = 284.3
    spread = nearer(Sample((300.0, 250.0, 380.0, 290.0, 330.0)), codes)
    assert spread.name == "PFC3D" and not spread.verdict.beyond
    close = (150.0, 160.0, 140.0, 155.0, 145.0)
    tight = nearer(Sample(close), codes)
    assert tight.name == "DEMP-3D" and tight.verdict.beyond
    assert tight.ratios["DEMP-3D"] == pytest.approx(math.prod(close) ** 0.2 / 137.0, rel=1e-12)
    # the ratio scale gives Delta and E_LWD = c / Delta one answer
    deltas = (300.0, 250.0, 380.0, 290.0, 330.0)
    moduli = nearer(Sample(tuple(27729.0 / d for d in deltas)), {"DEMP-3D": 27729.0 / 137, "PFC3D": 27729.0 / 590})
    assert moduli.name == "PFC3D" and moduli.verdict.p == pytest.approx(spread.verdict.p, rel=1e-9)


@pytest.mark.parametrize("column", sorted(TABLE13.columns))
def test_table13s_moduli_are_eq6_of_its_deflections(column):
    # report eq. 6 with the plate of 4.2.4 (r 0.1 m, 0.2 MPa, nu_s 0.35, D 0.79): to the report's rounding
    values = TABLE13.values(column)
    for code in ("DEMP-3D", "PFC3D"):
        e = e_lwd_mpa(values["delta_um"][code], 0.1, 0.2, 0.35, 0.79)
        assert e == pytest.approx(values["e_lwd_mpa"][code], rel=0.012)


def test_table14s_mean_penetration_is_the_mean_of_its_five_blows_but_at_12_percent_in_demp3d():
    blows = {"dry": {"DEMP-3D": (69.9, 21.9, 9.1, 9.0, 3.3), "PFC3D": (26.8, 66.6, 44.6, 13.6, 3.8)},
             "6": {"DEMP-3D": (45.9, 28.0, 25.0, 24.5, 23.0), "PFC3D": (2.9, 24.1, 4.3, 6.0, 5.7)},
             "12": {"DEMP-3D": (29.4, 24.9, 29.9, 17.5, 9.3), "PFC3D": (16.1, 6.4, 11.7, 5.8, 18.7)}}
    for column, codes in blows.items():
        for code, five in codes.items():
            printed = TABLE14.values(column)["dpi_mm"][code]
            if (column, code) == ("12", "DEMP-3D"):    # the report prints 26.2; its blows average 22.2
                assert printed == 26.2 and sum(five) / 5 == pytest.approx(22.2)
            else:
                assert printed == pytest.approx(sum(five) / 5, abs=0.051)
