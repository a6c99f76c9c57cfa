"""Results from histories: peak deflections, Delta and E_LWD (report 4.2.4, eq. 6)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd


def peak_deflections_um(history: pd.DataFrame, phases: list[int]) -> list[float]:
    """Per impact phase, the largest plate deflection below its position at the start of that
    phase, at any time in it (pulse and settling after it)."""
    out = []
    for p in phases:
        d = history.loc[history["phase"] == p, "deflection_um"]
        out.append(float(d.max()) if len(d) else math.nan)
    return out


def pulse_peak_deflections_um(history: pd.DataFrame, phases: list[int]) -> list[float]:
    """Per impact, the largest plate deflection while its load acts (report eq. 6: "the peak
    deflection during loading"; Fig. 12: 20 ms up, 20 ms down): from the impact's start to the
    first sample after its load has gone, on the phase's own samples (LIGGGHTS starts each
    deck's clock at zero). What the bed does under the resting plate afterwards (it can go on
    settling) is not part of the peak."""
    out = []
    for p in phases:
        rows = history[history["phase"] == p]
        loaded = np.flatnonzero(rows["load_n"].to_numpy() > 0.0)
        end = min(int(loaded[-1]) + 1, len(rows) - 1) if loaded.size else len(rows) - 1
        out.append(float(rows["deflection_um"].iloc[:end + 1].max()) if len(rows) else math.nan)
    return out


def delta_um(peaks: list[float], last: int) -> float:
    """Delta: mean peak deflection of the last ``last`` impacts (report 4.2.4)."""
    return float(np.mean(peaks[-last:]))


def steady(peaks: list[float], last: int, tolerance: float) -> bool:
    """The last ``last`` peaks each within ``tolerance`` of their mean: the plate is seated and the
    deflection no longer changes from one impact to the next (report 4.2 step 2(b), 4.2.4)."""
    if len(peaks) < last:
        return False
    tail = np.asarray(peaks[-last:], dtype=float)
    mean = tail.mean()
    return bool(np.all(np.abs(tail - mean) <= tolerance * mean))


def compacted(solid_fractions: list[float], tolerance: float) -> bool:
    """The last impact raised the solid fraction below the disc by less than ``tolerance``: the
    bed is compacted (report 4.2.2 "at least four impacts ... sufficiently compacted"; DESIGN 3:
    until the solid fraction grows < 0.001 per impact)."""
    return len(solid_fractions) >= 2 and solid_fractions[-1] - solid_fractions[-2] < tolerance


def pulse_sets_um(events: list[dict]) -> list[float]:
    """Per impact, how far the plate ended its pulse and rest below where it began (um): the
    deflection that stays (report Fig. 86: the bed's restoration, or not, after each impact)."""
    return [(e["body_z_start_m"] - e["body_z_m"]) * 1e6 for e in events]


def seated(peaks: list[float], sets: list[float], last: int, fraction: float) -> bool:
    """Each of the last ``last`` impacts left the plate lower by at most ``fraction`` of its peak:
    the plate springs back from its peak rather than being pushed on into the bed."""
    if len(peaks) < last or len(sets) < last:
        return False
    return all(s <= fraction * p for p, s in zip(peaks[-last:], sets[-last:]))


def e_lwd_mpa(delta: float, plate_radius_m: float, stress_mpa: float, soil_poisson: float,
              rigidity: float) -> float:
    """E_LWD = 2 r sigma (1 - nu_s^2) 1e6 D / Delta, MPa with Delta in um (report eq. 6, Davich et al.)."""
    return 2.0 * plate_radius_m * stress_mpa * (1.0 - soil_poisson**2) * 1e6 * rigidity / delta


def check_finite(history: pd.DataFrame) -> str | None:
    """Name of the first column with NaN or inf, or None (DESIGN 5: instability is detected)."""
    for col in history.columns:
        if not np.all(np.isfinite(history[col].to_numpy(dtype=float))):
            return col
    return None


def per_phase(history: pd.DataFrame, phases: list[int], column: str, how: str) -> list[float]:
    """One reduction (max, min, mean) of a history column per phase."""
    return [float(getattr(history.loc[history["phase"] == p, column], how)()) for p in phases]


def penetrations_mm(events: list[dict]) -> list[float]:
    """Penetration per blow: cone-tip height at the start minus at the end of the blow (report 4.3.4)."""
    return [(e["body_z_start_m"] - e["body_z_m"]) * 1e3 for e in events]


def dpi_mm(penetrations: list[float]) -> float:
    """DPI: mean penetration per blow, mm/blow (report 4.3.4)."""
    return float(np.mean(penetrations))


def impulse_n_s(history: pd.DataFrame, phase: int) -> float:
    """Integral of the applied load over one blow (trapezoid rule on the recorded history)."""
    h = history.loc[history["phase"] == phase]
    return float(np.trapezoid(h["load_n"].to_numpy(), h["time_s"].to_numpy()))


def energy_excess_j(history: pd.DataFrame, phase: int, external_work: bool = True) -> float:
    """Largest growth of kinetic + gravitational energy in a phase beyond the work of the load
    (when the load comes from outside the system; a hammer's energy is inside it).

    Contacts only dissipate and store elastic energy, so KE + PE - W can rise above its start
    value by no more than the elastic energy stored at the start; a numerical instability makes
    it grow without bound (DESIGN 5: energy growth without input)."""
    h = history.loc[history["phase"] == phase]
    if h.empty:
        return math.nan
    e = (h["kinetic_energy_j"] + h["potential_energy_j"]
         - (h["load_work_j"] if external_work else 0.0)).to_numpy()
    return float(np.max(e - e[0]))


def phase_change(history: pd.DataFrame, phase: int, column: str) -> float:
    """Last minus first value of a column within a phase."""
    h = history.loc[history["phase"] == phase, column]
    return float(h.iloc[-1] - h.iloc[0]) if len(h) else math.nan
