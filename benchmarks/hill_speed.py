"""Cost per step of pair granlab/hill against pair granular on a compacted bed.

Reads a stage's final restart (default: the paper LWD bed after compaction, 14662 Class 5
particles; one atom type per size class, as granlab's drops write them) and runs the same steps
with: pair granular (dry, bare LAMMPS), granlab/hill dry, and granlab/hill with each moisture
form (Model III suction, the PFC exponential example, a liquid bridge). Same walls, nve/sphere,
gravity, dt and skin (plus the moisture reach). With --moist-restart, the suction also runs on
the bed a moist chain compacts (the compaction at that suction): switched on over a dry bed
the suction pulls the bed together and the list is rebuilt far more often than on its own bed.
Each variant runs --repeat times, interleaved, and the fastest run counts. Prints total and
pair time per step (LAMMPS timer breakdown), their ratio to pair granular on the dry bed,
particle-steps per second, neighbours and contacts per atom and list builds per 1000 steps.

    python benchmarks/hill_speed.py --restart runs/paper/lwd-compact/final.restart --steps 2000
    python benchmarks/hill_speed.py --restart ... --baseline-plugin OLD/granlab.so   # before/after
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from granlab.engines import lammps
from granlab.config.chain import as_dict, load_config, with_overrides
from granlab.engines.decks import preamble
from granlab.engines.plugin import plugin_path
from granlab.chain.model import Scene, neighbour_skin, size_class

# every variant on LAMMPS's walls (fix wall/gran) but the last: the pair styles compared alike
WALLS = {"container": {"walls": "granular"}}
VARIANTS = {
    "granular (dry)": {"contact": {"pair_style": "granular"}},
    "hill dry": {"contact": {"pair_style": "hill"}},
    "hill dry, the report's walls": {"contact": {"pair_style": "hill"}, "container": {"walls": "hill"}},
    "hill suction 250 kPa": {"moisture": {"model": "hybrid", "tau_kpa": 250.0}},
    "hill suction 250 kPa, bridges contact": {"moisture": {"model": "hybrid", "tau_kpa": 250.0,
                                                           "bridges": "contact"}},
    "hill exponential (PFC 8 %)": {"moisture": {"model": "exponential", "fmax_n": 0.225111633,
                                                "scr_m": 0.001064675}},
    "hill bridge (PFC 8 % volume)": {"moisture": {"model": "liquid_bridge", "bridge_volume_m3": (2 * 0.001064675) ** 3}},
}


def typed_bed(restart: Path, nominal: tuple[float, ...], workdir: Path) -> Path:
    """The restart's particles as a data file with one atom type per size class (as granlab's
    drops now write them; older restarts have one type)."""
    # a restart from 2 ranks may carry per-type neighbour lists and comm mode multi; one from a
    # moist stage names granlab/hill, which does not restart itself (no forces needed here)
    bare_lammps(workdir, preamble() + f"read_restart {restart}\ncomm_modify mode single\npair_style zero 0.1\n"
                "pair_coeff * *\nwrite_data bed.data nocoeff\n")
    lines = (workdir / "bed.data").read_text().splitlines()
    out, section = [], ""
    for line in lines:
        parts = line.split()
        if line.strip().endswith("atom types"):
            line = f"{len(nominal)} atom types"
        elif parts and parts[0] in ("Atoms", "Velocities"):
            section = parts[0]
        elif section == "Atoms" and len(parts) >= 7:
            parts[1] = str(int(size_class(np.array([0.5 * float(parts[2])]), nominal)[0]))
            line = " ".join(parts)
        out.append(line)
    (workdir / "typed.data").write_text("\n".join(out) + "\n")
    return workdir / "typed.data"


def deck(scene: Scene, bed: Path, steps: int, plugin: Path | None = None) -> str:
    c = scene.common
    return preamble(str(plugin or plugin_path())) + f"""read_data {bed}
timestep {c.dt!r}
neighbor {c.skin!r} {c.neighbor_style}
comm_modify mode {c.comm_mode}
neigh_modify delay 0 every 1 check yes
pair_style {c.pair_style}
pair_coeff * * {c.pair_args}
fix container all {c.container_fix}
fix base all {c.base_fix}
fix integrate all nve/sphere
fix gravity all gravity {c.gravity!r} vector 0 0 -1
compute contacts all contact/atom
compute touching all reduce sum c_contacts
thermo_style custom step c_touching
thermo {steps}
run 200
run {steps}
"""


def timings(log: str) -> tuple[float, float, dict]:
    """Loop time, pair time (s), and of the last run in a LAMMPS log: neighbours and contacts per
    atom (at its end), list builds."""
    before, last = log.rsplit("Loop time of", 1)
    loop = float(last.split()[0])
    pair = float(re.search(r"^Pair\s*\|\s*([\d.eE+-]+)", last, re.M).group(1))
    atoms = int(re.search(r"with (\d+) atoms", last).group(1))
    touching = float(re.findall(r"^\s*\d+\s+([\d.eE+-]+)\s*$", before, re.M)[-1])
    return loop, pair, {"atoms": atoms,
                        "neighbours": float(re.search(r"Ave neighs/atom = ([\d.eE+-]+)", last).group(1)),
                        "contacts": touching / atoms,
                        "builds": int(re.search(r"Neighbor list builds = (\d+)", last).group(1))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--restart", type=Path, default=Path("runs/paper/lwd-compact/final.restart"))
    ap.add_argument("--moist-restart", type=Path, default=None,
                    help="the final restart of a compaction with the suction at 250 kPa (moisture on from the compaction)")
    ap.add_argument("--suction-bed", type=int, default=0, metavar="STEPS",
                    help="without --moist-restart: make 'its own bed' by switching the suction on over "
                         "--restart's bed for this many steps (30000 on the seated paper bed: 30 ms, the "
                         "kinetic energy from 33 J down to 6 mJ)")
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--test", default="lwd")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--neighbor", default=None, choices=["bin", "multi"], help="override the neighbour style")
    ap.add_argument("--only", nargs="*", default=None, metavar="WORD",
                    help="run only the variants whose name holds one of these words")
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs of each variant, interleaved; the fastest counts (a shared machine's noise)")
    ap.add_argument("--baseline-plugin", type=Path, action="append", default=[], metavar="SO",
                    help="another build of granlab's plugin (an earlier version's granlab.so): its "
                         "granlab/hill variants run too, interleaved, for before/after in one run "
                         "(repeat for several builds; each is named by its file name)")
    ap.add_argument("--skins", type=float, nargs="*", default=[], metavar="F",
                    help="the suction on its own bed also with the neighbour skin at F x the default "
                         "(20 %% of the smallest radius): rattlers in the suction's wells rebuild the list")
    a = ap.parse_args()
    base, _ = load_config(a.test, a.preset)
    keep = tempfile.TemporaryDirectory()
    bed = typed_bed(a.restart.resolve(), base.mixture.radii_m, Path(keep.name))
    variants = [(name, change, bed) for name, change in VARIANTS.items()]
    suction = VARIANTS["hill suction 250 kPa"]
    moist_restart = a.moist_restart.resolve() if a.moist_restart else None
    if not moist_restart and a.suction_bed:
        settle = Path(keep.name) / "settle"
        settle.mkdir()
        moist_restart = settle / "suction.restart"
        bare_lammps(settle, deck(variant_scene(base, a.test, suction, a.neighbor), bed, a.suction_bed)
                    + f"write_restart {moist_restart}\n")
    if moist_restart:
        own = Path(keep.name) / "moist"
        own.mkdir()
        own_bed = typed_bed(moist_restart, base.mixture.radii_m, own)
        variants.append(("hill suction 250 kPa, its own bed", suction, own_bed))
        skin = neighbour_skin(base)
        variants += [(f"hill suction 250 kPa, its own bed, skin x{f:g}",
                      {**suction, "numerics": {"neighbor_skin_m": f * skin}}, own_bed) for f in a.skins]
    decks = {}
    for name, change, bed_file in variants:
        if a.only and name != "granular (dry)" and not any(w in name for w in a.only):
            continue
        if a.neighbor == "multi" and change.get("moisture", {}).get("bridges") == "contact":
            print(f"{name}: skipped (held bridges need comm mode single, not the per-type ghosts of multi)")
            continue
        scene = variant_scene(base, a.test, change, a.neighbor)
        cfg = scene.cfg
        decks[name] = deck(scene, bed_file, a.steps)
        # (an earlier build may lack what a variant needs: that variant then runs on this one only)
        if scene.common.pair_style.startswith("granlab/hill") or cfg.container.walls == "hill":
            for other in a.baseline_plugin:
                decks[f"{name} [{other.stem}]"] = deck(scene, bed_file, a.steps, other.resolve())
    best: dict[str, tuple[float, float, dict]] = {}
    for _ in range(a.repeat):
        for name, text in list(decks.items()):
            try:
                loop, pair, counts = run_deck(text)
            except subprocess.CalledProcessError:
                print(f"{name}: this build cannot run it (left out)")
                del decks[name]
                continue
            fastest = best.get(name, (loop, pair, counts))
            best[name] = (min(fastest[0], loop), min(fastest[1], pair), counts)
    atoms = next(iter(best.values()))[2]["atoms"]
    print(f"{len(best)} variants, {a.steps} steps each, fastest of {a.repeat} runs; {atoms} particles, 1 rank")
    reference = best["granular (dry)"]
    for name, (loop, pair, counts) in best.items():
        print(f"{name:38s} {loop / a.steps * 1e3:7.3f} ms/step (x{loop / reference[0]:5.2f})  "
              f"pair {pair / a.steps * 1e3:7.3f} ms/step (x{pair / reference[1]:5.2f})  "
              f"{atoms * a.steps / loop:9.0f} particle-steps/s  neighbours/atom "
              f"{counts['neighbours']:5.1f}  contacts/atom {counts['contacts']:4.2f}  "
              f"builds/1000 steps {1000 * counts['builds'] / a.steps:5.1f}", flush=True)


def variant_scene(base, test: str, change: dict, neighbor: str | None, walls: bool = True) -> Scene:
    """The paper scene with a variant's sections changed (and LAMMPS's walls unless it says, or
    with walls=False the scene's own)."""
    data = as_dict(base)
    for section, keys in {**(WALLS if walls else {}), **change}.items():
        data[section] = dict(data[section], **keys)
    cfg, _ = with_overrides(test, data)
    scene = Scene(cfg, moist=True)
    if neighbor:
        scene.common = dataclasses.replace(scene.common, neighbor_style=neighbor,
                                           comm_mode="multi" if neighbor == "multi" else "single")
    return scene


def run_deck(text: str) -> tuple[float, float, dict]:
    with tempfile.TemporaryDirectory() as tmp:
        bare_lammps(Path(tmp), text)
        return timings((Path(tmp) / "log.lammps").read_text())


def bare_lammps(workdir: Path, deck: str) -> None:
    """The deck through the wheel's lmp binary, one rank, in its own process (log.lammps in workdir)."""
    (workdir / "in.lmp").write_text(deck)
    subprocess.run([str(lammps.lmp_binary()), "-in", "in.lmp", "-screen", "none", "-nocite"], cwd=workdir,
                   env=lammps.engine_env(), check=True)


if __name__ == "__main__":
    main()
