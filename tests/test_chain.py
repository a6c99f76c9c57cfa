"""The LWD chain on a tiny scene: stages, restart chaining, outputs."""

from __future__ import annotations

import json
import math
import re
import shutil

import numpy as np
import pytest

from granlab.run.provenance import source_commit
from granlab.physics import analysis
from granlab.chain import lwd
from granlab.chain.bed import skipped_fall_s
from granlab.engines import lammps
from granlab.config.chain import load_config
from granlab.errors import LammpsRunError, StageOrderError
from granlab.outputs.tables import read_hdf5
from granlab.run.runs import run_chain, stage
from granlab.chain.model import Scene
from conftest import TINY, granlab_cli

LAUNCH = lammps.Launch()


def test_chain_writes_the_summary_fields(tiny_run):
    rundir, cfg = tiny_run
    s = json.loads((rundir / "summary.json").read_text())
    # a 70 mm cylinder with 22 mm particles is all wall effect: loose bounds here; the demo
    # preset's values are checked against the report's range in the closing benchmark
    assert 0.2 < s["solid_fraction"]["after_compaction"] < 0.75
    assert 0.2 < s["solid_fraction"]["after_plate"] < 0.75
    compact = json.loads((rundir / "lwd-compact" / "stage.json").read_text())["results"]
    assert s["solid_fraction"]["after_compaction"] == compact["solid_fraction_per_impact"][-1]
    assert s["solid_fraction"]["after_settling"] == compact["solid_fraction"]
    assert s["fill_height_m"] > 0
    assert len(s["peak_deflections_um"]) == cfg.load.impacts == s["impacts"]
    assert isinstance(s["steady"], bool)
    assert len(s["max_deflections_um"]) == s["impacts"] and all(m > 0 for m in s["max_deflections_um"])
    assert s["delta_um"] == pytest.approx(sum(s["peak_deflections_um"][-2:]) / 2)
    # report eq. 6 with this plate and stress
    expected = 2 * cfg.plate.radius_m * 0.2 * (1 - 0.35**2) * 1e6 * 0.79 / s["delta_um"]
    assert s["e_lwd_mpa"] == pytest.approx(expected, rel=1e-4)


def test_each_impact_leaves_a_restart(tiny_run):
    rundir, cfg = tiny_run
    for i in range(1, cfg.compact.impacts + 1):
        assert (rundir / "lwd-compact" / f"impact_{i}.restart").exists()
    for i in range(1, cfg.load.impacts + 1):
        assert (rundir / "lwd-load" / f"impact_{i}.restart").exists()


def test_histories_in_csv_and_hdf5_agree(tiny_run):
    rundir, _ = tiny_run
    h5 = read_hdf5(rundir / "history.h5")
    assert set(h5) == {"lwd-drop", "lwd-compact", "lwd-plate", "lwd-load"}
    load = h5["lwd-load"]
    assert load["load_n"].max() == pytest.approx(392.7, rel=0.05)
    assert math.isclose(load["deflection_um"].max(), max(json.loads((rundir / "summary.json").read_text())
                                                         ["max_deflections_um"]), rel_tol=1e-9)


def test_the_lid_falls_as_if_let_go_from_the_lift_height(tiny_run):
    """Report 4.2.2: the lid falls compact.lid_lift_m onto the bed. It is let go 1 mm above the
    bed at the speed of that fall (the fall above is not stepped): until it touches the bed,
    every sample has v^2 = v0^2 + 2 g h, h its depth below the point the lift height above its
    release (energy of a free fall)."""
    rundir, cfg = tiny_run
    c = cfg.compaction()
    h = read_hdf5(rundir / "history.h5")["lwd-compact"]
    events = [json.loads(line) for line in (rundir / "lwd-compact" / "events.jsonl").read_text().splitlines()]
    for e in events[:c.impacts]:
        drop = h[h["phase"] == e["phase"]]
        free = drop.iloc[:int((drop["body_force_n"] != 0).to_numpy().argmax())]
        assert len(free) >= 2, e["tag"]
        origin = e["body_z_start_m"] + c.lift_m - 0.001
        energy = free["body_vz_m_s"] ** 2 - 2.0 * 9.81 * (origin - free["body_z_m"])
        assert np.allclose(energy, c.initial_speed_m_s**2, atol=1e-6), e["tag"]


def test_the_peak_deflection_is_the_largest_during_loading(tiny_run):
    """Report eq. 6: Delta averages "the peak deflection during loading": each impact's peak is
    the largest deflection from its start until the first sample after its load has gone,
    whatever the bed does under the resting plate afterwards."""
    rundir, cfg = tiny_run
    load = read_hdf5(rundir / "history.h5")["lwd-load"]
    s = json.loads((rundir / "summary.json").read_text())
    man = json.loads((rundir / "lwd-load" / "stage.json").read_text())
    assert s["peak_window_s"] == cfg.load.rise_time_s + cfg.load.fall_time_s
    for e, peak, largest in zip(man["events"], s["peak_deflections_um"], s["max_deflections_um"]):
        rows = load[load["phase"] == e["phase"]].reset_index(drop=True)
        gone = rows.index[(rows["load_n"] == 0.0) & (rows.index > rows["load_n"].idxmax())][0]
        assert peak == rows["deflection_um"].iloc[:gone + 1].max()
        assert rows["time_s"].iloc[gone] - e["t_start_s"] <= s["peak_window_s"] + cfg.numerics.history_interval_s
        assert largest >= peak


def test_every_phase_records_what_ended_it(tiny_run):
    rundir, _ = tiny_run
    man = json.loads((rundir / "lwd-load" / "stage.json").read_text())
    assert all(e["reason"] in ("settled", "cap") for e in man["events"])
    # a phase ended by its cap is named, and the run says it is not all at rest
    capped = [e["tag"] for e in man["events"] if e["reason"] == "cap"]
    assert man["results"]["ended_by_cap"] == capped and man["results"]["at_rest"] == (not capped)
    summary = json.loads((rundir / "summary.json").read_text())
    assert summary["stages"]["lwd-load"]["ended_by_cap"] == capped
    assert summary["at_rest"] == all(json.loads((rundir / s / "stage.json").read_text())["results"]["at_rest"]
                                     for s in ("lwd-drop", "lwd-compact", "lwd-plate", "lwd-load"))
    # each settling phase records its rates over the window at its end
    assert all(set(e["rates"]) == {"checks", "height_m_s", "velocity_m_s2", "body_m_s"} for e in man["events"])
    # never before the load pulse is over
    assert all(e["t_end_s"] - e["t_start_s"] >= 0.04 - 1e-9 for e in man["events"])


def test_the_lwd_load_work_is_the_integral_of_the_load_over_the_plate_path(tiny_run):
    # the energy check the DCP has: the load's work on the plate (fix granlab/body) against the
    # load integrated over the plate's descent in the history (sampled every 0.2 ms, so to 2 %)
    rundir, _ = tiny_run
    man = json.loads((rundir / "lwd-load" / "stage.json").read_text())
    h = read_hdf5(rundir / "history.h5")["lwd-load"]
    for event, work in zip(man["events"], man["results"]["load_work_j"]):
        pulse = h[h["phase"] == event["phase"]]
        descent = -np.trapezoid(pulse["load_n"], pulse["body_z_m"])
        # (on this tiny chaotic bed the plate can bounce up while loaded: the net work may be < 0)
        assert abs(work) > 0.1 and work == pytest.approx(descent, rel=0.02)


def window_checks(deck: str) -> list[int]:
    """Each settling phase's window in a rendered deck (macros.lmp.j2's comment)."""
    return [int(n) for n in re.findall(r"hold over the last (\d+) checks", deck)]


def test_the_rest_after_each_pulse_is_judged_over_its_own_window(tiny_run):
    # the tiny scene: checks every 4 ms, settle.window_s 0.02 s = 5 checks
    rundir, _ = tiny_run
    default = granlab_cli("render", "lwd-load", "--run", str(rundir))
    own = granlab_cli("render", "lwd-load", "--run", str(rundir), "--set", "load.rest_window_s=0.012")
    plate = granlab_cli("render", "lwd-plate", "--run", str(rundir), "--set", "load.rest_window_s=0.012")
    assert default.returncode == own.returncode == plate.returncode == 0, own.stderr
    assert set(window_checks(default.stdout)) == {5} and set(window_checks(own.stdout)) == {3}
    assert set(window_checks(plate.stdout)) == {5}     # only the load stage's rests


def test_status_of_a_complete_run(tiny_run):
    rundir, _ = tiny_run
    proc = granlab_cli("status", "--run", str(rundir))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.count(" complete ") == 4 and "delta_um" in proc.stdout and proc.stdout.endswith("complete\n")


def test_status_names_the_commit_that_made_the_stages(tiny_run, tmp_path):
    rundir, _ = tiny_run
    made = source_commit() or "unknown"       # unknown: installed outside a checkout (CI)
    assert f"  made by granlab commit {made}\n" in granlab_cli("status", "--run", str(rundir)).stdout
    other = tmp_path / "run"
    shutil.copytree(rundir, other)
    drop = json.loads((other / "lwd-drop" / "stage.json").read_text())
    (other / "lwd-drop" / "stage.json").write_text(json.dumps(dict(drop, commit="0123abc")))
    out = granlab_cli("status", "--run", str(other)).stdout
    assert f"  made by different code: lwd-drop commit 0123abc, lwd-compact commit {made}, " in out


def test_status_tells_how_each_phase_of_each_stage_ended(tiny_run):
    rundir, _ = tiny_run
    out = granlab_cli("status", "--run", str(rundir)).stdout
    mans = {n: json.loads((rundir / n / "stage.json").read_text()) for n in ("lwd-drop", "lwd-compact")}
    words = {"settled": "at rest", "cap": "by its cap (not at rest)", "fixed": "after its fixed time"}
    for man in mans.values():
        told = ", ".join(f"{e['tag']} {words[e['reason']]}" for e in man["events"])
        assert f"      phases: {told}\n" in out
        own = sum(e["t_end_s"] - e["t_start_s"] for e in man["events"])    # each phase's own
        assert f"{own:.4g} s simulated (to t = " in out


def test_status_gives_each_pulses_peak_and_the_set_it_left(tiny_run):
    rundir, _ = tiny_run
    out = granlab_cli("status", "--run", str(rundir)).stdout
    summary = json.loads((rundir / "summary.json").read_text())
    man = json.loads((rundir / "lwd-load" / "stage.json").read_text())
    sets = [(e["body_z_start_m"] - e["body_z_m"]) * 1e6 for e in man["events"]]
    shown = ", ".join(f"{p:.0f}/{s:.0f}" for p, s in zip(summary["peak_deflections_um"], sets))
    assert f"      pulses (peak / set, um): {shown}\n" in out


def test_status_of_a_run_whose_restart_was_changed_after_it_completed(tiny_run, tmp_path):
    rundir = tmp_path / "edited"
    shutil.copytree(tiny_run[0], rundir)
    with open(rundir / "lwd-plate" / "final.restart", "ab") as fh:
        fh.write(b"\0")
    proc = granlab_cli("status", "--run", str(rundir))
    assert proc.returncode == 8, proc.stdout + proc.stderr
    assert "lwd-plate    changed" in proc.stdout and "was changed after the stage completed" in proc.stdout
    assert "they do not stand" in proc.stdout and proc.stdout.endswith("incomplete\n")


def test_rerun_skips_complete_stages(tiny_run):
    rundir, cfg = tiny_run
    msgs = []
    run_chain(rundir, "lwd", cfg, LAUNCH, "demo", progress=msgs.append)
    assert msgs == [f"{n}: complete, skipped" for n in ("lwd-drop", "lwd-compact", "lwd-plate", "lwd-load")]


def test_stage_without_its_parent_is_refused(tmp_path):
    proc = granlab_cli("stage", "lwd-load", "--run", str(tmp_path / "empty"))
    assert proc.returncode == StageOrderError.exit_code
    assert "needs lwd-plate, which is missing" in proc.stderr


def test_stage_with_changed_upstream_parameters_is_refused(tiny_run):
    rundir, _ = tiny_run
    cfg, _ = load_config("lwd", "demo", files=(TINY,), sets=("compact.lid_mass_kg=20",))
    with pytest.raises(StageOrderError, match="compact.lid_mass_kg"):
        stage(rundir, "lwd-plate", cfg, LAUNCH, None)


@pytest.fixture(scope="module")
def fixed_parents(tmp_path_factory):
    """Drop and one lid impact with the report's fixed durations (no settling criterion): the
    lid lands 0.064 s into its 0.2 s drop."""
    sets = ("settle.fixed_durations=true", "drop.max_time_s=0.3", "compact.impacts=1", "compact.max_impacts=1",
            "compact.impact_time_s=0.2", "compact.settle_time_s=0.01")
    rundir = tmp_path_factory.mktemp("fixed")
    cfg, _ = load_config("lwd", "demo", files=(TINY,), sets=sets)
    for name in ("lwd-drop", "lwd-compact"):
        stage(rundir, name, cfg, LAUNCH, None)
    return rundir, sets


def test_extend_in_two_halves_matches_an_uninterrupted_run(tmp_path, fixed_parents):
    """Restart chaining: the settling after the compaction for 2T equals T then --extend T.
    Granular restarts are not bit-exact in LAMMPS (the restart holds full-step velocities, the
    running integrator half-step ones; a granular bed amplifies the difference): a bed settling
    0.14 s after the lid's impact is compared, its surface after 2 x 30 ms to 1e-6 m (measured
    1.2e-7 m; 1.1e-6 and 1.6e-6 m 6 ms and 0.34 s after the impact: the tiny bed is not at rest
    by then, and the round-off grows with its motion). Not the plate's
    placement on the tiny bed: the plate bounces on its two or three layers of stones for the
    whole phase (a free flight of 5 mm between contacts), and its height after a restart
    differed by 0.003 to 270 um with only the round-off changed."""
    src, sets = fixed_parents
    surface = {}
    for label, cap, extend in (("halves", 0.03, 0.03), ("whole", 0.06, 0.0)):
        rundir = tmp_path / label
        shutil.copytree(src / "lwd-drop", rundir / "lwd-drop")
        cfg, _ = load_config("lwd", "demo", files=(TINY,), sets=sets + (f"compact.settle_time_s={cap}",))
        res = stage(rundir, "lwd-compact", cfg, LAUNCH, None)
        if extend:
            res = stage(rundir, "lwd-compact", cfg, LAUNCH, None, extend_s=extend)
        surface[label] = res.manifest["results"]["surface_m"]
        assert res.manifest["results"]["t_end_s"] == pytest.approx(
            json.loads((src / "lwd-drop" / "stage.json").read_text())["results"]["t_end_s"]
            + cfg.compact.impact_time_s - skipped_fall_s(cfg.compaction()) + 0.06, abs=1e-5)
    assert surface["halves"] == pytest.approx(surface["whole"], abs=1e-6)


def test_edited_parent_restart_is_refused(tmp_path, fixed_parents):
    src, sets = fixed_parents
    for name in ("lwd-drop", "lwd-compact"):
        shutil.copytree(src / name, tmp_path / name)
    with open(tmp_path / "lwd-compact" / "final.restart", "ab") as fh:
        fh.write(b"edit")
    cfg, _ = load_config("lwd", "demo", files=(TINY,), sets=sets)
    with pytest.raises(StageOrderError, match="was changed after lwd-compact completed"):
        stage(tmp_path, "lwd-plate", cfg, LAUNCH, None)


def test_lammps_error_carries_the_error_line_and_stage(tmp_path):
    (tmp_path / "deck.lmp").write_text("units si\natom_style sphere\nbogus_command 1\n")
    with pytest.raises(LammpsRunError) as err:
        lammps.run_deck("lwd-test", tmp_path, "deck.lmp", LAUNCH)
    assert "bogus_command" in str(err.value) and "lwd-test" in str(err.value)
    assert (tmp_path / "log.lammps").exists()


def test_two_mpi_ranks_split_the_cylinder_across_x_y(tmp_path):
    """--np 2: mpiexec from the wheels, x-y decomposition, the lid body across ranks; the Class 5
    bed's neighbour lists and ghosts per atom type (the golden decks hold one rank's: one bin size)."""
    cfg, _ = load_config("lwd", "demo", files=(TINY,), sets=("drop.max_time_s=0.05", "drop.min_time_s=0.01",
                                                  "compact.impacts=1", "compact.max_impacts=1",
                                                  "compact.impact_time_s=0.07"))
    two = lammps.Launch(np=2)
    for name in ("lwd-drop", "lwd-compact"):
        res = stage(tmp_path, name, cfg, two, None)
        log = (res.stage_dir / "log.lammps").read_text()
        assert "2 by 1 by 1 MPI processor grid" in log
        assert "bin: multi" in log and "comm_modify     mode multi" in (res.stage_dir / "deck.lmp").read_text()
    assert res.manifest["results"]["disc_z_per_impact_m"][0] > 0


def test_per_type_ghosts_on_two_ranks_give_the_forces_of_one_rank(tiny_run, tmp_path):
    """On 2 ranks a bed of several size classes sends each type's ghosts only as far as
    its own largest touching distance (comm_modify mode multi); no contact across the cut is
    lost: every particle's force and torque equal those on one rank (no ghosts) to round-off.
    (The paper DCP bed, 17476 particles: 4.3e-15 N of 22 N.)"""
    from granlab.studies.bare import bare_deck
    rundir, cfg = tiny_run
    shutil.copy(rundir / "lwd-compact" / "final.restart", tmp_path / "bed.restart")
    got = {}
    for np_ in (1, 2):
        deck = bare_deck(Scene(cfg), "read_restart bed.restart", 0, after=(
            "write_dump all custom f.dump id fx fy fz tqx tqy tqz modify sort id format float %.17g"))
        (tmp_path / "f.lmp").write_text(deck)
        lammps.run_deck("forces", tmp_path, "f.lmp", lammps.Launch(np=np_, in_process=False))
        got[np_] = np.loadtxt(tmp_path / "f.dump", skiprows=9)
    assert "bin: multi" in (tmp_path / "log.lammps").read_text()
    assert np.abs(got[1][:, 1:4]).max() > 0.1          # a bed under its own weight
    np.testing.assert_allclose(got[2], got[1], rtol=0, atol=1e-12)


def test_settling_is_not_held_up_by_a_particle_in_flight(tmp_path):
    """DESIGN 5: a splash must not keep a settled bed 'moving'. A layer of particles at rest on
    the base and one small particle (0.04 % of the solid) thrown up at 1 m/s (in the air for
    0.2 s): the drop phase ends settled long before the particle lands (the old all-particle mean
    moved at 1/N m/s)."""
    from granlab.chain.registry import STAGES
    from granlab.outputs.tables import parse_events
    from granlab.chain.deck import prepare
    from granlab.run.manifest import stage_scene
    cfg, _ = load_config("lwd", "demo", files=(TINY,))
    drop = STAGES["lwd-drop"]
    files = prepare(drop, stage_scene(drop, cfg), {})
    head = files["particles.data"].split("Atoms # sphere")[0]
    head = head.replace(f"{cfg.mixture.count} atoms", "37 atoms")
    r = 0.004
    layer = [(x, y) for x in np.arange(-0.024, 0.025, 0.008) for y in np.arange(-0.024, 0.025, 0.008)
             if x * x + y * y < 0.026**2][:36]
    atoms = [f"{i + 1} 1 {2 * r!r} 2650.0 {float(x)!r} {float(y)!r} {r * 0.9999!r}" for i, (x, y) in enumerate(layer)]
    atoms.append(f"37 1 {r / 2!r} 2650.0 0.0 0.0 0.03")
    vel = [f"{i + 1} 0 0 0 0 0 0" for i in range(36)] + ["37 0 0 1.0 0 0 0"]
    files["particles.data"] = (head + "Atoms # sphere\n\n" + "\n".join(atoms) + "\n\nVelocities\n\n"
                               + "\n".join(vel) + "\n")
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    lammps.run_deck("lwd-drop", tmp_path, "deck.lmp", LAUNCH)
    end = parse_events(tmp_path)[0]
    assert end["reason"] == "settled"
    assert end["t_end_s"] < 0.1  # the thrown particle lands after about 0.2 s


def seated_copy(tiny_run, path):
    """A run directory with the tiny run's stages up to the placed plate."""
    rundir, _ = tiny_run
    for name in ("lwd-drop", "lwd-compact", "lwd-plate"):
        shutil.copytree(rundir / name, path / name)
    return path


def test_a_plate_still_sinking_from_one_pulse_to_the_next_is_not_seated():
    """Report 4.2.4: Delta is taken when there is no significant change in the deflection from
    one loading round to the next. The peaks of a moist demo bed (tau 27.5 kPa, seed 20140602)
    still fell 213, 189, 180 um (passed at the former 10 %); it seated at 152, 156, 145 um."""
    cfg, _ = load_config("lwd", "demo")
    c = cfg.load
    assert not analysis.steady([213.0, 188.8, 180.0], c.averaged_impacts, c.steady_tolerance)
    assert analysis.steady([152.2, 156.3, 144.5], c.averaged_impacts, c.steady_tolerance)


@pytest.mark.parametrize("tolerance, impacts", [(0.0, 5), (10.0, 3)])
def test_loading_goes_on_until_the_peak_deflection_is_steady(tiny_run, tmp_path, tolerance, impacts):
    """Report 4.2 step 2(b): load.impacts pulses, then one more at a time (each deck continuing
    from the last impact's restart) until the last averaged_impacts peaks are within
    steady_tolerance of their mean, at most load.max_impacts. Tolerance 0 is never met."""
    run = seated_copy(tiny_run, tmp_path)
    cfg, _ = load_config("lwd", "demo", files=(TINY,), sets=("load.max_impacts=5",
                                                             f"load.steady_tolerance={tolerance}"))
    res = stage(run, "lwd-load", cfg, LAUNCH, None)
    out = res.manifest["results"]
    assert out["impacts"] == impacts == len(out["peak_deflections_um"])
    assert out["steady"] is (tolerance > 0)
    # each pulse drives the plate down, though on the tiny bed a pulse can start with the plate
    # still rising from the one before (its phase ended by the cap) and peak below its start
    assert all(m >= p for m, p in zip(out["max_deflections_um"], out["peak_deflections_um"]))
    assert all(m > 0 for m in out["max_deflections_um"])
    assert out["delta_um"] == pytest.approx(np.mean(out["peak_deflections_um"][-2:]))
    events = res.manifest["events"]
    # each pulse's set: how far below its start the plate ended it
    assert out["set_per_pulse_um"] == pytest.approx([(e["body_z_start_m"] - e["body_z_m"]) * 1e6 for e in events])
    assert [e["phase"] for e in events] == list(range(1, impacts + 1))
    assert all(b["t_start_s"] >= a["t_end_s"] - 1e-12 for a, b in zip(events, events[1:]))
    for i in range(1, impacts + 1):
        assert (res.stage_dir / f"impact_{i}.restart").exists()
    warned = [w for w in res.manifest["warnings"] if "not within" in w]
    assert bool(warned) is (tolerance == 0)


@pytest.mark.parametrize("most, tolerance, impacts", [(2, 0.001, 2), (3, 1.0, 2)], ids=["to the cap", "compacted"])
def test_compaction_goes_on_while_an_impact_still_raises_the_solid_fraction(tiny_run, tmp_path, most, tolerance,
                                                                           impacts):
    """Report 4.2.2 / 7.2.1: at least compact.impacts lid drops, then one more at a time while
    the last raised the solid fraction below the lid by growth_tolerance or more (DESIGN 3), at
    most max_impacts; then the lid is lifted off and the bed settles, numbered after the last
    drop run. One drop shows no growth yet: a second always follows; a tolerance of 1 is met by
    the second."""
    rundir, _ = tiny_run
    run = tmp_path / "run"
    shutil.copytree(rundir / "lwd-drop", run / "lwd-drop")
    cfg, _ = load_config("lwd", "demo", files=(TINY,), sets=("compact.impacts=1", f"compact.max_impacts={most}",
                                                             f"compact.growth_tolerance={tolerance}"))
    res = stage(run, "lwd-compact", cfg, LAUNCH, None)
    out, events = res.manifest["results"], res.manifest["events"]
    assert out["impacts"] == impacts == len(out["solid_fraction_per_impact"])
    if tolerance == 1.0:
        assert out["compacted"]     # stopped before its cap
    assert [(e["phase"], e["tag"]) for e in events] == [(1, "impact1"), (2, "impact2"), (3, "lid_off"), (4, "settle")]
    assert all(b["t_start_s"] >= a["t_end_s"] - 1e-12 for a, b in zip(events, events[1:]))
    assert events[2]["t_end_s"] == events[2]["t_start_s"]     # the lift-off takes no time
    # uncompacted only at the cap, and then it says so
    warned = [w for w in res.manifest["warnings"] if "still grew" in w]
    assert bool(warned) is (not out["compacted"])
    # the chain goes on from the closing deck: the plate rests on this compacted bed's surface
    # (not below the lid's last height: this 120-particle bed can spring up when the lid is
    # lifted, by 11 mm on one round-off path)
    plate = stage(run, "lwd-plate", cfg, LAUNCH, None)
    assert plate.manifest["parent_final_restart_sha256"] == res.manifest["final_restart_sha256"]
    placed = plate.manifest["results"]
    assert abs(placed["plate_z_m"] - placed["surface_m"]) < min(cfg.mixture.radii_m)


def test_a_moist_chain_shares_the_dry_drop_and_runs_granlab_hill(tiny_run, tmp_path):
    # moisture off in the drop, on from compaction (report 4.2, DESIGN 2): a Model III run reuses
    # the dry run's drop as it is
    rundir, _ = tiny_run
    moist = tmp_path / "moist"
    moist.mkdir()
    shutil.copytree(rundir / "lwd-drop", moist / "lwd-drop")
    sets = ["--set", "moisture.model=hybrid", "--set", "moisture.tau_kpa=250", "--set", "moisture.friction_fines=0.3"]
    proc = granlab_cli("run", "lwd", "--run", str(moist), "--config", str(TINY), *sets)
    assert proc.returncode == 0, proc.stderr
    assert "lwd-drop: complete, skipped" in proc.stdout + proc.stderr
    deck = (moist / "lwd-compact" / "deck.lmp").read_text()
    assert "pair_style      granlab/hill moisture suction 250000.0" in deck and " 0.07 0.3\n" in deck
    assert "granlab/hill: moisture suction" in (moist / "lwd-load" / "log.lammps").read_text()
    man = json.loads((moist / "lwd-compact" / "stage.json").read_text())
    assert man["inputs"]["moisture"]["tau_kpa"] == 250.0
    dry, wet = (json.loads((d / "summary.json").read_text()) for d in (rundir, moist))
    assert wet["delta_um"] > 0 and wet["delta_um"] != dry["delta_um"]


def test_a_bed_moistened_after_compaction_shares_the_dry_compaction(tiny_run, tmp_path):
    # moisture.added = after_compaction: the compaction stays dry (its inputs are the dry run's),
    # the plate and the load see the moisture
    rundir, _ = tiny_run
    wet = tmp_path / "wetted"
    wet.mkdir()
    for name in ("lwd-drop", "lwd-compact"):
        shutil.copytree(rundir / name, wet / name)
    sets = ["--set", "moisture.model=hybrid", "--set", "moisture.tau_kpa=250", "--set", "moisture.added=after_compaction"]
    proc = granlab_cli("run", "lwd", "--run", str(wet), "--config", str(TINY), *sets)
    assert proc.returncode == 0, proc.stderr
    assert "lwd-compact: complete, skipped" in proc.stdout + proc.stderr
    assert "granlab/hill moisture suction 250000.0" in (wet / "lwd-plate" / "deck.lmp").read_text()
    man = json.loads((wet / "lwd-plate" / "stage.json").read_text())
    assert man["inputs"]["moisture"]["added"] == "after_compaction"
    dry, moist = (json.loads((d / "summary.json").read_text()) for d in (rundir, wet))
    assert moist["solid_fraction"]["after_compaction"] == dry["solid_fraction"]["after_compaction"]
    assert moist["delta_um"] != dry["delta_um"]


def test_every_stage_leaves_a_snapshot_and_dumps_when_asked(tiny_run, tmp_path):
    rundir, _ = tiny_run
    for name in ("lwd-drop", "lwd-compact", "lwd-plate", "lwd-load"):
        assert (rundir / name / "snapshot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert not (rundir / name / "particles.dump").exists()   # off by default
    proc = granlab_cli("stage", "lwd-drop", "--run", str(tmp_path / "r"), "--config", str(TINY),
                       "--set", "output.dump_interval_s=0.05")
    assert proc.returncode == 0, proc.stderr
    frames = (tmp_path / "r" / "lwd-drop" / "particles.dump").read_text().split("ITEM: TIMESTEP")[1:]
    assert len(frames) >= 4 and "ITEM: ATOMS id type radius x y z vx vy vz fx fy fz" in frames[0]


def test_without_a_terminal_each_phase_end_is_told_in_one_line(tmp_path):
    from conftest import TINY
    proc = granlab_cli("stage", "lwd-drop", "--run", str(tmp_path / "r"), "--config", str(TINY),
                       "--set", "drop.max_time_s=0.1")
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"^lwd-drop: drop ended by its cap \(not at rest\) at t = 0\.1\d* s \(\d+ s wall\)$", proc.stderr, re.M)
    # warnings read as granlab's, without Python's file and line
    assert "granlab: warning: lwd-drop: phase drop ended by its cap" in proc.stderr
    assert "UserWarning" not in proc.stderr


def test_a_finished_run_prints_its_results_with_units_and_json_on_request(tiny_run, tmp_path):
    rundir, _ = tiny_run
    table = granlab_cli("run", "lwd", "--run", str(rundir))
    assert table.returncode == 0, table.stderr
    assert "Delta (averaged peaks)" in table.stdout and " um" in table.stdout and " MPa" in table.stdout
    assert len(table.stdout.splitlines()) < 12
    full = granlab_cli("run", "lwd", "--run", str(rundir), "--json")
    assert json.loads(full.stdout)["delta_um"] > 0.0


def test_steady_peaks_of_a_plate_still_sinking_are_not_a_seated_plate():
    """The paper bed's fourth copy (runs/paper-chain/replicas/r04) stopped at pulse 12 on peaks
    708, 800, 753, 783 um steady within 5 % while each pulse left the plate 1.0-1.1 mm lower: a
    plate pushed on into the bed. The run itself seated: its last pulses 291, 264, 263 um
    left it 163, 109, 147 um lower (it sprang back)."""
    cfg, _ = load_config("lwd", "paper", sets=("load.seated_set_fraction=1.0",))
    r04_peaks, r04_sets = [708.0, 800.0, 753.0, 783.0], [996.0, 1138.0, 1039.0, 1096.0]
    assert analysis.steady(r04_peaks, 3, cfg.load.steady_tolerance)
    assert not analysis.seated(r04_peaks, r04_sets, 3, 1.0)
    assert not lwd.settled_plate(cfg, r04_peaks, r04_sets)
    assert analysis.seated([291.0, 264.0, 263.0], [163.0, 109.0, 147.0], 3, 1.0)
    # by default the report's rule alone: the peaks' steadiness
    default, _ = load_config("lwd", "paper")
    assert lwd.settled_plate(default, r04_peaks, r04_sets)
