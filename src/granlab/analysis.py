"""Results from histories: peak deflections, Delta and E_LWD (report 4.2.4, eq. 6)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd


def peak_deflections_um(history: pd.DataFrame, phases: list[int]) -> list[float]:
    """Per impact, the largest plate deflection below its position at the start of that impact."""
    out = []
    for p in phases:
        d = history.loc[history["phase"] == p, "deflection_um"]
        out.append(float(d.max()) if len(d) else math.nan)
    return out


def delta_um(peaks: list[float], last: int) -> float:
    """Delta: mean peak deflection of the last ``last`` impacts (report 4.2.4)."""
    return float(np.mean(peaks[-last:]))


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
