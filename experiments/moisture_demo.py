"""Moisture on the demo LWD scene: Model III trends (report Figs. 57/58) against the
seed-to-seed scatter (the dry law comparison is experiments/hill_vs_granular.py).

Each seed gets one dry drop, shared by its members (copied into each member's run directory,
so the chain skips it); with moisture.added=after_compaction the dry compaction is shared too.
Members run in parallel worker processes (--jobs). --set applies to every moist member;
--all-seeds runs every member on the three seeds (--seeds N: on N seeds, 20140601 onwards;
--only WORD: the members whose name holds WORD; --tau KPA: one more Model III member). Prints
one table: member, seed, surface height after plate placement, solid fraction, Delta, E_LWD,
wall time; then each member's mean and spread over its seeds, and the Fig. 57 / 58 differences
per seed against that spread.

    python experiments/moisture_demo.py --run /tmp/moisture-demo --jobs 2
    python experiments/moisture_demo.py --run /tmp/wetted --all-seeds --set moisture.added=after_compaction \
        --set moisture.bridges=contact
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

SEEDS = (20140601, 20140602, 20140603)


def suction_member(tau_kpa: float, friction: float) -> tuple[str, ...]:
    """Model III's --set overrides: suction tau and the friction that stands for fines."""
    return ("moisture.model=hybrid", f"moisture.tau_kpa={tau_kpa:g}", f"moisture.friction_fines={friction:g}")


TRENDS = (("Fig. 57, tau falls", "III mu 0.4 tau 250", "III mu 0.4 tau 27.5"),  # (what, from, to)
          ("Fig. 58, friction falls", "III mu 0.4 tau 250", "III mu 0.2 tau 250"))
MEMBERS = {  # name: (--set overrides, seeds it runs on)
    "dry granular": ((), SEEDS[:1]),
    "III mu 0.4 tau 250": (suction_member(250, 0.4), SEEDS),
    "III mu 0.4 tau 27.5": (suction_member(27.5, 0.4), SEEDS[:1]),
    "III mu 0.2 tau 250": (suction_member(250, 0.2), SEEDS[:1]),
}


def granlab(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "granlab", *args], check=True, capture_output=True, text=True)


def dry_stages(root: Path, seed: int, stages: tuple[str, ...]) -> Path:
    """The dry stages the members of a seed start from, run once."""
    base = root / f"drop-{seed}-auto"
    for stage in stages:
        if not (base / stage / "stage.json").exists():
            granlab("stage", stage, "--run", str(base), "--preset", "demo", "--set", f"numerics.seed={seed}")
    return base


def member(root: Path, name: str, sets: tuple[str, ...], seed: int, shared: tuple[str, ...]) -> dict:
    run = root / f"{name.replace(' ', '_')}-{seed}"
    run.mkdir(parents=True, exist_ok=True)
    for stage in shared:
        if not (run / stage).exists():
            shutil.copytree(dry_stages(root, seed, shared) / stage, run / stage)
    started = time.time()
    args = ["run", "lwd", "--run", str(run), "--preset", "demo", "--set", f"numerics.seed={seed}"]
    for s in sets:
        args += ["--set", s]
    granlab(*args)
    summary = json.loads((run / "summary.json").read_text())
    plate = json.loads((run / "lwd-plate" / "stage.json").read_text())["results"]
    return {"member": name, "seed": seed, "surface_m": plate["surface_m"], "solid_fraction": plate["solid_fraction"],
            "delta_um": summary["delta_um"], "e_lwd_mpa": summary["e_lwd_mpa"], "wall_s": time.time() - started}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, required=True, help="directory for the members' runs")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="for every moist member")
    ap.add_argument("--all-seeds", action="store_true", help="every member on the three seeds")
    ap.add_argument("--seeds", type=int, default=len(SEEDS), help="with --all-seeds: this many seeds")
    ap.add_argument("--only", action="append", default=[], metavar="WORD", help="members whose name holds WORD")
    ap.add_argument("--tau", action="append", default=[], type=float, metavar="KPA",
                    help="one more member: Model III, mu 0.4, at this tau (Fig. 57 has five)")
    a = ap.parse_args()
    seeds = tuple(SEEDS[0] + k for k in range(a.seeds))
    members = dict(MEMBERS, **{f"III mu 0.4 tau {t:g}": (suction_member(t, 0.4), SEEDS[:1]) for t in a.tau})
    members = {n: m for n, m in members.items() if not a.only or any(w in n for w in a.only)}
    a.run.mkdir(parents=True, exist_ok=True)
    shared = ("lwd-drop", "lwd-compact") if "moisture.added=after_compaction" in a.set else ("lwd-drop",)
    for seed in seeds:  # the shared dry stages first, then the members
        dry_stages(a.run, seed, shared)
    work = [(name, sets + (tuple(a.set) if sets else ()), seed, shared)
            for name, (sets, own) in members.items() for seed in (seeds if a.all_seeds else own)]
    with ThreadPoolExecutor(a.jobs) as pool:
        rows = list(pool.map(lambda w: member(a.run, *w), work))
    print(f"{'member':22s} {'seed':>9s} {'surface m':>10s} {'solid fr':>9s} {'Delta um':>9s} {'E_LWD MPa':>10s} "
          f"{'wall s':>7s}")
    for r in rows:
        print(f"{r['member']:22s} {r['seed']:9d} {r['surface_m']:10.5f} {r['solid_fraction']:9.4f} "
              f"{r['delta_um']:9.2f} {r['e_lwd_mpa']:10.1f} {r['wall_s']:7.0f}")
    for name in members:
        deltas = [r["delta_um"] for r in rows if r["member"] == name]
        spread = f", s.d. {statistics.stdev(deltas):.1f} um" if len(deltas) > 1 else ""
        print(f"{name:22s} Delta over {len(deltas)} seed(s): mean {statistics.mean(deltas):.1f} um, "
              f"range {min(deltas):.1f}-{max(deltas):.1f} um{spread}")
    for what, low, high in TRENDS:
        print_trend(rows, what, low, high)
    (a.run / "moisture_demo.json").write_text(json.dumps(rows, indent=1))


def print_trend(rows: list[dict], what: str, low: str, high: str) -> None:
    """Delta(high) - Delta(low) on each seed both ran, against each member's seed-to-seed s.d."""
    delta = {(r["member"], r["seed"]): r["delta_um"] for r in rows}
    seeds = sorted(s for m, s in delta if m == low and (high, s) in delta)
    if len(seeds) < 2:
        return
    diffs = [delta[high, s] - delta[low, s] for s in seeds]
    sds = [statistics.stdev(delta[m, s] for s in seeds) for m in (low, high)]
    beyond = "beyond" if statistics.mean(diffs) > max(sds) else "within"
    print(f"{what}: per seed {', '.join(f'{d:+.1f}' for d in diffs)} um; means {statistics.mean(diffs):+.1f} "
          f"apart, {beyond} the larger s.d. {max(sds):.1f} um")


if __name__ == "__main__":
    main()
