"""The plate's peak deflection of one pulse on the same seated demo bed under each tangential
rule (docs/contact-law.md), beside the spread of 1e-9 m random disturbances of that bed.

The parent is an LWD run whose lwd-plate stage is complete with granlab/hill particles
(`granlab run lwd --run runs/demo-hill --set contact.pair_style=hill`): every variant loads
the same placed plate, its particles' and the plate's tangential histories as stored.

    python experiments/plate_per_rule.py --parent runs/demo-hill --run runs/plate-per-rule [--disturbed 3]
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
from pathlib import Path

from granlab.physics import analysis
from granlab.engines import lammps
from granlab.outputs import tables as outputs
from granlab.config.chain import TANGENTIAL_RULES, as_dict, with_overrides
from granlab.run.runs import resolve_config
from granlab.chain.model import DECK
from granlab.chain.registry import STAGES
from granlab.run.manifest import manifest, stage_scene
from granlab.chain.deck import prepare


def one_pulse(cfg, rule: str):
    data = as_dict(cfg)
    data["contact"] = dict(data["contact"], tangential_rule=rule)
    data["load"] = dict(data["load"], impacts=1, averaged_impacts=1, max_impacts=1)
    return with_overrides(cfg.test, data)[0]


def load(rundir: Path, name: str, cfg, disturbance_seed: int = 0) -> float:
    """Peak deflection (um) of the pulse on the parent's placed plate; with a seed, every particle
    first moved by up to 1e-9 m in each direction (uniform, its own seed per direction)."""
    s = STAGES["lwd-load"]
    work = rundir / name
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    for fname, text in prepare(s, stage_scene(s, cfg), manifest(rundir / s.parent)).items():
        if disturbance_seed and fname == DECK:
            line = next(ln for ln in text.splitlines() if ln.startswith("read_restart"))
            # (displace_atoms refuses a restart's per-atom state; set moves the atoms in place)
            moves = "".join(f"\nvariable        moved_{c} atom {c}+1.0e-9*(2*random(0,1,{disturbance_seed + k})-1)"
                            f"\nset             group all {c} v_moved_{c}" for k, c in enumerate("xyz"))
            text = text.replace(line, line + moves, 1)
        (work / fname).write_text(text)
    lammps.run_deck("lwd-load", work, DECK, lammps.Launch(np=1, in_process=False))
    return analysis.peak_deflections_um(outputs.parse_history(work, "lwd"), [1])[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parent", type=Path, required=True, help="an LWD run with lwd-plate complete (granlab/hill)")
    ap.add_argument("--run", type=Path, required=True)
    ap.add_argument("--disturbed", type=int, default=3, help="disturbed copies of the bed under the memo rule")
    ap.add_argument("--only-disturbed", action="store_true", help="skip the rules (run before)")
    a = ap.parse_args()
    cfg = resolve_config(a.parent, "lwd", None, (), ())
    a.run.mkdir(parents=True, exist_ok=True)
    shutil.copytree(a.parent / "lwd-plate", a.run / "lwd-plate", dirs_exist_ok=True)
    rows = {}
    for rule in TANGENTIAL_RULES if not a.only_disturbed else ():
        rows[rule] = load(a.run, f"load-{rule}", one_pulse(cfg, rule))
        print(f"  {rule:12s} peak deflection {rows[rule]:8.3f} um", flush=True)
    spread = [load(a.run, f"load-memo-disturbed{k}", one_pulse(cfg, "memo"), 1000 + k) for k in range(1, a.disturbed + 1)]
    if spread:
        print(f"  memo, {len(spread)} beds disturbed by 1e-9 m: {' '.join(f'{p:.3f}' for p in spread)} um "
              f"(range {max(spread) - min(spread):.3f} um, sd {statistics.pstdev(spread):.3f} um)")
    out = a.run / "plate_per_rule.json"
    kept = json.loads(out.read_text()) if out.exists() else {}    # --only-disturbed keeps the rules run before
    out.write_text(json.dumps({"rules": rows or kept.get("rules", {}), "disturbed_memo": spread}, indent=1))


if __name__ == "__main__":
    main()
