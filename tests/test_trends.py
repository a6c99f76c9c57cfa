"""The directions of report Figs. 57 and 58 in a sweep's results (granlab.studies.trends,
benchmarks/trends.py), on tables made by hand with known differences."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
import pytest
from conftest import ROOT

from granlab.studies.trends import FIG57, FIG58, SEED, trends, verdicts

VARIED = ["moisture.tau_kpa", "moisture.friction_fines", SEED, "mixture.count"]
SEEDS = (1, 2, 3)


def table(count: int, seed_effect: dict[int, float], tau_effect: float, mu_effect: float,
          noise: dict[tuple, float] | None = None) -> pd.DataFrame:
    """Delta = 100 + the seed's + tau_effect at 27.5 kPa + mu_effect at friction 0.2 (+ noise)."""
    rows = []
    for tau in (27.5, 250.0):
        for mu in (0.2, 0.4):
            for s in SEEDS:
                delta = 100 + seed_effect[s] + (tau_effect if tau == 27.5 else 0) + (mu_effect if mu == 0.2 else 0)
                delta += (noise or {}).get((tau, mu, s), 0.0)
                rows.append({"moisture.tau_kpa": tau, "moisture.friction_fines": mu, SEED: s,
                             "mixture.count": count, "complete": True, "delta_um": delta})
    return pd.DataFrame(rows)


def test_a_direction_beyond_the_seeds_scatter_holds_at_each_held_value():
    found = trends(table(900, {1: 0, 2: 3, 3: -2}, tau_effect=30, mu_effect=20,
                         noise={(27.5, 0.2, 1): 1.0, (250.0, 0.4, 2): -1.5}), VARIED)
    assert [(t.direction, dict(t.at)) for t in found] == [
        (FIG57, {"moisture.friction_fines": 0.2}), (FIG57, {"moisture.friction_fines": 0.4}),
        (FIG58, {"moisture.tau_kpa": 27.5}), (FIG58, {"moisture.tau_kpa": 250.0})]
    assert all(dict(t.scene) == {"mixture.count": 900} and t.seeds == SEEDS for t in found)
    assert [round(t.difference, 6) for t in found] == pytest.approx([30 + 1 / 3, 30 + 0.5, 20 + 1 / 3, 20 + 0.5])
    assert all(t.holds for t in found)


def test_seeds_pair_the_members_that_share_a_drop():
    """Seeds that part by far more than the effect still show it when every seed shows it alike."""
    found = trends(table(900, {1: -80, 2: 0, 3: 90}, tau_effect=10, mu_effect=10,
                         noise={(27.5, 0.2, 1): 0.5, (27.5, 0.4, 3): 0.5, (250.0, 0.2, 2): 0.5}), VARIED)
    assert all(t.larger.sd > 50 and t.holds for t in found)


def test_a_difference_within_the_scatter_or_against_the_report_does_not_hold():
    scattered = trends(table(900, {1: 0, 2: 0, 3: 0}, tau_effect=5, mu_effect=-30,
                             noise={(27.5, 0.2, 1): 40, (27.5, 0.4, 2): -35, (250.0, 0.2, 3): 30}), VARIED)
    fig57 = [t for t in scattered if t.direction is FIG57]
    fig58 = [t for t in scattered if t.direction is FIG58]
    assert not any(t.holds for t in fig57)
    assert all(t.difference < 0 and t.verdict.p is not None and not t.holds for t in fig58)


def test_each_scene_and_only_complete_members_with_both_ends_count():
    both = pd.concat([table(450, {1: 0, 2: 1, 3: 2}, 30, 20), table(3600, {1: 0, 2: 1, 3: 2}, 30, 20)])
    both.loc[(both["mixture.count"] == 3600) & (both[SEED] == 3), "complete"] = False
    both = both[~((both["mixture.count"] == 450) & (both["moisture.tau_kpa"] == 250.0))]
    found = trends(both, VARIED)
    assert {(dict(t.scene)["mixture.count"], t.direction.figure) for t in found} == {
        (450, "Fig. 58"), (3600, "Fig. 57"), (3600, "Fig. 58")}
    assert all(t.seeds == (1, 2) for t in found if dict(t.scene)["mixture.count"] == 3600)


@pytest.fixture
def sweep(tmp_path):
    """A sweep directory of two sizes by hand: the first shows both directions, the second neither."""
    out = tmp_path / "trend sweep"
    out.mkdir()
    t = pd.concat([table(450, {1: 0, 2: 1, 3: 2}, 30, 20, noise={(27.5, 0.2, 1): 1.0, (250.0, 0.4, 2): -1.5}),
                   table(900, {1: 0, 2: 0, 3: 0}, 5, 5, noise={(27.5, 0.2, 1): 40})])
    t["member"] = [f"m{i:03d}" for i in range(len(t))]
    t["mu"], t["tau_kpa"] = t["moisture.friction_fines"], t["moisture.tau_kpa"]
    t.to_csv(out / "results.csv", index=False)
    grid = {"moisture.tau_kpa": [27.5, 250.0], "moisture.friction_fines": [0.2, 0.4], SEED: list(SEEDS)}
    (out / "sweep.json").write_text(json.dumps({
        "test": "lwd", "preset": "demo", "source": "by hand", "grid": grid, "set": {"moisture.model": "hybrid"},
        "listed": [{"mixture.count": 450}, {"mixture.count": 900}], "members": {m: {} for m in t["member"]}}))
    return out


def test_the_sweep_report_page_shows_each_scene_s_directions(sweep):
    from granlab.report.html import sweep_page
    page = sweep_page(sweep)
    assert "The directions of report Figs. 57 and 58" in page
    assert "count 450: the report&#x27;s direction beyond the scatter: Fig. 57 2 of 2; Fig. 58 2 of 2" in page
    assert "<th>mixture.count</th>" in page        # the listed members' keys among the results' columns


def test_the_trends_script_prints_each_scene_s_verdict(sweep):
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "trends.py"), str(sweep)],
                          capture_output=True, text=True, check=True)
    last = proc.stdout.splitlines()[-2:]
    assert last[0] == "count 450: the report's direction beyond the scatter: Fig. 57 2 of 2; Fig. 58 2 of 2"
    assert last[1] == "count 900: the report's direction beyond the scatter: Fig. 57 0 of 2; Fig. 58 0 of 2"


def test_the_sweep_plot_draws_a_line_per_scene_at_the_mean_of_its_seeds(sweep):
    from granlab.figures import pyplot
    from granlab.report.plots import sweep_lines
    done = pd.read_csv(sweep / "results.csv")
    _, ax = pyplot().subplots()
    sweep_lines(ax, done, "delta_um", ["mixture.count"], "mu", "tau_kpa", "o", lambda mu: f"mu = {mu:g}")
    labels = [c.get_label() for c in ax.containers]
    assert labels == ["count 450, mu = 0.2", "count 450, mu = 0.4", "count 900, mu = 0.2", "count 900, mu = 0.4"]
    x, y = ax.containers[0].lines[0].get_data()       # count 450, mu 0.2: tau 27.5 and 250 kPa
    mine = done[(done["mixture.count"] == 450) & (done["mu"] == 0.2)]
    assert list(x) == [27.5, 250.0]
    assert list(y) == pytest.approx([mine[mine["tau_kpa"] == t]["delta_um"].mean() for t in (27.5, 250.0)])


def test_a_scene_that_leaves_a_key_at_its_default_is_one_scene_for_both_figures():
    """The demo size of the trend sweep lists no cylinder radius: a blank in results.csv."""
    t = pd.concat([table(450, {1: 0, 2: 1, 3: 2}, 30, 20), table(900, {1: 0, 2: 1, 3: 2}, 30, 20)])
    t["container.radius_m"] = [float("nan") if c == 450 else 0.063 for c in t["mixture.count"]]
    found = trends(t, [*VARIED, "container.radius_m"])
    assert len(found) == 8
    assert {t.scene for t in found} == {(("mixture.count", 450), ("container.radius_m", None)),
                                        (("mixture.count", 900), ("container.radius_m", 0.063))}
    assert verdicts(found)[0].startswith("count 450: ") and verdicts(found)[1].startswith("count 900, radius_m 0.063: ")
    from granlab.report.plots import scene_label
    assert scene_label(["mixture.count", "container.radius_m"], (450, float("nan"))) == "count 450, "
