"""Time-step study of the DCP blows (DESIGN 5): the same prepared bed, loaded at dt,
dt/2, dt/4 ... for the whole blow (dt = the pulse's time step granlab chooses), and as granlab
runs it by default: dt while the force acts, the chain's time step after it.

Copies dcp-drop, dcp-compact and dcp-cone of a run directory (for example the demo:
`granlab run dcp --preset demo --run runs/dcp-demo`) and runs dcp-load once per time step.
Prints, per time step, the penetration of every blow, the DPI, the penetration at 2, 5 and 10 ms
into each blow (the part of a blow that is deterministic) and the wall time.

    python benchmarks/dcp_timestep.py --parent runs/dcp-demo --run /tmp/dt-study --factors 1 0.5
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import numpy as np

from granlab.engines import lammps
from granlab.outputs.tables import read_hdf5
from granlab.run.runs import resolve_config, stage

EARLY_MS = (2.0, 5.0, 10.0)


def early_penetrations(history, blows: int) -> list[list[float]]:
    """Penetration (mm) EARLY_MS into each blow, from the recorded history."""
    out = []
    for blow in range(1, blows + 1):
        h = history[history["phase"] == blow]
        t0, p0 = h["time_s"].iloc[0], h["penetration_mm"].iloc[0]
        out.append([float(np.interp(t0 + ms * 1e-3, h["time_s"], h["penetration_mm"]) - p0) for ms in EARLY_MS])
    return out


def member(parent: Path, work: Path, sets: tuple[str, ...], np_: int) -> tuple[dict, object]:
    """dcp-load on a copy of parent's prepared bed with ``sets``; an earlier call's result with
    the same settings is reused."""
    done, asked = work / "dcp-load" / "stage.json", work / "sets.json"
    if done.exists() and asked.exists() and json.loads(asked.read_text()) == list(sets):
        return json.loads(done.read_text()), resolve_config(work, "dcp", None, (), ())
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    for name in ("dcp-drop", "dcp-compact", "dcp-cone"):
        shutil.copytree(parent / name, work / name)
    shutil.copy(parent / "config.json", work / "config.json")
    cfg = resolve_config(work, "dcp", None, (), sets)
    man = stage(work, "dcp-load", cfg, lammps.Launch(np=np_), None).manifest
    asked.write_text(json.dumps(list(sets)))
    return man, cfg


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parent", type=Path, required=True, help="run directory with dcp-cone complete")
    ap.add_argument("--run", type=Path, required=True, help="work directory (one sub-directory per dt)")
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 0.5])
    ap.add_argument("--np", type=int, default=1)
    args = ap.parse_args()
    base = json.loads((args.parent / "dcp-cone" / "stage.json").read_text())
    cfg0 = resolve_config(args.parent, "dcp", None, (), ())
    from granlab.chain.dcp import pulse_timestep
    dt = pulse_timestep(cfg0).dt_s
    # the whole blow at dt x f, then the default: dt during the force, the chain's after it
    members = [(f"dt x {f:g}", f"dt-{f:g}", (f"blows.timestep_s={dt * f!r}", "blows.after_pulse_timestep='pulse'"))
               for f in args.factors] + [("after pulse at the chain's dt", "after-chain", ())]
    rows = []
    for label, sub, sets in members:
        man, cfg = member(args.parent, args.run / sub, sets, args.np)
        r = man["results"]
        early = early_penetrations(read_hdf5(args.run / sub / "history.h5")["dcp-load"], cfg.blows.blows)
        rows.append({"member": label, "dt_s": man["timestep_s"], "pulse_dt_s": man.get("pulse_timestep_s", man["timestep_s"]),
                     "penetrations_mm": r["penetrations_mm"], "dpi_mm": r["dpi_mm"], "early_mm": early,
                     "wall_s": man["wall_time_s"], "end_reasons": r["end_reasons"]})
    print(f"DCP blow time-step study on {args.parent} (initial penetration "
          f"{base['results']['initial_penetration_mm']:.2f} mm), chosen dt of the pulse = {dt:.4g} s")
    for r in rows:
        pens = " ".join(f"{p:7.3f}" for p in r["penetrations_mm"])
        print(f"{r['member']} ({r['pulse_dt_s']:.3g} s, after the pulse {r['dt_s']:.3g} s): blows {pens} mm, "
              f"DPI {r['dpi_mm']:.3f} mm, wall {r['wall_s']:.0f} s, ended by {','.join(r['end_reasons'])}")
        for blow, e in enumerate(r["early_mm"], start=1):
            print(f"    blow {blow}: " + ", ".join(f"{ms:g} ms {v:.4f} mm" for ms, v in zip(EARLY_MS, e)))
    ref = rows[0]
    for r in rows[1:]:
        d_dpi = r["dpi_mm"] / ref["dpi_mm"] - 1.0
        d_early = max(abs(a / b - 1.0) for ea, eb in zip(r["early_mm"], ref["early_mm"])
                      for a, b in zip(ea, eb) if abs(b) > 1e-3)
        print(f"{r['member']} against {ref['member']}: DPI {d_dpi:+.1%}; largest early-penetration difference "
              f"{d_early:.2%}")
    (args.run / "dt_study.json").write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
