"""Time-step study of the DCP blows (DESIGN 5): the same prepared bed, loaded at dt,
dt/2, dt/4 ... (dt = the blow time step granlab chooses).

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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parent", type=Path, required=True, help="run directory with dcp-cone complete")
    ap.add_argument("--run", type=Path, required=True, help="work directory (one sub-directory per dt)")
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 0.5])
    ap.add_argument("--np", type=int, default=1)
    args = ap.parse_args()
    base = json.loads((args.parent / "dcp-cone" / "stage.json").read_text())
    cfg0 = resolve_config(args.parent, "dcp", None, (), ())
    from granlab.chain.dcp import load_timestep
    dt = load_timestep(cfg0).dt_s
    rows = []
    for f in args.factors:
        work = args.run / f"dt-{f:g}"
        done = work / "dcp-load" / "stage.json"
        if done.exists() and json.loads(done.read_text())["timestep_s"] == dt * f:
            man = json.loads(done.read_text())  # measured by an earlier call: reused
            cfg = resolve_config(work, "dcp", None, (), ())
        else:
            shutil.rmtree(work, ignore_errors=True)
            work.mkdir(parents=True)
            for name in ("dcp-drop", "dcp-compact", "dcp-cone"):
                shutil.copytree(args.parent / name, work / name)
            shutil.copy(args.parent / "config.json", work / "config.json")
            cfg = resolve_config(work, "dcp", None, (), (f"blows.timestep_s={dt * f!r}",))
            man = stage(work, "dcp-load", cfg, lammps.Launch(np=args.np), None).manifest
        r = man["results"]
        early = early_penetrations(read_hdf5(work / "history.h5")["dcp-load"], cfg.blows.blows)
        rows.append({"factor": f, "dt_s": dt * f, "penetrations_mm": r["penetrations_mm"], "dpi_mm": r["dpi_mm"],
                     "early_mm": early, "wall_s": man["wall_time_s"],
                     "end_reasons": r["end_reasons"]})
    print(f"DCP blow time-step study on {args.parent} (initial penetration "
          f"{base['results']['initial_penetration_mm']:.2f} mm), chosen dt = {dt:.4g} s")
    for r in rows:
        pens = " ".join(f"{p:7.3f}" for p in r["penetrations_mm"])
        print(f"dt x {r['factor']:<5g} ({r['dt_s']:.3g} s): blows {pens} mm, DPI {r['dpi_mm']:.3f} mm, "
              f"wall {r['wall_s']:.0f} s, ended by {','.join(r['end_reasons'])}")
        for blow, e in enumerate(r["early_mm"], start=1):
            print(f"    blow {blow}: " + ", ".join(f"{ms:g} ms {v:.4f} mm" for ms, v in zip(EARLY_MS, e)))
    ref = rows[0]
    for r in rows[1:]:
        d_dpi = r["dpi_mm"] / ref["dpi_mm"] - 1.0
        d_early = max(abs(a / b - 1.0) for ea, eb in zip(r["early_mm"], ref["early_mm"])
                      for a, b in zip(ea, eb) if abs(b) > 1e-3)
        print(f"dt x {r['factor']:g} against dt: DPI {d_dpi:+.1%}; largest early-penetration difference {d_early:.2%}")
    (args.run / "dt_study.json").write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
