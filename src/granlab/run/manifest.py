"""A stage's manifest (stage.json) and its inputs: what a complete stage was made with, the
checks that its parent is complete, unedited and made with these inputs, and the scene of a
stage in a run directory (the drop's atom types and bed, for Model I)."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import TypedDict


from granlab.config import migrations
from granlab.config.chain import ChainConfig, as_dict
from granlab.errors import StageOrderError
from granlab.engines import lammps
from granlab.rundir import atomic_write_text, diff_keys, read_json, sha256_file
from granlab.outputs.tables import Event
from granlab.chain.model import BED_DUMP, DECK, FINAL_RESTART, Scene, Stage, read_bed
from granlab.run.progress import say
from granlab.chain.registry import STAGES


# settings that change how a run is kept, not its results: not part of a stage's inputs
NOT_INPUTS = {"numerics": ("checkpoint_interval_s", "accept_small_scene")}


def stage_inputs(cfg: ChainConfig, stage: Stage) -> dict:
    full = as_dict(cfg)
    sections = [k for k in stage.sections if k != "moisture" or stage.moist(cfg)]
    if cfg.replica.stage == stage.name:     # a replica's disturbed stage (the ones before are the run's)
        sections.append("replica")
    inputs = {k: {key: v for key, v in full[k].items() if key not in NOT_INPUTS.get(k, ())} for k in sections}
    return migrations.without_added_keys(inputs)


def recorded_inputs(rec: dict) -> dict | None:
    """A manifest's inputs as this version states them (migrations.without_added_keys: a run made
    while such a key was stated stays valid)."""
    inputs = rec.get("inputs")
    return None if inputs is None else migrations.without_added_keys(inputs)


class StageManifest(TypedDict, total=False):
    """stage.json of a complete stage (run.runner writes it; a running stage's holds status
    "running", its pid, inputs and start): what it was made with and what it gave."""

    stage: str
    status: str                          # complete | running
    parent: str | None
    parent_final_restart_sha256: str | None
    inputs: dict                         # the configuration sections its result depends on
    final_restart_sha256: str
    granlab_version: str
    commit: str | None                   # granlab's git commit ('+changes': tracked code edited); None: not a checkout
    plugin_build: str | None             # the plugin's build key and library hash (LAMMPS)
    deck_sha256: str | None              # the stage's fresh deck and files (run.provenance.deck_sha256)
    lammps_version: str
    engine: str                          # the engine and its version
    seed: int
    timestep_s: float
    timestep_source: str
    rayleigh_time_s: float
    contact_time_s: float
    launch: str
    events: list[Event]
    contact_law: str
    container_walls: str
    wall_time_s: float
    extensions_s: list[float]
    resumed_after_phases: int
    resumed_at_s: float | None
    warnings: list[str]
    started_from: str | None             # RUN/STAGE this stage's chain was taken from (--from), if its parent was
    changed_from_parent: list[str]       # the inputs that differ from that parent's (what the variant changes)
    results: dict                        # the stage's key numbers (Stage.results)


def manifest(stage_dir: Path) -> StageManifest | None:
    """The stage's stage.json, a record made by an earlier granlab read as today's (migrations)."""
    path = stage_dir / "stage.json"
    return migrations.manifest_as_made(read_json(path)) if path.exists() else None


CONFIG_FILE = "config.json"     # a run directory's configuration (run.runs)


def started_from(rundir: Path) -> dict | None:
    """Where a run directory's chain starts when it was made with --from (run.runs.start_from):
    {"run": the other run, "stage": its last stage taken, "stages": every stage taken, "changes": the
    keys this run's configuration changes from that run's, "old -> new"}, else None.
    Those stages were made with the other run's configuration; the ones after them with this one's."""
    path = rundir / CONFIG_FILE
    return read_json(path).get("from") if path.exists() else None


def inherited(rundir: Path, name: str) -> bool:
    """Whether the stage was taken from another run (--from): complete as made, not with this
    run's inputs."""
    start = started_from(rundir)
    return bool(start) and name in start["stages"]


def complete_with(rundir: Path, cfg: ChainConfig, name: str) -> StageManifest | None:
    """The stage's manifest if it is complete with the inputs this configuration gives it (or was
    taken complete from another run: --from)."""
    man = manifest(rundir / name)
    if not man or man.get("status") != "complete":
        return None
    return man if inherited(rundir, name) or recorded_inputs(man) == stage_inputs(cfg, STAGES[name]) else None


def check_parent(rundir: Path, stage: Stage, cfg: ChainConfig) -> StageManifest:
    """The parent's manifest, after checking it is complete, unedited and made with these inputs
    (a parent taken from another run with --from: made with that run's)."""
    if stage.parent is None:
        return {}
    pdir = rundir / stage.parent
    man = manifest(pdir)
    how = f"run 'granlab stage {stage.parent} --run {rundir}' first"
    if man is None:
        raise StageOrderError(f"stage {stage.name} needs {stage.parent}, which is missing in {rundir}; {how}")
    if man.get("status") != "complete":
        raise StageOrderError(f"stage {stage.name} needs {stage.parent}, which is {man.get('status')} in "
                              f"{rundir}; {how}")
    expected = stage_inputs(cfg, STAGES[stage.parent])
    changed = [] if inherited(rundir, stage.parent) else diff_keys(recorded_inputs(man), expected)
    if changed:
        raise StageOrderError(f"stage {stage.name}: {stage.parent} in {rundir} was made with different "
                              f"parameters: {'; '.join(changed[:5])}; rerun {stage.parent} or use a new --run")
    restart = pdir / FINAL_RESTART
    if not restart.exists() or sha256_file(restart) != man["final_restart_sha256"]:
        raise StageOrderError(f"stage {stage.name}: {restart} is missing or was changed after "
                              f"{stage.parent} completed; rerun {stage.parent}")
    return man


def stage_scene(stage: Stage, cfg: ChainConfig, rundir: Path | None = None) -> Scene:
    """The scene of a stage: its own time step (blows), moisture after the dry drop (its decks
    are the same on any number of MPI ranks)."""
    drop_dir = rundir / f"{stage.test}-drop" if rundir is not None else None
    drop = manifest(drop_dir) if drop_dir is not None and stage.parent else None
    types = drop["results"]["atom_types"] if drop else 0
    return Scene(cfg, stage.timestep(cfg) if stage.timestep else None, moist=stage.moist(cfg), atom_types=types,
                 bed=(lambda: dropped_bed(drop_dir)) if drop_dir is not None else None)


def dropped_bed(drop_dir: Path) -> tuple:
    """The dropped bed's radii and positions (Model I's water per bridge). A drop made before
    granlab wrote bed.dump gets one from its final restart, written once beside it (a LAMMPS run
    of one rank, said on stderr)."""
    path = drop_dir / BED_DUMP
    restart = drop_dir / FINAL_RESTART
    if not path.exists() and restart.exists():
        say(f"{drop_dir.name}: writing {BED_DUMP} from {FINAL_RESTART} (a drop made before granlab wrote it)")
        with tempfile.TemporaryDirectory() as tmp:
            deck = (f"atom_style sphere\nread_restart {str(restart)!r}\nwrite_dump all custom {BED_DUMP} id radius "
                    f"x y z modify sort id\nprint \"{lammps.DONE_MARKER}\"\n")
            (Path(tmp) / DECK).write_text(deck)
            lammps.run_deck(drop_dir.name, Path(tmp), DECK, lammps.Launch())
            atomic_write_text(path, (Path(tmp) / BED_DUMP).read_text())
    return read_bed(path)
