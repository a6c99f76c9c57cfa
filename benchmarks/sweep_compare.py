"""Two sweeps of the same members side by side: each stage's simulated and wall time, and the
results (fill height, solid fraction, Delta and E_LWD or DPI) with their mean and s.d. over the
members and, member by member, whether the change exceeds the spread of its pairwise differences
(studies/floor.paired): a change is a result only where it does.

    python benchmarks/sweep_compare.py runs/lidskip-new runs/window-005
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from granlab.chain.registry import CHAINS
from granlab.studies.floor import Sample, paired

RESULTS = ("fill_height_m", "delta_um", "e_lwd_mpa", "dpi_mm", "initial_penetration_mm")


def members(sweep: Path) -> dict[str, Path]:
    """The sweep's complete members by name (members/NAME with a summary.json)."""
    return {d.name: d for d in sorted((sweep / "members").iterdir()) if (d / "summary.json").exists()}


def stage_times(member: Path, test: str) -> dict[str, tuple[float, float]]:
    """Each stage's own simulated time (its phases' durations) and wall time, s."""
    out = {}
    for name in CHAINS[test]:
        path = member / name / "stage.json"
        if path.exists():
            st = json.loads(path.read_text())
            simulated = sum(e["t_end_s"] - e["t_start_s"] for e in st["events"])
            out[name] = (simulated, st.get("wall_time_s") or 0.0)
    return out


def results(member: Path) -> dict[str, float]:
    s = json.loads((member / "summary.json").read_text())
    out = {k: float(s[k]) for k in RESULTS if isinstance(s.get(k), (int, float))}
    if isinstance(s.get("solid_fraction"), dict) and "after_compaction" in s["solid_fraction"]:
        out["solid_fraction_after_compaction"] = float(s["solid_fraction"]["after_compaction"])
    return out


def spread(values: list[float]) -> str:
    sd = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{statistics.mean(values):.4g} +- {sd:.2g}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    a = ap.parse_args()
    test = json.loads((a.before / "sweep.json").read_text())["test"]
    runs = {label: members(d) for label, d in (("before", a.before), ("after", a.after))}
    shared = [m for m in runs["before"] if m in runs["after"]]
    if not shared:
        raise SystemExit(f"no complete member in both {a.before} and {a.after}")
    print(f"{len(shared)} members in both ({', '.join(shared)}); before = {a.before}, after = {a.after}")
    for name in CHAINS[test]:
        rows = {label: [stage_times(runs[label][m], test).get(name, (0.0, 0.0)) for m in shared]
                for label in runs}
        print(f"{name:12s} simulated (s) {spread([r[0] for r in rows['before']])} -> "
              f"{spread([r[0] for r in rows['after']])}; wall (s) {sum(r[1] for r in rows['before']):.0f} -> "
              f"{sum(r[1] for r in rows['after']):.0f} over the members")
    found = {label: [results(runs[label][m]) for m in shared] for label in runs}
    for key in found["before"][0]:
        before = [r[key] for r in found["before"]]
        after = [r.get(key, float("nan")) for r in found["after"]]
        print(f"{key:32s} {' '.join(f'{v:.4g}' for v in before)} ({spread(before)}) -> "
              f"{' '.join(f'{v:.4g}' for v in after)} ({spread(after)}); pair by pair: "
              f"{paired(Sample(tuple(before)), Sample(tuple(after))).text().replace('floor', 'spread')}")


if __name__ == "__main__":
    main()
