"""`granlab bench`: speed against error on the demo chains. Members are whole chains
at the default time step and finer ones (fractions of it), at the demo particle count and a
larger one (the same cylinder, a taller bed), on 1 and 2 MPI ranks; the error of Delta (LWD) or
DPI (DCP) is taken against the finest time step at the same count and ranks. Bare LAMMPS (pair
granular, the fixed walls, nve/sphere, gravity; no bodies, no monitors) runs each member's drop
particles for the same number of steps as its drop stage, right after granlab's drop deck is run
again for the timing (both under the same machine load), as the baseline.
The members are a sweep (studies/sweep.py): resumable, one results table."""

from __future__ import annotations

import math
import shutil
import time
from pathlib import Path

import pandas as pd

from granlab.engines import lammps
from granlab.outputs import tables as outputs
from granlab.chain.registry import CHAINS, STAGES
from granlab.config.chain import load_config, merge, with_overrides
from granlab.run.progress import say
from granlab.rundir import atomic_write_text, read_json
from granlab.chain.model import chain_timestep
from granlab.chain.deck import prepare
from granlab.run.manifest import stage_scene
from granlab.studies.bare import bare_deck
from granlab.studies.sweep import OBSERVABLE, Member, SweepRun, SweepSpec, nested
from granlab.studies.crosscheck import runners as cc_run, scenes as cc_scenes
from granlab.chain.dcp import pulse_timestep
from granlab.figures import pyplot, save_png

DT_FACTORS = (1.0, 0.5, 0.25)



def bench_members(test: str, preset: str, files: tuple[Path, ...], dt_factors, counts) -> list[Member]:
    """One member per (count, dt factor): numerics.timestep_s (and for the DCP blows.timestep_s)
    set to the factor times the default the chain would choose."""
    _, base = load_config(test, preset, files)
    out = []
    for count in counts:
        cfg0, _ = with_overrides(test, merge(base, nested({"mixture.count": count})))
        # the chain's time step and the load stage's (the same key on the LWD)
        dt0 = {"numerics.timestep_s": chain_timestep(cfg0).dt_s} | dict([load_timestep_key(test, cfg0)])
        for f in dt_factors:
            dotted = {"mixture.count": count, **{k: f * v for k, v in dt0.items()}}
            cfg, _ = with_overrides(test, merge(base, nested(dotted)))
            out.append(Member(f"n{count}_dt{f:g}", {"count": count, "dt_factor": f}, cfg, nested(dotted)))
    return out


def drop_timings(member_dir: Path, test: str, cfg, launch: lammps.Launch) -> tuple[float, float, int]:
    """granlab's drop deck for the member (rendered afresh, run again) and bare LAMMPS on the
    same particles for the same steps, back to back, so both meet the same machine load:
    their wall times and the steps."""
    drop = CHAINS[test][0]
    scene = stage_scene(STAGES[drop], cfg)
    timed = member_dir / "timed-drop"
    shutil.rmtree(timed, ignore_errors=True)
    timed.mkdir()
    for name, text in prepare(STAGES[drop], scene, {}).items():
        atomic_write_text(timed / name, text)
    started = time.perf_counter()
    lammps.run_deck("timed drop", timed, "deck.lmp", launch)
    granlab_s = time.perf_counter() - started
    events = outputs.parse_events(timed)
    steps = round((events[-1]["t_end_s"] - events[0]["t_start_s"]) / scene.dt)
    bare = member_dir / "bare-drop"
    bare.mkdir(exist_ok=True)
    (bare / "particles.data").write_bytes((timed / "particles.data").read_bytes())
    atomic_write_text(bare / "deck.lmp", bare_deck(scene, "read_data particles.data", steps))
    started = time.perf_counter()
    lammps.run_deck("bare drop", bare, "deck.lmp", launch)
    return granlab_s, time.perf_counter() - started, steps


def bench(test: str, out: Path, preset: str = "demo", files: tuple[Path, ...] = (), dt_factors=DT_FACTORS,
          counts: tuple[int, ...] | None = None, ranks=(1, 2), jobs: int = 1, progress=say) -> pd.DataFrame:
    cfg0, _ = load_config(test, preset, files)
    counts = counts or (cfg0.mixture.count, 2 * cfg0.mixture.count)
    mems = bench_members(test, preset, files, dt_factors, counts)
    rows = []
    for np_ in ranks:
        spec = SweepSpec(test, preset, files, {}, {"count": counts, "dt_factor": tuple(dt_factors)},
                         out / f"bench-{test}.toml")
        where = out / f"np{np_}"
        table = SweepRun(spec, where, jobs=jobs, np=np_, progress=progress, given=mems).run()
        for m, row in zip(mems, table.to_dict("records")):
            mdir = where / "members" / m.name
            summary = read_json(mdir / "summary.json")
            stages = summary["stages"]
            drop = stages[CHAINS[test][0]]
            wall = sum(s["wall_time_s"] for s in stages.values())
            drop_s, bare_s, steps = drop_timings(mdir, test, m.cfg, lammps.Launch(np=np_))
            rows.append({"test": test, "ranks": np_, "count": m.values["count"], "dt_factor": m.values["dt_factor"],
                         "dt_s": drop["timestep_s"], "chain_wall_s": wall, OBSERVABLE[test]: row.get(OBSERVABLE[test]),
                         "drop_wall_s": drop_s, "drop_steps": steps, "bare_drop_wall_s": bare_s,
                         "drop_particle_steps_per_s": m.values["count"] * steps / drop_s,
                         "bare_particle_steps_per_s": m.values["count"] * steps / bare_s})
    table = pd.DataFrame(rows)
    col = OBSERVABLE[test]
    finest = table.loc[table.groupby(["ranks", "count"])["dt_factor"].idxmin()].set_index(["ranks", "count"])[col]
    table["error"] = [v / finest[(r, n)] - 1.0 if finest[(r, n)] else math.nan
                      for v, r, n in zip(table[col], table["ranks"], table["count"])]
    atomic_write_text(out / f"bench-{test}.csv", table.to_csv(index=False))
    plot(table, test, out / f"bench-{test}.png")
    return table


SAME_BED_SETTLE_S, SAME_BED_SEAT_S = 1.0, 0.2
PERTURBATION_M, PERTURBED = 1e-9, 2


def same_bed(test: str, out: Path, preset: str = "demo", files: tuple[Path, ...] = (), dt_factors=DT_FACTORS,
             settle_s: float = SAME_BED_SETTLE_S, seat_s: float = SAME_BED_SEAT_S) -> pd.DataFrame:
    """The time step's own error: the chain's body (LWD plate, DCP cone-rod, one pulse) loaded on
    one seated bed at each dt (LAMMPS). Whole chains at other time steps pack differently (the
    packing is chaotic), so their Delta/DPI differences mix that in; here the state is one."""
    cfg, base = load_config(test, preset, files)
    body = cc_scenes.LoadedBody.plate(cfg) if test == "lwd" else cc_scenes.LoadedBody.cone(cfg)
    data, z0, vz0 = cc_run.seated_start(cfg, out / "same-bed", settle_s, seat_s, body)
    key, dt0 = load_timestep_key(test, cfg)
    # at the default dt, the same state disturbed by 1e-9 m (round-off size): the chaos floor
    runs = [(f, 0) for f in dt_factors] + [(1.0, k) for k in range(1, PERTURBED + 1)]
    rows = []
    for f, k in runs:
        cfg_f, _ = with_overrides(test, merge(base, nested({key: f * dt0})))
        scene = cc_run.load_scene(cfg_f, body)
        sub = out / "same-bed" / (f"dt{f:g}" + (f"-perturbed{k}" if k else ""))
        sub.mkdir(parents=True, exist_ok=True)
        start = cc_run.perturbed_data(data, PERTURBATION_M, k) if k else data
        st = cc_run.loaded_lammps(cfg_f, sub, start, scene, body, z0, vz0)
        rows.append({"test": test, "dt_factor": f, "perturbed": k, "dt_s": scene.dt, "peak_sink_um": st.peak_sink_um,
                     "final_sink_um": st.final_sink_um, "wall_s": st.wall_s, "steps": scene.steps(body.seconds)})
    table = pd.DataFrame(rows)
    finest = table.loc[table[table["perturbed"] == 0]["dt_factor"].idxmin()]
    table["error"] = table["peak_sink_um"] / finest["peak_sink_um"] - 1.0
    atomic_write_text(out / f"same-bed-{test}.csv", table.to_csv(index=False))
    return table


def load_timestep_key(test: str, cfg) -> tuple[str, float]:
    """The key that sets the load stage's time step and its default value."""
    if test == "dcp":
        return "blows.timestep_s", pulse_timestep(cfg).dt_s
    return "numerics.timestep_s", chain_timestep(cfg).dt_s


def same_bed_text(table: pd.DataFrame, test: str) -> str:
    body = "plate peak deflection" if test == "lwd" else "cone-rod peak sink in one blow"
    lines = [f"the same seated bed, the {body} at each dt (LAMMPS):",
             f"{'dt x':>5} {'dt (s)':>10} {'start':>16} {'peak (um)':>10} {'error':>8} {'wall s':>7}"]
    for _, r in table.iterrows():
        start = f"perturbed {int(r['perturbed'])}" if r["perturbed"] else "seated"
        lines.append(f"{r['dt_factor']:>5g} {r['dt_s']:>10.3g} {start:>16} {r['peak_sink_um']:>10.4g} "
                     f"{r['error']:>+8.2%} {r['wall_s']:>7.1f}")
    floor = table.loc[table["dt_factor"] == 1.0, "peak_sink_um"]
    lines.append(f"chaos floor at the default dt (positions moved {PERTURBATION_M:g} m): "
                 f"{(floor.max() - floor.min()) / floor.mean():.2%} spread")
    return "\n".join(lines)


def plot(table: pd.DataFrame, test: str, path: Path) -> Path:
    """Error against wall time, one marker per member, the Pareto front drawn (PNG)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for (ranks, count), g in table.groupby(["ranks", "count"]):
        ax.scatter(g["chain_wall_s"], g["error"].abs() + 1e-6, label=f"{count} particles, {ranks} rank(s)")
        for _, r in g.iterrows():
            ax.annotate(f"dt x {r['dt_factor']:g}", (r["chain_wall_s"], abs(r["error"]) + 1e-6), fontsize=6)
    front = table.sort_values("chain_wall_s")
    best, pts = math.inf, []
    for _, r in front.iterrows():
        if abs(r["error"]) + 1e-6 < best:
            best = abs(r["error"]) + 1e-6
            pts.append((r["chain_wall_s"], best))
    ax.step(*zip(*pts), where="post", color="0.5", lw=0.8, label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("chain wall time (s)")
    ax.set_ylabel(f"|{OBSERVABLE[test]} / finest - 1|")
    ax.legend(fontsize=6)
    fig.tight_layout()
    return save_png(fig, path)


def text(table: pd.DataFrame, test: str) -> str:
    col = OBSERVABLE[test]
    head = (f"{'ranks':>5} {'count':>6} {'dt x':>5} {'dt (s)':>10} {'chain s':>8} {col:>10} {'error':>8} "
            f"{'drop p-steps/s':>15} {'bare p-steps/s':>15} {'overhead':>9}")
    lines = [head]
    for _, r in table.iterrows():
        lines.append(f"{r['ranks']:>5} {r['count']:>6} {r['dt_factor']:>5g} {r['dt_s']:>10.3g} {r['chain_wall_s']:>8.1f} "
                     f"{r[col]:>10.4g} {r['error']:>+8.2%} {r['drop_particle_steps_per_s']:>15.3g} "
                     f"{r['bare_particle_steps_per_s']:>15.3g} "
                     f"{r['drop_wall_s'] / r['bare_drop_wall_s'] - 1.0:>+9.1%}")
    return "\n".join(lines)
