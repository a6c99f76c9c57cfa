"""Before a long run granlab says what it may cost: the stages' caps as simulated time, as wall
time at the rate this machine last measured, and the disk of their restarts."""

from __future__ import annotations

import json

import pytest
from conftest import TINY

from granlab.config.chain import load_config
from granlab.run import estimate


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GRANLAB_RATES", str(tmp_path / estimate.RATES))
    return tmp_path


def test_the_estimate_is_every_phase_to_its_cap_at_the_measured_rate(cache):
    cfg, _ = load_config("lwd", "demo")
    c, p, ld = cfg.compact, cfg.plate, cfg.load
    caps = cfg.drop.max_time_s + c.max_impacts * c.impact_time_s + c.settle_time_s + p.max_time_s \
        + ld.max_impacts * ld.impact_time_s
    (cache / estimate.RATES).write_text(json.dumps(
        {estimate.rate_key(cfg, 1): {"particle_steps_per_s": 1e6, "stage": "lwd-drop"}}))
    line = estimate.before_run(cfg, ["lwd-drop", "lwd-compact", "lwd-plate", "lwd-load"], 2e-6, 1)
    wall_min = cfg.mixture.count * caps / 2e-6 / 1e6 / 60
    assert f"at most {caps:.3g} s simulated" in line
    assert f"at most {wall_min:.0f} min at this machine's last measured rate (1 M particle-steps/s" in line
    assert "restarts about" in line


def test_without_a_measured_rate_the_estimate_says_so(cache):
    cfg, _ = load_config("lwd", "demo")
    assert "no rate measured on this machine yet" in estimate.before_run(cfg, ["lwd-drop"], 2e-6, 1)


def test_a_completed_stage_records_its_particle_steps_per_second(cache, tiny_run):
    run, _ = tiny_run
    man = json.loads((run / "lwd-drop" / "stage.json").read_text())
    cfg, _ = load_config("lwd", "demo", (TINY,))
    estimate.record_rate(cfg, 1, man)
    events = man["events"]
    steps = sum(e["t_end_s"] - e["t_start_s"] for e in events) / man["timestep_s"]
    rate = json.loads((cache / estimate.RATES).read_text())[estimate.rate_key(cfg, 1)]["particle_steps_per_s"]
    assert rate == pytest.approx(events[-1]["atoms"] * steps / man["wall_time_s"])


def test_the_progress_line_gives_the_measured_rate_and_what_the_caps_leave(tmp_path, monkeypatch):
    from granlab.run import progress
    (tmp_path / progress.PLAN).write_text(json.dumps({"phases": [
        {"index": 1, "what": "lid drop 1 (report 4.2.2)", "max_s": 0.5},
        {"index": 2, "what": "bed settles", "max_s": 0.5}]}))
    history = tmp_path / "history.txt"
    clock = iter([1000.0, 1100.0])    # wall seconds at the two looks
    monkeypatch.setattr(progress.time, "time", lambda: next(clock))
    watch = progress.Watcher("lwd-compact", tmp_path)
    history.write_text("# phase time_s\n1 0.10\n")
    watch.line()
    history.write_text("# phase time_s\n1 0.10\n1 0.20\n")
    line = watch.line()    # 100 s wall for 0.1 s simulated: 1000 s per simulated second
    assert "phase 1/2 (lid drop 1), t = 0.2 s, 17 min wall per simulated s" in line
    # the phase started at 0.10 s (first seen), 0.1 s of its 0.5 s used: 0.4 s left, the stage 0.9 s
    assert "this phase at most 7 min more, the stage at most 15 min" in line


def test_the_estimate_also_gives_each_stages_last_simulated_time_here(cache, tiny_run):
    run, _ = tiny_run
    cfg, _ = load_config("lwd", "demo", (TINY,))
    mans = {s: json.loads((run / s / "stage.json").read_text()) for s in ("lwd-drop", "lwd-plate")}
    for man in mans.values():
        estimate.record_rate(cfg, 1, man)
    own = {s: sum(e["t_end_s"] - e["t_start_s"] for e in man["events"]) for s, man in mans.items()}
    line = estimate.before_run(cfg, ["lwd-drop", "lwd-plate"], 2e-6, 1)
    rate = json.loads((cache / estimate.RATES).read_text())[estimate.rate_key(cfg, 1)]["particle_steps_per_s"]
    wall = estimate.clock(120 * (own["lwd-drop"] + own["lwd-plate"]) / 2e-6 / rate)
    assert (f"; about {wall} if each takes the simulated time of its last complete run here "
            f"(lwd-drop {own['lwd-drop']:.3g} s, lwd-plate {own['lwd-plate']:.3g} s)") in line
    # a stage not yet completed here at this size: no 'about'
    assert "about" not in estimate.before_run(cfg, ["lwd-drop", "lwd-load"], 2e-6, 1).split("restarts")[0]


def test_the_rate_of_the_nearest_particle_count_is_taken(cache):
    demo, _ = load_config("lwd", "demo")
    paper, _ = load_config("lwd", "paper")
    (cache / estimate.RATES).write_text(json.dumps({
        estimate.rate_key(demo, 2): {"particle_steps_per_s": 0.7e6, "stage": "dcp-load"},
        estimate.rate_key(paper, 2): {"particle_steps_per_s": 12e6, "stage": "lwd-load"}}))
    assert "(12 M particle-steps/s, lwd-load)" in estimate.before_run(paper, ["lwd-load"], 1e-6, 2)
    assert "(0.7 M particle-steps/s, dcp-load)" in estimate.before_run(demo, ["lwd-load"], 1e-6, 2)


def test_a_stage_run_partly_at_another_dt_records_no_rate(cache, tiny_run):
    run, _ = tiny_run
    man = json.loads((run / "lwd-drop" / "stage.json").read_text())
    cfg, _ = load_config("lwd", "demo", (TINY,))
    estimate.record_rate(cfg, 1, man | {"timestep_s": man["timestep_s"] / 2})    # as the DCP blows' pulse dt
    record = json.loads((cache / estimate.RATES).read_text())
    assert estimate.rate_key(cfg, 1) not in record and record[estimate.DURATIONS]
