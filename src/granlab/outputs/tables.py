"""Parse a stage directory into engine-neutral pandas tables; write CSV, HDF5 and summaries.

Parsers are pure functions of a directory. Column names carry units and are
the same for every engine (the reference kernel writes the same schema).
"""

from __future__ import annotations

import io
import json
import os
from pathlib import Path
from typing import TypedDict

import h5py
import numpy as np
import pandas as pd

from granlab.engines import formats
from granlab.errors import OutputError
from granlab.rundir import atomic_write_text

# history columns (engine-neutral name, unit in the name) and the LAMMPS quantity behind each;
# the deck's fix print is rendered from these lists, so the two cannot drift apart
HISTORY_BASE = [("phase", "${phase}"), ("time_s", "$(time:%.9g)"), ("mean_z_m", "$(v_mean_z:%.9g)"),
                ("mean_vz_m_s", "$(v_mean_vz:%.9g)"), ("max_z_m", "$(v_max_z:%.9g)"),
                ("solid_fraction", "$(v_solid_fraction:%.9g)"), ("surface_m", "$(c_surface:%.9g)"),
                ("load_n", "$(v_load:%.9g)"), ("load_work_j", "$(v_load_work:%.9g)"),
                ("kinetic_energy_j", "$(v_kinetic_energy:%.9g)"),
                ("potential_energy_j", "$(v_potential_energy:%.12g)"),
                ("max_overlap_fraction", "$(v_max_overlap_fraction:%.6g)")]
HISTORY_EXTRA = {
    "lwd": [("body_z_m", "$(v_body_z:%.9g)"), ("body_vz_m_s", "$(v_body_vz:%.9g)"),
            ("body_force_n", "$(v_body_force:%.9g)"), ("deflection_um", "$(v_deflection_um:%.9g)")],
    "dcp": [("surcharge_z_m", "$(v_surcharge_z:%.9g)"), ("surcharge_vz_m_s", "$(v_surcharge_vz:%.9g)"),
            ("cone_tip_z_m", "$(v_cone_z:%.9g)"), ("cone_vz_m_s", "$(v_cone_vz:%.9g)"),
            ("cone_force_n", "$(v_cone_force:%.9g)"), ("penetration_mm", "$(v_penetration_mm:%.9g)")],
}


def history_spec(test: str) -> list[tuple[str, str]]:
    return HISTORY_BASE + HISTORY_EXTRA[test]


def history_columns(test: str) -> list[str]:
    return [name for name, _ in history_spec(test)]


def history_title(test: str) -> str:
    return "# " + " ".join(history_columns(test))


def history_print(test: str) -> str:
    return " ".join(expr for _, expr in history_spec(test))


def parse_history(stage_dir: Path, test: str) -> pd.DataFrame:
    path = stage_dir / "history.txt"
    if not path.exists():
        raise OutputError(f"{stage_dir.name}: history.txt is missing")
    names = formats.history_header(path)
    if names != history_columns(test):
        raise OutputError(f"{stage_dir.name}: history.txt has the columns {' '.join(names)}, not those of a "
                          f"{test} stage; rerun the stage")
    df = formats.read_history(path)
    df["phase"] = df["phase"].astype(int)
    return df.drop_duplicates(subset="time_s", keep="last").reset_index(drop=True)


class Rates(TypedDict):
    """The settling window's rates at a phase's end (physics/settling.py)."""

    checks: int
    height_m_s: float
    velocity_m_s2: float
    body_m_s: float


class Event(TypedDict):
    """The end of one phase, as the deck writes it to events.jsonl (macros.lmp.j2, phase_end) and
    parse_events reads it: stage.json's ``events`` are these. SI units."""

    event: str                 # "phase_end"
    phase: int                 # its index in the stage's phase list
    tag: str                   # drop, impact3, plate, blow2, lid_off, settle, ...
    reason: str                # fixed | settled | cap (end_reason)
    t_start_s: float
    t_end_s: float
    body_z_start_m: float      # the newest body's height at the phase's start
    body_z_m: float            # ... and at its end
    zref_m: float              # the reference body's height (zref)
    solid_fraction: float      # below the newest body, or of the bed
    surface_m: float           # the bed's surface
    mean_z_m: float
    atoms: int                 # particles in the box
    rates: Rates | None        # the settling window's, where the phase judged one


EVENT_KEYS = tuple(Event.__annotations__)


def complete_events(lines: list[str]) -> list[dict]:
    """The events up to the first line a kill cut short."""
    out = []
    for line in lines:
        try:
            out.append(json.loads(line))
        except ValueError:
            break
    return out


def parse_events(stage_dir: Path) -> list[Event]:
    """The stage's phase ends; one without a key of Event is refused (a deck of another version)."""
    path = stage_dir / "events.jsonl"
    if not path.exists():
        raise OutputError(f"{stage_dir.name}: events.jsonl is missing")
    events = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    for e in events:
        e["reason"] = end_reason(e)
        e.pop("fixed"), e.pop("settled")
        missing = [k for k in EVENT_KEYS if k not in e]
        if missing:
            raise OutputError(f"{stage_dir.name}: events.jsonl phase {e.get('phase')} lacks {', '.join(missing)}; "
                              "rerun the stage")
    return events


def end_reason(event: dict) -> str:
    """How a phase ended: 'fixed' (after its fixed time), 'settled' (at rest) or 'cap' (by its
    cap, not at rest); from a parsed event or a raw line of events.jsonl."""
    if "reason" in event:
        return event["reason"]
    return "fixed" if event.get("fixed") else ("settled" if event.get("settled") else "cap")


ENDED = {"fixed": "after its fixed time", "settled": "at rest", "cap": "by its cap (not at rest)"}


def simulated_s(events: list[dict]) -> float:
    """A stage's own simulated time: its phases' durations summed (LIGGGHTS counts each deck's
    time from 0, so the span from the first start to the last end would not do)."""
    return sum(e["t_end_s"] - e["t_start_s"] for e in events)


def phase_ends(events: list[dict]) -> str:
    """Each phase and how it ended, in one line (granlab status, the report)."""
    return ", ".join(f"{e['tag']} {ENDED[end_reason(e)]}" for e in events)


def write_history_csv(stage_dir: Path, df: pd.DataFrame) -> None:
    buf = io.StringIO()
    df.to_csv(buf, index=False)
    atomic_write_text(stage_dir / "history.csv", buf.getvalue())


def write_hdf5(path: Path, histories: dict[str, pd.DataFrame], attrs: dict) -> None:
    """One HDF5 file with a group per stage (a dataset per column) and the run's metadata."""
    tmp = path.with_name(f".{path.name}.tmp")
    with h5py.File(tmp, "w") as h5:  # written beside the target, then renamed (atomic)
        for key, value in attrs.items():
            h5.attrs[key] = value if isinstance(value, (int, float, str)) else json.dumps(value, default=float)
        for stage, df in histories.items():
            grp = h5.create_group(stage)
            for col in df.columns:
                grp.create_dataset(col, data=np.asarray(df[col]), compression="gzip")
    os.replace(tmp, path)


def read_hdf5(path: Path) -> dict[str, pd.DataFrame]:
    with h5py.File(path, "r") as h5:
        return {name: pd.DataFrame({c: grp[c][()] for c in grp}) for name, grp in h5.items()}


# the headline results of a chain's summary.json: label, key (or path of keys), scale, unit
RESULTS = {
    "lwd": (("fill height after compaction", "fill_height_m", 1e3, "mm"),
            ("solid fraction after the last lid drop", ("solid_fraction", "after_compaction"), 1.0, ""),
            ("solid fraction after the bed settled", ("solid_fraction", "after_settling"), 1.0, ""),
            ("peak deflections", "peak_deflections_um", 1.0, "um"),
            ("Delta (averaged peaks)", "delta_um", 1.0, "um"), ("E_LWD", "e_lwd_mpa", 1.0, "MPa")),
    "dcp": (("fill height after compaction", "fill_height_m", 1e3, "mm"),
            ("solid fraction after the last drop", ("solid_fraction", "after_compaction"), 1.0, ""),
            ("solid fraction after the bed settled", ("solid_fraction", "after_settling"), 1.0, ""),
            ("initial penetration", "initial_penetration_mm", 1.0, "mm"),
            ("penetration per blow", "penetrations_mm", 1.0, "mm"), ("DPI", "dpi_mm", 1.0, "mm/blow")),
}
AT_REST = {None: "unknown", True: "yes", False: "no: a phase ended by its cap (granlab status)"}


def headline(summary: dict) -> list[tuple[str, str, str]]:
    """(label, value to 4 significant figures, unit) of each headline result the summary holds, and
    whether every phase came to rest: the CLI's results table and the report's."""
    rows = []
    for label, key, scale, unit in RESULTS[summary["test"]]:
        value = summary
        for part in (key,) if isinstance(key, str) else key:
            value = value.get(part) if isinstance(value, dict) else None
        if value is None:
            continue
        shown = (", ".join(f"{v * scale:.4g}" for v in value) if isinstance(value, list)
                 else f"{value * scale:.4g}")
        spread = summary.get("replicas", {}).get("results", {}).get(key if isinstance(key, str) else ".".join(key))
        if spread:    # granlab run --replicas: the mean and s.d. over the replicas beside the run's own
            shown += f" (replicas: {spread['mean'] * scale:.4g} +- {spread['sd'] * scale:.2g}, n {spread['n']})"
        rows.append((label, shown, unit))
    rows.append(("every phase came to rest", AT_REST[summary.get("at_rest")], ""))
    return rows


def last_time(stage_dir: Path) -> float | None:
    """Simulated time of the last history row (a running stage's progress)."""
    path = stage_dir / "history.txt"
    if not path.exists():
        return None
    last = None
    with path.open() as fh:
        for line in fh:
            if not line.startswith("#") and line.strip():
                last = line
    try:
        return float(last.split()[1]) if last else None
    except (IndexError, ValueError):
        return None
