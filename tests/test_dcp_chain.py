"""The DCP chain on a tiny scene: surcharge, cone-rod, blows, DPI (report 4.3, Appendix C.4)."""

from __future__ import annotations

import json
import math
import re
import shutil

import numpy as np
import pytest

from granlab.physics import analysis
from granlab.engines import lammps
from granlab.config.chain import load_config
from granlab.run.status import FAILED, report
from granlab.errors import ConfigError, InstabilityError, StageOrderError
from granlab.outputs.tables import read_hdf5
from granlab.run.runs import resolve_config, stage
from granlab.chain.dcp import load_timestep, pulse_timestep
from conftest import TINY_DCP, granlab_cli, run_tiny_chain

LAUNCH = lammps.Launch()


@pytest.fixture(scope="module")
def tiny_dcp(tmp_path_factory):
    return run_tiny_chain(tmp_path_factory, "dcp", TINY_DCP, "dcp run")


def copy_to_cone(src, dst):
    for name in ("dcp-drop", "dcp-compact", "dcp-cone"):
        shutil.copytree(src / name, dst / name)
    shutil.copy(src / "config.json", dst / "config.json")


def test_summary_has_fill_height_solid_fraction_penetrations_and_dpi(tiny_dcp):
    rundir, cfg = tiny_dcp
    s = json.loads((rundir / "summary.json").read_text())
    assert s["test"] == "dcp"
    assert 0.05 < s["fill_height_m"] < 0.2
    assert 0.4 < s["solid_fraction"]["after_compaction"] < 0.7
    # one definition in both chains (report 4.2.2, Tables 13/14): below the disc at the end of its
    # last drop; after the settling that follows, named as such
    compact = json.loads((rundir / "dcp-compact" / "stage.json").read_text())["results"]
    assert s["solid_fraction"]["after_compaction"] == compact["solid_fraction_per_impact"][-1]
    assert s["fill_height_m"] == compact["disc_z_per_impact_m"][-1]
    assert s["solid_fraction"]["after_settling"] == compact["solid_fraction"]
    assert s["fill_height_after_settling_m"] == compact["surcharge_z_m"]
    assert s["initial_penetration_mm"] > 0
    assert len(s["penetrations_mm"]) == cfg.blows.blows
    assert s["dpi_mm"] == pytest.approx(np.mean(s["penetrations_mm"]))


def test_surcharge_stays_on_the_bed_and_moves_freely(tiny_dcp):
    rundir, _ = tiny_dcp
    h = read_hdf5(rundir / "history.h5")
    compact_end = h["dcp-compact"]["surcharge_z_m"].iloc[-1]
    cone = h["dcp-cone"]
    assert cone["surcharge_z_m"].iloc[0] == pytest.approx(compact_end, abs=1e-4)  # carried over
    assert cone["surcharge_z_m"].max() - cone["surcharge_z_m"].min() > 1e-5     # not held in place
    assert np.abs(cone["surcharge_vz_m_s"]).max() > 1e-4
    # solid fraction below the surcharge (report 4.3.2)
    assert cone["solid_fraction"].iloc[-1] > 0.3


def test_cone_is_released_at_the_base_of_the_surcharge(tiny_dcp):
    rundir, _ = tiny_dcp
    cone = json.loads((rundir / "dcp-cone" / "stage.json").read_text())["results"]
    compact = json.loads((rundir / "dcp-compact" / "stage.json").read_text())["results"]
    assert cone["tip_release_z_m"] == pytest.approx(compact["surcharge_z_m"], abs=1e-9)
    assert cone["initial_penetration_mm"] == pytest.approx(
        (cone["tip_release_z_m"] - cone["cone_tip_z_m"]) * 1e3, rel=1e-9)


def test_penetration_per_blow_is_the_tip_drop_over_the_blow(tiny_dcp):
    rundir, cfg = tiny_dcp
    res = json.loads((rundir / "dcp-load" / "stage.json").read_text())["results"]
    h = read_hdf5(rundir / "history.h5")["dcp-load"]
    for blow, pen in enumerate(res["penetrations_mm"], start=1):
        rows = h[h["phase"] == blow]
        # the recorded history agrees with the deck's own start and end positions (the last
        # history sample may fall a little before the end of the blow)
        assert (rows["penetration_mm"].iloc[-1] - rows["penetration_mm"].iloc[0]) == pytest.approx(pen, abs=0.05)
    cone = json.loads((rundir / "dcp-cone" / "stage.json").read_text())["results"]
    total = (cone["cone_tip_z_m"] - res["cone_tip_z_m"]) * 1e3
    assert sum(res["penetrations_mm"]) == pytest.approx(total, abs=1e-6)


def test_dpi_is_the_mean_penetration_per_blow():
    events = [{"body_z_start_m": 0.30, "body_z_m": 0.28}, {"body_z_start_m": 0.28, "body_z_m": 0.27}]
    pen = analysis.penetrations_mm(events)
    assert pen == pytest.approx([20.0, 10.0])
    assert analysis.dpi_mm(pen) == pytest.approx(15.0)


def test_the_rest_after_each_blow_is_judged_over_its_own_window(tiny_dcp):
    rundir, cfg = tiny_dcp
    checks = round(cfg.settle.window_s / cfg.numerics.check_interval_s)
    decks = [granlab_cli("render", "dcp-load", "--run", str(rundir), *more).stdout
             for more in ((), ("--set", f"blows.rest_window_s={cfg.settle.window_s / 2}"))]
    found = [{int(n) for n in re.findall(r"hold over the last (\d+) checks", d)} for d in decks]
    assert found == [{checks}, {round(checks / 2)}] and checks >= 4


def test_each_blow_leaves_a_restart(tiny_dcp):
    rundir, cfg = tiny_dcp
    for i in range(1, cfg.blows.blows + 1):
        assert (rundir / "dcp-load" / f"blow_{i}.restart").exists()


def test_the_pulse_is_sampled_finely_and_its_impulse_is_the_triangle(tiny_dcp):
    rundir, cfg = tiny_dcp
    res = json.loads((rundir / "dcp-load" / "stage.json").read_text())["results"]
    h = read_hdf5(rundir / "history.h5")["dcp-load"]
    pulse = h[(h["phase"] == 1) & (h["load_n"] > 0)]
    assert len(pulse) >= 50
    b = cfg.blows
    for impulse in res["impulse_n_s"]:
        assert impulse == pytest.approx(0.5 * b.peak_force_n * (b.rise_time_s + b.fall_time_s), rel=1e-3)
    assert max(res["peak_force_n"]) == pytest.approx(b.peak_force_n, rel=0.01)


def test_the_pulse_runs_below_the_chain_timestep_and_the_rest_of_the_blow_at_it(tiny_dcp):
    rundir, cfg = tiny_dcp
    load = json.loads((rundir / "dcp-load" / "stage.json").read_text())
    cone = json.loads((rundir / "dcp-cone" / "stage.json").read_text())
    assert load["pulse_timestep_s"] < cone["timestep_s"]
    assert load["timestep_s"] == cone["timestep_s"]
    assert load["timestep_source"] == "auto"
    # the history's steps: every step of the pulse at its own dt, then rows at the chain's interval
    h = read_hdf5(rundir / "history.h5")["dcp-load"]
    t = h[h["phase"] == 1]["time_s"].to_numpy()
    steps = np.diff(t)
    assert steps[:50] == pytest.approx(load["pulse_timestep_s"], rel=1e-3)
    every = round(cfg.numerics.history_interval_s / load["timestep_s"]) * load["timestep_s"]
    assert steps[-10:] == pytest.approx(every, rel=1e-3)


def test_a_run_made_before_the_switch_after_the_pulse_keeps_the_pulse_timestep_for_the_whole_blow(tmp_path, tiny_dcp):
    """A DCP run recorded without blows.after_pulse_timestep ran its blows at the pulse's dt
    throughout; its later stages and copies do the same (config/migrations.py)."""
    src, _ = tiny_dcp
    copy_to_cone(src, tmp_path)
    rec = json.loads((tmp_path / "config.json").read_text())
    del rec["data"]["blows"]["after_pulse_timestep"]
    (tmp_path / "config.json").write_text(json.dumps(rec))
    old = resolve_config(tmp_path, "dcp", None, (), ())
    assert old.blows.after_pulse_timestep == "pulse"
    assert load_timestep(old) == pulse_timestep(old)
    now = resolve_config(src, "dcp", None, (), ())
    assert load_timestep(now).dt_s > pulse_timestep(now).dt_s


def test_a_blow_with_a_far_too_large_timestep_is_stopped_as_unstable(tmp_path, tiny_dcp):
    src, cfg = tiny_dcp
    copy_to_cone(src, tmp_path)
    cfg2, _ = load_config("dcp", "demo", files=(TINY_DCP,), sets=("blows.timestep_s=4e-5",))
    with pytest.warns(UserWarning, match="safe step"):
        with pytest.raises(InstabilityError, match="unstable|left the container|NaN|energy") as err:
            stage(tmp_path, "dcp-load", cfg2, LAUNCH, None)
    assert ".cpp" not in str(err.value) and "blows.timestep_s" in str(err.value)
    assert (tmp_path / "dcp-load.failed" / "log.lammps").exists()
    assert not (tmp_path / "dcp-load").exists()
    # granlab status names the failed stage and its error, and says so in its exit code
    text, code = report(tmp_path)
    assert code == FAILED and "dcp-load     failed" in text and "unstable" in text
    assert "dcp-cone     complete" in text


def blow_path(rundir) -> tuple[np.ndarray, np.ndarray]:
    """The cone tip's penetration (mm) against time over the blows, from the run's history."""
    h = read_hdf5(rundir / "history.h5")["dcp-load"]
    return h["time_s"].to_numpy(), h["penetration_mm"].to_numpy()


EARLY_S = 0.008   # the first 8 ms of a blow: the pulse and the push into the bed


@pytest.fixture(scope="module")
def early_blows(tmp_path_factory, tiny_dcp):
    """The first 8 ms of the tiny bed's first blow with the whole blow at the pulse's dt, and at
    half of it."""
    src, _ = tiny_dcp
    dt = json.loads((src / "dcp-load" / "stage.json").read_text())["pulse_timestep_s"]
    path = {}
    for label, step in (("dt", dt), ("half", dt / 2)):
        work = tmp_path_factory.mktemp(f"early-{label}")
        copy_to_cone(src, work)
        sets = ("blows.blows=1", f"blows.blow_time_s={EARLY_S!r}", f"blows.min_time_s={EARLY_S!r}",
                f"blows.timestep_s={step!r}", "blows.after_pulse_timestep='pulse'")
        c, _ = load_config("dcp", "demo", files=(TINY_DCP,), sets=sets)
        stage(work, "dcp-load", c, LAUNCH, None)
        path[label] = blow_path(work)
    return path


def test_one_blow_converges_in_the_timestep(early_blows):
    """The cone tip's path over the first 8 ms of a blow (the pulse and the push into the bed) at
    dt and dt/2 agrees within 3 % of its travel (measured on the tiny bed: 0.5 % of 6.0 mm; dt
    against dt/4 0.6 %). Later in a blow the tip's path through a few particles is chaotic: over
    12 ms, where the tip meets a particle and rebounds, dt, dt/2 and dt/4 part by 3-12 % without a
    trend, so the end-of-blow value of one trajectory is not a dt test (benchmarks/dcp_timestep.py)."""
    t, pen = early_blows["dt"]
    travel = pen.max() - pen.min()
    assert travel > 1.0
    assert np.abs(np.interp(t, *early_blows["half"]) - pen).max() < 0.03 * travel


def test_a_blow_at_the_chain_timestep_after_its_pulse_follows_one_at_the_pulse_timestep(early_blows, tiny_dcp):
    """The default blow (the pulse at its own dt, the rest at the chain's, here twice it) against
    the whole blow at the pulse's dt over the same first 8 ms: within the 3 % of the dt test above
    (measured on the tiny bed: 0.9 % of 6.0 mm, against 0.5 % for dt/2 throughout)."""
    rundir, _ = tiny_dcp
    t, pen = blow_path(rundir)
    ref_t, ref = early_blows["dt"]
    first = t <= ref_t[-1]
    travel = ref.max() - ref.min()
    assert np.abs(np.interp(t[first], ref_t, ref) - pen[first]).max() < 0.03 * travel


def test_hammer_blow_reports_its_force_history(tmp_path, tiny_dcp):
    src, _ = tiny_dcp
    copy_to_cone(src, tmp_path)
    cfg, _ = load_config("dcp", "demo", files=(TINY_DCP,), sets=("blows.model='hammer'", "blows.blows=1"))
    res = stage(tmp_path, "dcp-load", cfg, LAUNCH, None).manifest["results"]
    h = read_hdf5(tmp_path / "history.h5")["dcp-load"]
    on = h[h["load_n"] > 0]
    b = cfg.blows
    momentum = b.hammer_mass_kg * math.sqrt(2 * 9.81 * b.hammer_drop_m)
    # the hammer is stopped at least and at most bounced back elastically
    assert momentum * 0.9 < res["impulse_n_s"][0] < 2.0 * momentum
    assert len(on) > 50 and res["peak_force_n"][0] > 1e4
    # the hammer is part of the system: the energy audit does not count its work as input
    assert res["energy_excess_j"][0] < 1.0


def test_dcp_stage_out_of_order_is_refused(tmp_path):
    proc = granlab_cli("stage", "dcp-load", "--run", str(tmp_path / "r"), "--config", str(TINY_DCP))
    assert proc.returncode == StageOrderError.exit_code
    assert "needs dcp-cone, which is missing" in proc.stderr


def test_dcp_stage_in_an_lwd_run_directory_is_refused(tmp_path):
    (tmp_path / "config.json").write_text(json.dumps({"test": "lwd", "preset": "demo", "data": {}}))
    proc = granlab_cli("stage", "dcp-drop", "--run", str(tmp_path))
    assert proc.returncode == ConfigError.exit_code
    assert "holds a LWD chain" in proc.stderr


def test_lammps_stops_named_as_instabilities_are_explained_with_the_users_keys():
    from granlab.run.runner import unstable_cause
    halt = "ERROR: Fix halt condition for fix-id leak met on step 1200 with value 1 (src/fix_halt.cpp:1)"
    assert "left the container" in unstable_cause(halt, 1e-6)
    guard = ("ERROR: granlab/guard: unstable: two particles overlap by 0.2 of the smaller radius at step 5 "
             "(limit 0.1); lower the time step (/x/src/granlab/engines/cpp/fix_granlab_guard.cpp:94)")
    told = unstable_cause(guard, 1.5e-6)
    assert "overlap by 0.2" in told and ".cpp" not in told
    assert told.endswith("lower the time step: numerics.timestep_s below the 1.5e-06 s this stage used, "
                         "or a smaller numerics.rayleigh_fraction or numerics.max_timestep_s")
    assert unstable_cause(guard, 4e-5, "blows.timestep_s").endswith("blows.timestep_s below the 4e-05 s this stage used")
    assert "left the container" in unstable_cause("ERROR: Lost atoms: original 240 current 239", 1e-6)
    assert unstable_cause("ERROR: Unknown command: foo", 1e-6) is None


def test_a_particle_outside_the_container_stops_the_run(tmp_path):
    # DESIGN 5: particles leaving the container are detected (the leak halt or lost atoms)
    from granlab.chain.registry import STAGES
    from granlab.errors import LammpsRunError
    from granlab.chain.deck import prepare
    from granlab.run.manifest import stage_scene
    from granlab.run.runner import unstable_cause
    cfg, _ = load_config("dcp", "demo", files=(TINY_DCP,))
    drop = STAGES["dcp-drop"]
    files = prepare(drop, stage_scene(drop, cfg), {})
    lines = files["particles.data"].splitlines()
    row = lines.index("Atoms # sphere") + 2
    fields = lines[row].split()
    fields[4], fields[5] = "0.03", "0.0"  # centre 5 mm outside the 25 mm cylinder
    lines[row] = " ".join(fields)
    files["particles.data"] = "\n".join(lines) + "\n"
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    with pytest.raises(LammpsRunError) as exc:
        lammps.run_deck("dcp-drop", tmp_path, "deck.lmp", LAUNCH)
    assert "left the container" in unstable_cause(exc.value.error_line, 1e-6)


def test_blows_run_split_over_two_mpi_ranks(tmp_path, tiny_dcp):
    src, _ = tiny_dcp
    copy_to_cone(src, tmp_path)
    cfg, _ = load_config("dcp", "demo", files=(TINY_DCP,), sets=("blows.blows=1", "blows.blow_time_s=0.012",
                                                                "blows.min_time_s=0.012"))
    man = stage(tmp_path, "dcp-load", cfg, lammps.Launch(np=2), None).manifest
    assert man["launch"].startswith("mpiexec -n 2")
    assert man["results"]["impulse_n_s"][0] == pytest.approx(5.25, rel=1e-3)
    _, pen = blow_path(tmp_path)
    assert pen.max() - pen[0] > 1.0    # the blow drove the cone into the bed
