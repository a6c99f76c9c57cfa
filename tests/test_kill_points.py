"""Nothing lost: a whole chain killed with kill -9 at several points (during a LAMMPS
step of the drop, between lid impacts, while granlab writes a stage's outputs, inside a load
pulse) and started again with the same command each time ends complete, every phase run once,
with the results of an uninterrupted run to the last bit: a resumed deck sets up once after
reading its restart, and the run that wrote the restart sets up there too, its clock rebased at
the restart (templates/macros.lmp.j2)."""

from __future__ import annotations

import json
import sys

import pytest

from conftest import TINY, granlab_cli
from test_resume import kill_after

# tolerance 0 is never met: the load runs its 3 pulses, then 2 more decks of one pulse each; the
# compaction one drop, a second (one shows no growth), then its closing deck (lid off, settle)
SETS = ("numerics.checkpoint_interval_s=0.05", "drop.min_time_s=0.15", "load.max_impacts=5",
        "load.steady_tolerance=0", "compact.impacts=1", "compact.max_impacts=2")
# (what is happening, file whose appearance starts the clock, seconds after it to kill)
KILL_POINTS = [
    ("a LAMMPS step of the drop, past a checkpoint", ".lwd-drop.*/checkpoint.json", 0.3),
    ("between lid impacts", ".lwd-compact.*/impact_1.restart", 0.0),
    ("after the last lid impact, before the lid is lifted off", ".lwd-compact.*/impact_2.restart", 0.0),
    ("granlab writing the plate stage's outputs", ".lwd-plate.*/history.csv", 0.0),
    ("inside the second load pulse", ".lwd-load.*/impact_1.restart", 0.3),
    ("inside the pulse of a continuation deck", ".lwd-load.*/impact_3.restart", 0.3),
    ("between two continuation decks", ".lwd-load.*/impact_4.restart", 0.0),
    ("after the last pulse's restart, before the stage completed", ".lwd-load.*/impact_5.restart", 0.0),
]


def chain_cmd(run) -> list[str]:
    args = [sys.executable, "-m", "granlab", "run", "lwd", "--run", str(run), "--config", str(TINY)]
    for s in SETS:
        args += ["--set", s]
    return args


@pytest.fixture(scope="module")
def killed_and_whole(tmp_path_factory):
    base = tmp_path_factory.mktemp("kills")
    whole = granlab_cli(*chain_cmd(base / "whole")[3:])
    assert whole.returncode == 0, whole.stderr
    run = base / "killed"
    for _, pattern, linger in KILL_POINTS:
        kill_after(chain_cmd(run), f"{run}/{pattern}", linger)
    last = granlab_cli(*chain_cmd(run)[3:])
    assert last.returncode == 0, last.stderr
    return run, base / "whole"


def summary(run) -> dict:
    return json.loads((run / "summary.json").read_text())


def test_each_kill_point_was_reached_and_the_chain_completed(killed_and_whole):
    run, _ = killed_and_whole
    status = granlab_cli("status", "--run", str(run))
    assert status.returncode == 0 and status.stdout.rstrip().endswith("complete")
    mans = {n: json.loads((run / n / "stage.json").read_text()) for n in ("lwd-drop", "lwd-compact", "lwd-load")}
    assert mans["lwd-drop"]["resumed_at_s"] > 0.0           # from its checkpoint
    assert mans["lwd-compact"]["resumed_after_phases"] >= 1  # after its first impact
    assert mans["lwd-load"]["resumed_after_phases"] == 5     # after its last pulse: no deck left
    assert mans["lwd-load"]["results"]["impacts"] == 5
    assert not list(run.glob(".lwd-*"))                     # no scratch left


def test_every_phase_ran_once_and_the_histories_continue(killed_and_whole):
    run, whole = killed_and_whole
    for name in ("lwd-drop", "lwd-compact", "lwd-plate", "lwd-load"):
        got = [e["phase"] for e in json.loads((run / name / "stage.json").read_text())["events"]]
        want = [e["phase"] for e in json.loads((whole / name / "stage.json").read_text())["events"]]
        assert got == want
        times = {}
        for label, where in (("killed", run), ("whole", whole)):
            times[label] = [float(x.split()[1]) for x in (where / name / "history.txt").read_text().splitlines()
                            if x.strip() and not x.startswith("#")]
        assert times["killed"] == sorted(times["killed"])
        repeated = {k: len(v) - len(set(v)) for k, v in times.items()}   # the deck's own setup rows
        assert repeated["killed"] == repeated["whole"]


# the same machine, the same decomposition: the resumed chain equals the uninterrupted one exactly
KILL_TOLERANCE = 0.0


def test_results_match_an_uninterrupted_run_within_the_restart_tolerance(killed_and_whole):
    run, whole = killed_and_whole
    a, b = summary(run), summary(whole)
    for key in ("fill_height_after_drop_m", "fill_height_m", "delta_um"):
        assert a[key] == pytest.approx(b[key], rel=KILL_TOLERANCE)
    assert a["solid_fraction"] == pytest.approx(b["solid_fraction"], rel=KILL_TOLERANCE)
    assert a["peak_deflections_um"] == pytest.approx(b["peak_deflections_um"], rel=KILL_TOLERANCE)


def probe_at_phase(deck: str, phase: int) -> str:
    """The deck up to the start of phase ``phase``, then two steps with every particle's position,
    velocity, force and spin dumped to the last bit."""
    lines = deck.splitlines()
    start = lines.index(f"variable        phase equal {phase}")
    probe = ["dump            probe all custom 1 probe.txt id x y z vx vy vz fx fy fz omegax omegay omegaz",
             "dump_modify     probe format float %.17g sort id", "run             20 post no"]
    return "\n".join(lines[:start] + probe) + "\n"


@pytest.mark.parametrize("ranks,phase", [(1, 2), (2, 3)])
def test_a_deck_resumed_after_a_phase_computes_the_forces_of_the_run_that_went_on(tiny_run, tmp_path, ranks, phase):
    """The resumed deck reads the phase's restart and sets up once before the next phase; the run
    that wrote the restart sets up there too (a setup is not idempotent to the last bit)."""
    import shutil
    from conftest import run_lmp
    from granlab.chain.model import DECK
    from granlab.chain.registry import STAGES
    from granlab.run.manifest import manifest, stage_scene
    from granlab.chain.deck import prepare
    run, cfg = tiny_run
    stage = STAGES["lwd-load"]
    scene, parent = stage_scene(stage, cfg, run), manifest(run / "lwd-plate")
    dumps = {}
    for name, resume in (("went on", 0), ("resumed", phase - 1)):
        work = tmp_path / "lwd-load" if resume == 0 else tmp_path / "resumed"
        work.mkdir()
        deck = prepare(stage, scene, parent, 0.0, manifest(run / "lwd-load"), resume=resume)[DECK]
        if resume:    # the restart the run that went on wrote at the end of the phase before
            shutil.copy(tmp_path / "lwd-load" / f"impact_{resume}.restart", work)
        else:
            shutil.copytree(run / "lwd-plate", tmp_path / "lwd-plate")
        run_lmp(work, probe_at_phase(deck, phase), ranks)
        dumps[name] = (work / "probe.txt").read_text()
    assert dumps["resumed"] == dumps["went on"]


@pytest.mark.parametrize("ranks", [1, 2])
def test_a_load_stage_run_again_and_killed_after_its_second_pulse_resumes_exactly(killed_and_whole, tmp_path, ranks):
    """A finished run, its load stage run again with another peak force, killed with kill -9 after
    the second pulse's restart and started again, ends where the uninterrupted run does."""
    import shutil
    _, whole = killed_and_whole
    runs = {}
    for name in ("uninterrupted", "killed"):
        runs[name] = tmp_path / name
        shutil.copytree(whole, runs[name])
    cmd = [*chain_cmd(runs["killed"]), "--np", str(ranks), "--set", "load.peak_force_n=300"]
    assert granlab_cli(*[*chain_cmd(runs["uninterrupted"]), "--np", str(ranks), "--set",
                         "load.peak_force_n=300"][3:]).returncode == 0
    kill_after(cmd, f"{runs['killed']}/.lwd-load.*/impact_2.restart", 0.0)
    assert granlab_cli(*cmd[3:]).returncode == 0
    a, b = summary(runs["killed"]), summary(runs["uninterrupted"])
    assert json.loads((runs["killed"] / "lwd-load" / "stage.json").read_text())["resumed_after_phases"] == 2
    assert a["peak_deflections_um"] == b["peak_deflections_um"] and a["delta_um"] == b["delta_um"]
