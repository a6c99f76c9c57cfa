"""The settling window (granlab/physics/settling.py): the report's rates judged over the last checks
(report 4.2.1, 4.2.3: 1 mm/s of height, 1 mm/s^2 of velocity, 1 mm/s of a body's position)."""

from __future__ import annotations

import numpy as np
import pytest

from granlab.physics import settling

DT = 0.005     # the checks' interval (numerics.check_interval_s)


def fitted(weights, rates_newest_first) -> float:
    return float(np.dot(weights, rates_newest_first))


def test_the_window_slope_of_a_steady_rate_is_that_rate():
    # per-check rates of a level changing at 2.5 mm/s: their weighted sum is the rate itself
    for checks in (2, 10, 20):
        w = settling.rate_weights(checks, DT)
        assert sum(w) == pytest.approx(1.0, rel=1e-12)
        assert fitted(w, np.full(checks, 2.5e-3)) == pytest.approx(2.5e-3, rel=1e-12)


def test_the_window_slope_is_the_least_squares_slope_of_the_level():
    # the level y_k = y_0 - dt sum of the rates since: the weights give numpy's polyfit slope
    rng = np.random.default_rng(1)
    rates = rng.normal(0.0, 1e-2, 20)                     # newest first
    levels = np.concatenate([[0.0], -DT * np.cumsum(rates)])   # y_0 .. y_20, k checks ago
    t = -DT * np.arange(21)
    slope = np.polyfit(t, levels, 1)[0]
    assert fitted(settling.rate_weights(20, DT), rates) == pytest.approx(slope, rel=1e-10)


def test_a_velocity_alternating_from_check_to_check_is_not_a_rate():
    # the paper LWD drop's resting bed: the mean vz alternates, the per-check rate swings by
    # +-1e-2 m/s^2, ten times the report's 1 mm/s^2, and one check is below it only by chance;
    # over the window the slope stays below 6 A / (dt (W^2 - 1)) for W + 1 samples
    amplitude = 0.5e-2 * DT                    # the mean vz swings +-A about its mean
    rates = np.array([(-1) ** m * 2 * amplitude / DT for m in range(20)])
    assert np.abs(rates).min() > 1e-3          # every single check fails the old test
    slope = fitted(settling.rate_weights(20, DT), rates)
    assert abs(slope) <= 6 * amplitude / (DT * (21**2 - 1)) * (1 + 1e-9)
    assert abs(slope) < 1e-4


def body_rate(heights_newest_first, checks: int) -> float:
    """The deck's body rate, evaluated in Python on the same formula."""
    w = settling.window(checks, DT, settling.BODY_AT_REST, ["f_lid[1]"], settling.Thresholds(1e-3, 1e-3, 1e-3))
    env = {"abs": abs, **{f"v_w_b0_{k}": z for k, z in enumerate(heights_newest_first)}}
    for name, formula in w.helpers:    # in the deck's order, as LAMMPS evaluates them
        env[f"v_{name}"] = eval(formula, env)
    return eval(w.body_rate, env)


def test_a_lid_at_the_top_of_a_bounce_is_not_at_rest():
    # a lid thrown up at 0.5 m/s: at the top of its flight vz = 0 (the old test's body speed),
    # but over the window it rose and fell by centimetres
    checks = 20
    t = -DT * np.arange(checks + 1) + 0.5 / 9.81          # now: the apex
    z = 0.1 + 0.5 * t - 0.5 * 9.81 * t**2
    assert abs(0.5 - 9.81 * t[0]) < 1e-12                  # no speed at the apex
    assert body_rate(z, checks) > 0.1                      # m/s: far from 1 mm/s
    # the same lid resting, ringing by 1 um: at rest
    rest = 0.1 + 1e-6 * np.sin(np.arange(checks + 1))
    assert body_rate(rest, checks) < 1e-4
    assert body_rate(z, checks) == pytest.approx((z.max() - z.min()) / (checks * DT), rel=1e-12)


def test_the_condition_names_every_term_of_the_phase():
    limits = settling.Thresholds(1e-3, 2e-3, 3e-3)
    drop = settling.window(20, DT, settling.BED_AT_REST, [], limits)
    plate = settling.window(20, DT, settling.BODY_AT_REST, ["f_plate[1]"], limits)
    assert "v_w_velocity_rate" in drop.condition and "v_w_body_rate" not in drop.condition
    assert "v_w_velocity_rate" not in plate.condition and "(v_w_body_rate<0.003)" in plate.condition
    assert "(v_w_count>=20)" in drop.condition and drop.condition.startswith("v_landed")
    # the state a checkpoint records: every kept value
    assert len(plate.names) == 20 + 21 and "w_b0_20" in plate.names


# ---- the deck's window in real LAMMPS (templates/macros.lmp.j2), fed known series ------------

CHECKS = 10


def run_window(tmp_path, terms, rates, velocities=None, heights=None) -> tuple[int, list[list[float]]]:
    """Check after check, a deck samples scripted per-check rates (and a body's height: its
    value at the window's start first) through the stage decks' own window macros and stops
    where a phase would: the check it settled at (0: never) and LAMMPS's rates at each check."""
    from granlab.engines import decks
    from conftest import run_lmp
    limits = settling.Thresholds(1e-3, 1e-3, 1e-3)
    w = settling.window(CHECKS, DT, terms, ["v_body_z"] if heights is not None else [], limits)
    n = len(rates)
    velocities = np.zeros(n) if velocities is None else velocities

    def seq(name, values):
        return f"variable {name} index " + " ".join(repr(float(v)) for v in values) + "\n"

    macros = decks.environment().from_string(
        '{% from "macros.lmp.j2" import window_start, window_sample with context %}'
        "{{ window_start(p) }}\nLOOP\n{{ window_sample(p.window) }}\n")
    start, sample = macros.render(p={"window": w, "window_state": None}).split("LOOP")
    nexts = "next hseq vseq" + (" zseq" if heights is not None else "") + "\n"
    deck = ("units si\n" + seq("hseq", [0.0, *rates]) + seq("vseq", [0.0, *velocities])
            + (seq("zseq", heights) + "variable body_z equal v_zseq\n" if heights is not None else "")
            + "variable height_rate equal v_hseq\nvariable velocity_rate equal v_vseq\nvariable landed equal 1\n"
            + start + f"variable settled_at equal 0\nvariable k loop {n}\nlabel loop\n" + nexts + sample
            + f'variable settled equal "{w.condition}"\n'
            + 'print "RATES $(v_w_height_rate:%.17g) $(v_w_velocity_rate:%.17g) $(v_w_body_rate:%.17g)" '
              "append rates.txt screen no\n"
            + 'if "${settled} == 1" then "variable settled_at equal ${k}" "jump SELF done"\n'
            + "next k\njump SELF loop\nlabel done\n"
            + 'print "SETTLED_AT ${settled_at}" file settled.txt screen no\n')
    run_lmp(tmp_path, deck)
    at = int((tmp_path / "settled.txt").read_text().split()[1])
    rows = [list(map(float, line.split()[1:])) for line in (tmp_path / "rates.txt").read_text().splitlines()]
    return at, rows


def first_settled(ok) -> int:
    """The first check (1-based) at which the window is full and ok(k) holds."""
    return next(k for k in range(CHECKS, 1000) if ok(k))


def test_a_resting_bed_with_noisy_velocity_settles_over_the_window_not_at_one_noisy_check(tmp_path):
    # a bed at rest (its height falls at 0.1 mm/s) whose mean vz alternates: the per-check
    # velocity rate swings by +-1.2e-2 m/s^2 with one chance dip below 1 mm/s^2 at check 4, where
    # the single-check test stopped; over the window the alternation cancels
    rng = np.random.default_rng(7)
    velocity = np.array([(-1) ** m * 1.2e-2 for m in range(40)]) * (1 + 0.05 * rng.standard_normal(40))
    velocity[3] = 4e-4
    height = np.full(40, -1e-4)
    old = next(k for k in range(40) if abs(velocity[k]) < 1e-3 and abs(height[k]) < 1e-3) + 1
    w = settling.rate_weights(CHECKS, DT)
    slope = [np.dot(w, velocity[k - CHECKS:k][::-1]) for k in range(CHECKS, 41)]
    expected = first_settled(lambda k: abs(slope[k - CHECKS]) < 1e-3)
    at, rows = run_window(tmp_path, settling.BED_AT_REST, height, velocity)
    assert old == 4 and at == expected and at >= CHECKS
    assert rows[at - 1][1] == pytest.approx(slope[at - CHECKS], rel=1e-12, abs=1e-15)
    assert rows[at - 1][0] == pytest.approx(-1e-4, rel=1e-9)


def test_a_lid_at_the_top_of_a_bounce_is_not_at_rest_until_the_bounce_leaves_the_window(tmp_path):
    # the lid thrown up at 0.15 m/s from 50 mm lands again after 31 ms (6 checks; at check 3 it
    # is at the top, vz ~ 0, where the old test saw a body at rest), then lies still
    t = DT * np.arange(41)
    z = 0.05 + np.maximum(0.0, 0.15 * t - 0.5 * 9.81 * t**2)
    at, rows = run_window(tmp_path, settling.BODY_AT_REST, np.zeros(40), heights=z)
    expected = first_settled(lambda k: (z[k - CHECKS:k + 1].max() - z[k - CHECKS:k + 1].min()) / (CHECKS * DT) < 1e-3)
    assert at == expected and at > 6 + CHECKS - 1
    assert rows[2][2] > 0.01    # at the top of the bounce: centimetres per second over the window
