"""Field targets and the translation between the model and the field (report Chapter 8).

Field targets (Siekmeier et al. 2009 fits, report eqs. 23 and 30), the report's fits of its DEM
results (eqs. 24 and 31), their scale factors (eqs. 25 and 32) and the parameter maps that
emerged from the report's iterative calibration (eqs. 26-29 for the LWD, 33-35 for the DCP).
Units: GN dimensionless, w gravimetric moisture in percent, tau = tau_DEM,eq in kPa, Delta in
um, DPI in mm/blow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .analysis import e_lwd_mpa

LWD_PLATE_RADIUS_M, LWD_STRESS_MPA, SOIL_POISSON, LWD_D = 0.1, 0.2, 0.35, 0.79   # report eq. 6


def delta_expt_um(gn: float, w: float) -> float:
    """Target LWD deflection, report eq. 23."""
    return 122.0 + 100.0 * (gn - 3.0) + 46.3 * (w - 5.0)


def dpi_expt_mm(gn: float, w: float) -> float:
    """Target DPI, report eq. 30."""
    return 5.22 + 4.34 * (gn - 3.0) + 2.02 * (w - 5.0)


def delta_dem_um(mu: float, tau_kpa: float) -> float:
    """The report's fit of its LWD simulations, eq. 24."""
    return 340.0 + 3.25 / mu**2 + 49.8 * math.log(1.0 / tau_kpa)


def dpi_dem_mm(mu: float, tau_kpa: float) -> float:
    """The report's fit of its DCP simulations, eq. 31."""
    return 12.4 + (10.6 / tau_kpa) / mu**2 + 1.36 * math.log(1.0 / tau_kpa)


def delta_field_um(delta_dem: float) -> float:
    """Model deflection to field deflection, eq. 25: Delta_expt ~ 2.1 Delta_DEM."""
    return 2.1 * delta_dem


def dpi_field_mm(dpi_dem: float) -> float:
    """Model DPI to field DPI, eq. 32: DPI_expt ~ DPI_DEM + 5."""
    return dpi_dem + 5.0


def gn_from_mu(test: str, mu: float) -> float:
    """Eq. 26 (LWD) and eq. 33 (DCP)."""
    a, b = (2.67, 0.0683) if test == "lwd" else (3.61, 0.00977)
    return a + b / mu**2


def mu_from_gn(test: str, gn: float) -> float:
    """Eq. 27 (LWD), eq. 34 (DCP)."""
    a, b = (2.67, 0.0683) if test == "lwd" else (3.61, 0.00977)
    if gn <= a:
        raise ValueError(f"GN = {gn} is outside the {test.upper()} map (GN > {a}, report eq. "
                         f"{'26' if test == 'lwd' else '33'})")
    return math.sqrt(b / (gn - a))


def w_from_tau(test: str, tau_kpa: float) -> float:
    """Eq. 28 (LWD) and eq. 35 (DCP)."""
    if test == "lwd":
        return 18.5 + 2.26 * math.log(1.0 / tau_kpa)
    return 9.20 + 131.0 / tau_kpa + 0.673 * math.log(1.0 / tau_kpa)


def tau_from_w(test: str, w: float) -> float:
    """Eq. 29 (LWD); for the DCP eq. 35 solved for tau (w falls with tau: bisection in ln tau)."""
    if test == "lwd":
        return math.exp((18.5 - w) / 2.26)
    lo, hi = math.log(1e-3), math.log(1e7)
    if not w_from_tau(test, math.exp(hi)) < w < w_from_tau(test, math.exp(lo)):
        raise ValueError(f"w = {w} % is outside the DCP map (report eq. 35)")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if w_from_tau(test, math.exp(mid)) > w:
            lo = mid
        else:
            hi = mid
    return math.exp(0.5 * (lo + hi))


@dataclass(frozen=True)
class Prediction:
    test: str
    gn: float
    moisture_pct: float
    mu: float
    tau_kpa: float
    model: float          # Delta_DEM (um) or DPI_DEM (mm/blow) from the report's fit
    field: float          # translated to the field (eq. 25 / 32)
    target: float         # the field target (eq. 23 / 30)
    e_lwd_mpa: float | None = None
    e_lwd_target_mpa: float | None = None


def predict(test: str, gn: float, moisture_pct: float) -> Prediction:
    """Model parameters and the predicted and target field values for a material (report 8)."""
    mu, tau = mu_from_gn(test, gn), tau_from_w(test, moisture_pct)
    if test == "lwd":
        model = delta_dem_um(mu, tau)
        field, target = delta_field_um(model), delta_expt_um(gn, moisture_pct)
        e = [e_lwd_mpa(d, LWD_PLATE_RADIUS_M, LWD_STRESS_MPA, SOIL_POISSON, LWD_D) for d in (field, target)]
        return Prediction(test, gn, moisture_pct, mu, tau, model, field, target, e[0], e[1])
    model = dpi_dem_mm(mu, tau)
    return Prediction(test, gn, moisture_pct, mu, tau, model, dpi_field_mm(model), dpi_expt_mm(gn, moisture_pct))
