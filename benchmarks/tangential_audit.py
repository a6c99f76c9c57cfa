"""The energy audit and the tangential rules on the ten oblique scenes (scenes.audit_scenes):
per scene and engine, the audit residual at 200, 400 and 800 steps per contact and its order,
the least dissipation at a sliding step, v_t'/(mu v_n), and wall time per step.

    python benchmarks/tangential_audit.py [--engines granular,hill-memo,...] [--csv FILE]

(docs/contact-law.md quotes its output.)
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import tempfile
from pathlib import Path

from granlab.studies import scenes
from granlab.engines.liggghts import available

STEPS = (200, 400, 800)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engines", default=None, help="comma-separated (default: every engine, LIGGGHTS if installed)")
    ap.add_argument("--csv", type=Path, default=None)
    args = ap.parse_args()
    names = args.engines.split(",") if args.engines else scenes.engines(available())
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for scene in scenes.audit_scenes():
            print(f"{scene.name} (dt at 800 steps: {scene.contact_time / STEPS[-1]:.3g} s)")
            for name in names:
                runs = []
                for steps in STEPS:
                    s = dataclasses.replace(scene, steps_per_contact=steps)
                    t = scenes.run(s, name, Path(tmp))
                    runs.append((scenes.observables(s, t), t.wall_s / (len(t.x) - 1)))
                res = [o["audit residual / E0"] for o, _ in runs]
                order = [math.log2(abs(res[k] / res[k + 1])) for k in range(len(res) - 1)]
                last = runs[-1][0]
                row = dict(scene=scene.name, engine=name, **{f"residual_{s}": r for s, r in zip(STEPS, res)},
                           order_1=order[0], order_2=order[1], min_sliding=last["min sliding dissipation / E0 per s"],
                           vt_ratio=last["v_t'/(mu v_n)"], us_per_step=1e6 * runs[-1][1])
                rows.append(row)
                print(f"  {name:20s} residual {' '.join(f'{r:9.2e}' for r in res)}  order "
                      f"{' '.join(f'{p:5.2f}' for p in order)}  least sliding dissipation "
                      f"{row['min_sliding']:10.3g} E0/s  v_t'/(mu v_n) {row['vt_ratio']:9.5f}  "
                      f"{row['us_per_step']:7.1f} us/step")
    if args.csv:
        with args.csv.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main()
