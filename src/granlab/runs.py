"""A run directory holds one chain: its configuration, the stage directories, summary.json and
history.h5. Later stage commands on the same directory reuse the recorded configuration."""

from __future__ import annotations

from pathlib import Path

from . import __version__, engine, outputs
from .config import LwdConfig, as_dict, load_lwd, with_overrides
from .errors import ConfigError
from .rundir import read_json, write_json
from .stages import CHAINS, STAGES, StageResult, manifest, run_stage, stage_inputs

CONFIG_FILE = "config.json"


def resolve_config(rundir: Path, preset: str | None, files: tuple[Path, ...], sets: tuple[str, ...]) -> LwdConfig:
    """The run's configuration: recorded in the run directory, or built from preset/files/sets.

    A directory that already has a configuration takes --config/--set on top of it; a different
    --preset than the recorded one is refused (use a new --run directory).
    """
    path = rundir / CONFIG_FILE
    if path.exists():
        rec = read_json(path)
        if preset is not None and preset != rec["preset"]:
            raise ConfigError(f"--preset {preset}: {rundir} was made with preset {rec['preset']}; "
                              "use a new --run directory")
        return with_overrides(rec["data"], files, sets)[0]
    return load_lwd(preset or "demo", files, sets)[0]


def record_config(rundir: Path, cfg: LwdConfig, preset: str | None) -> None:
    path = rundir / CONFIG_FILE
    prev = read_json(path)["preset"] if path.exists() else None
    write_json(path, {"preset": prev or preset or "demo", "data": as_dict(cfg)})


def stage(rundir: Path, name: str, cfg: LwdConfig, launch: engine.Launch, preset: str | None,
          extend_s: float = 0.0) -> StageResult:
    rundir.mkdir(parents=True, exist_ok=True)
    record_config(rundir, cfg, preset)
    result = run_stage(rundir, name, cfg, launch, extend_s)
    write_run_outputs(rundir, cfg)
    return result


def run_chain(rundir: Path, chain: str, cfg: LwdConfig, launch: engine.Launch, preset: str | None,
              progress=print) -> list[StageResult]:
    """Run every stage of a chain, skipping those already complete with the same inputs."""
    results = []
    for name in CHAINS[chain]:
        man = manifest(rundir / name)
        if man and man.get("status") == "complete" and man["inputs"] == stage_inputs(cfg, STAGES[name]):
            progress(f"{name}: complete, skipped")
            results.append(StageResult(name, rundir / name, man, skipped=True))
            continue
        progress(f"{name}: running ({launch.describe()})")
        res = stage(rundir, name, cfg, launch, preset)
        progress(f"{name}: done in {res.manifest['wall_time_s']:.1f} s, ended by "
                 f"{', '.join(sorted(set(res.manifest['results']['end_reasons'])))}")
        results.append(res)
    return results


def summary(rundir: Path, cfg: LwdConfig) -> dict:
    """summary.json: the run's key numbers so far (report Table 13 quantities)."""
    out: dict = {"granlab_version": __version__, "lammps_version": engine.lammps_version(),
                 "seed": cfg.numerics.seed, "stages": {}}
    mans = {n: manifest(rundir / n) for n in CHAINS["lwd"]}
    for name, man in mans.items():
        if man and man.get("status") == "complete":
            out["stages"][name] = {"wall_time_s": man["wall_time_s"], "timestep_s": man["timestep_s"],
                                   "end_reasons": man["results"]["end_reasons"]}
    res = {n: m["results"] for n, m in mans.items() if m and m.get("status") == "complete"}
    if "lwd-drop" in res:
        out["fill_height_after_drop_m"] = res["lwd-drop"]["surface_m"]
        out["solid_fraction_after_drop"] = res["lwd-drop"]["solid_fraction"]
    if "lwd-compact" in res:
        # report 4.2.2: fill height and solid fraction below the lid at the end of the last impact
        out["fill_height_m"] = res["lwd-compact"]["lid_z_per_impact_m"][-1]
        out["solid_fraction"] = {"after_compaction": res["lwd-compact"]["solid_fraction_per_impact"][-1]}
        out["surface_after_lid_removal_m"] = res["lwd-compact"]["surface_m"]
        out["solid_fraction_per_lid_impact"] = res["lwd-compact"]["solid_fraction_per_impact"]
    if "lwd-plate" in res:
        out.setdefault("solid_fraction", {})["after_plate"] = res["lwd-plate"]["solid_fraction"]
    if "lwd-load" in res:
        for k in ("peak_deflections_um", "delta_um", "e_lwd_mpa"):
            out[k] = res["lwd-load"][k]
        out["plate_stress_mpa"] = cfg.plate_stress_pa / 1e6
    return out


def write_run_outputs(rundir: Path, cfg: LwdConfig) -> None:
    write_json(rundir / "summary.json", summary(rundir, cfg))
    histories = {n: outputs.parse_history(rundir / n) for n in CHAINS["lwd"]
                 if (m := manifest(rundir / n)) and m.get("status") == "complete"}
    attrs = {"config": as_dict(cfg), "granlab_version": __version__, "lammps_version": engine.lammps_version(),
             "seed": cfg.numerics.seed}
    outputs.write_hdf5(rundir / "history.h5", histories, attrs)
