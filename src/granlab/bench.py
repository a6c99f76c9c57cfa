"""`granlab bench` (issue 5): speed against error on the demo chains. Members are whole chains
at the default time step and finer ones (fractions of it), at the demo particle count and a
larger one (the same cylinder, a taller bed), on 1 and 2 MPI ranks; the error of Delta (LWD) or
DPI (DCP) is taken against the finest time step at the same count and ranks. Bare LAMMPS (pair
granular, the fixed walls, nve/sphere, gravity; no bodies, no monitors) runs each member's drop
particles for the same number of steps as its drop stage, in the same run, as the baseline.
The members are a sweep (sweep.py): resumable, one results table."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pandas as pd

from . import engine
from .chains import CHAINS, STAGES
from .config import load_config, merge, with_overrides
from .decks import preamble
from .progress import say
from .rundir import atomic_write_text, read_json
from .stages import Scene, chain_timestep, stage_scene
from .sweep import OBSERVABLE, Member, SweepRun, SweepSpec, nested

DT_FACTORS = (1.0, 0.5, 0.25)


def bare_deck(scene: Scene, read: str, steps: int, after: str = "", extra: str = "",
              plugin: str | None = None) -> str:
    """Bare LAMMPS on the stage's particles: pair granular (a moist scene: its own pair style,
    granlab/hill of the plugin at ``plugin``), fixed walls, gravity, nothing else (``extra``:
    commands before the run, e.g. a body of the plugin; ``after``: commands once the run is over)."""
    c = scene.common
    return preamble(plugin) + f"""{read}
timestep {c['dt']!r}
neighbor {c['skin']!r} bin
neigh_modify delay 0 every 1 check yes
pair_style {c['pair_style'] if scene.moisture else 'granular'}
pair_coeff * * {c['pair_args']}
fix container all wall/gran granular {c['wall_args']} zcylinder {c['container_radius']!r}
fix base all wall/gran granular {c['wall_args']} zplane 0.0 NULL
fix integrate all nve/sphere
fix gravity all gravity {c['gravity']!r} vector 0 0 -1
{extra}
thermo {steps}
run {steps}
{after}
print "{engine.DONE_MARKER}"
"""


def bench_members(test: str, preset: str, files: tuple[Path, ...], dt_factors, counts) -> list[Member]:
    """One member per (count, dt factor): numerics.timestep_s (and for the DCP blows.timestep_s)
    set to the factor times the default the chain would choose."""
    _, base = load_config(test, preset, files)
    out = []
    for count in counts:
        cfg0, _ = with_overrides(test, merge(base, nested({"mixture.count": count})))
        dt0 = {"numerics.timestep_s": chain_timestep(cfg0).dt_s}
        if test == "dcp":
            from .dcp import load_timestep
            dt0["blows.timestep_s"] = load_timestep(cfg0).dt_s
        for f in dt_factors:
            dotted = {"mixture.count": count, **{k: f * v for k, v in dt0.items()}}
            cfg, _ = with_overrides(test, merge(base, nested(dotted)))
            out.append(Member(f"n{count}_dt{f:g}", {"count": count, "dt_factor": f}, cfg, nested(dotted)))
    return out


def bare_baseline(member_dir: Path, test: str, cfg, launch: engine.Launch) -> tuple[float, int]:
    """Wall time of bare LAMMPS over the member's drop: the same particles, dt and steps."""
    drop = CHAINS[test][0]
    man = read_json(member_dir / drop / "stage.json")
    scene = stage_scene(STAGES[drop], cfg)
    steps = round((man["results"]["t_end_s"] - man["events"][0]["t_start_s"]) / scene.dt)
    bare = member_dir / "bare-drop"
    bare.mkdir(exist_ok=True)
    (bare / "particles.data").write_bytes((member_dir / drop / "particles.data").read_bytes())
    atomic_write_text(bare / "deck.lmp", bare_deck(scene, "read_data particles.data", steps))
    started = time.perf_counter()
    engine.run_deck("bare drop", bare, "deck.lmp", launch)
    return time.perf_counter() - started, steps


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
            bare_s, steps = bare_baseline(mdir, test, m.cfg, engine.Launch(np=np_))
            rows.append({"test": test, "ranks": np_, "count": m.values["count"], "dt_factor": m.values["dt_factor"],
                         "dt_s": drop["timestep_s"], "chain_wall_s": wall, OBSERVABLE[test]: row.get(OBSERVABLE[test]),
                         "drop_wall_s": drop["wall_time_s"], "drop_steps": steps, "bare_drop_wall_s": bare_s,
                         "drop_particle_steps_per_s": m.values["count"] * steps / drop["wall_time_s"],
                         "bare_particle_steps_per_s": m.values["count"] * steps / bare_s})
    table = pd.DataFrame(rows)
    col = OBSERVABLE[test]
    finest = table.loc[table.groupby(["ranks", "count"])["dt_factor"].idxmin()].set_index(["ranks", "count"])[col]
    table["error"] = [v / finest[(r, n)] - 1.0 if finest[(r, n)] else math.nan
                      for v, r, n in zip(table[col], table["ranks"], table["count"])]
    atomic_write_text(out / f"bench-{test}.csv", table.to_csv(index=False))
    plot(table, test, out / f"bench-{test}.png")
    return table


def plot(table: pd.DataFrame, test: str, path: Path) -> Path:
    """Error against wall time, one marker per member, the Pareto front drawn (PNG)."""
    from .plots import pyplot, save_png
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
