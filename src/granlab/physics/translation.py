"""Field targets and the translation between the model and the field (report Chapter 8).

Three kinds of relation, each a small frozen object so that the report's values and a user's
own calibration (physics/calibration.py) are the same type:
- FieldFit: the field target, a + b (GN - 3) + c (w - 5) (Siekmeier et al. 2009 fits, report
  eqs. 23 and 30);
- ModelFit: the DEM result, a + b / (tau^p mu^2) + c ln(1/tau), p = 0 for the LWD (eq. 24),
  p = 1 for the DCP (eq. 31);
- Scale: model to field, multiplied (eq. 25) or shifted (eq. 32);
- Maps: GN = g0 + g1 / mu^2 (eqs. 26, 33), w = w0 + w1 / tau + w2 ln(1/tau) (eqs. 28, 35).
Units: GN dimensionless, w gravimetric moisture in percent, tau = tau_DEM,eq in kPa, Delta in
um, DPI in mm/blow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from granlab.physics.analysis import e_lwd_mpa

LWD_PLATE_RADIUS_M, LWD_STRESS_MPA, SOIL_POISSON, LWD_D = 0.1, 0.2, 0.35, 0.79   # report eq. 6


@dataclass(frozen=True)
class FieldFit:
    """Field target a + b (GN - 3) + c (w - 5) (report eqs. 23, 30)."""
    a: float
    b: float
    c: float

    def __call__(self, gn: float, w: float) -> float:
        return self.a + self.b * (gn - 3.0) + self.c * (w - 5.0)


@dataclass(frozen=True)
class ModelFit:
    """DEM result a + b / (tau^p mu^2) + c ln(1/tau) (report eqs. 24 (p = 0), 31 (p = 1))."""
    a: float
    b: float
    c: float
    p: int
    r2: float = float("nan")    # coefficient of determination of a least-squares fit

    def __call__(self, mu: float, tau_kpa: float) -> float:
        return self.a + self.b / (tau_kpa**self.p * mu**2) + self.c * math.log(1.0 / tau_kpa)


@dataclass(frozen=True)
class Scale:
    """Model value to field value: 'multiply' (eq. 25, x 2.1) or 'add' (eq. 32, + 5 mm)."""
    kind: str
    value: float

    def __call__(self, model: float) -> float:
        return model * self.value if self.kind == "multiply" else model + self.value


@dataclass(frozen=True)
class Maps:
    """GN = g0 + g1 / mu^2 and w = w0 + w1 / tau + w2 ln(1/tau) (report eqs. 26, 28, 33, 35)."""
    g0: float
    g1: float
    w0: float
    w1: float
    w2: float

    def gn(self, mu: float) -> float:
        return self.g0 + self.g1 / mu**2

    def mu(self, gn: float) -> float:
        """Eqs. 27, 34."""
        if gn <= self.g0:
            raise ValueError(f"GN = {gn} is outside the map (GN > {self.g0:.4g})")
        return math.sqrt(self.g1 / (gn - self.g0))

    def w(self, tau_kpa: float) -> float:
        return self.w0 + self.w1 / tau_kpa + self.w2 * math.log(1.0 / tau_kpa)

    def tau(self, w: float) -> float:
        """Eq. 29 in closed form when w1 = 0; otherwise the map solved for tau (w falls with tau:
        bisection in ln tau)."""
        if self.w1 == 0.0:
            return math.exp((self.w0 - w) / self.w2)
        lo, hi = math.log(1e-3), math.log(1e7)
        if not self.w(math.exp(hi)) < w < self.w(math.exp(lo)):
            raise ValueError(f"w = {w} % is outside the map")
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.w(math.exp(mid)) > w else (lo, mid)
        return math.exp(0.5 * (lo + hi))


# the report's values (Chapter 8)
FIELD = {"lwd": FieldFit(122.0, 100.0, 46.3), "dcp": FieldFit(5.22, 4.34, 2.02)}          # eqs. 23, 30
MODEL = {"lwd": ModelFit(340.0, 3.25, 49.8, 0), "dcp": ModelFit(12.4, 10.6, 1.36, 1)}     # eqs. 24, 31
SCALE = {"lwd": Scale("multiply", 2.1), "dcp": Scale("add", 5.0)}                         # eqs. 25, 32
MAPS = {"lwd": Maps(2.67, 0.0683, 18.5, 0.0, 2.26), "dcp": Maps(3.61, 0.00977, 9.20, 131.0, 0.673)}
EQS = {"lwd": {"field": 23, "model": 24, "scale": 25, "mu": 27, "tau": 29},
       "dcp": {"field": 30, "model": 31, "scale": 32, "mu": 34, "tau": 35}}


def delta_expt_um(gn: float, w: float) -> float:
    return FIELD["lwd"](gn, w)


def dpi_expt_mm(gn: float, w: float) -> float:
    return FIELD["dcp"](gn, w)


def delta_dem_um(mu: float, tau_kpa: float) -> float:
    return MODEL["lwd"](mu, tau_kpa)


def dpi_dem_mm(mu: float, tau_kpa: float) -> float:
    return MODEL["dcp"](mu, tau_kpa)


def gn_from_mu(test: str, mu: float) -> float:
    return MAPS[test].gn(mu)


def mu_from_gn(test: str, gn: float) -> float:
    try:
        return MAPS[test].mu(gn)
    except ValueError as exc:
        raise ValueError(str(exc).replace("the map (", f"the {test.upper()} map (report eq. {EQS[test]['mu']}: ")) from None


def w_from_tau(test: str, tau_kpa: float) -> float:
    return MAPS[test].w(tau_kpa)


def tau_from_w(test: str, w: float) -> float:
    try:
        return MAPS[test].tau(w)
    except ValueError as exc:
        raise ValueError(f"{exc.args[0].replace('the map', f'the {test.upper()} map')} (report eq. {EQS[test]['tau']})") from None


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


def lwd_modulus_mpa(delta_um: float) -> float:
    """E_LWD of a field deflection under the 0.2 MPa, 0.1 m plate (report eq. 6)."""
    return e_lwd_mpa(delta_um, LWD_PLATE_RADIUS_M, LWD_STRESS_MPA, SOIL_POISSON, LWD_D)


def predict(test: str, gn: float, moisture_pct: float) -> Prediction:
    """Model parameters and the predicted and target field values for a material (report 8)."""
    mu, tau = mu_from_gn(test, gn), tau_from_w(test, moisture_pct)
    model = MODEL[test](mu, tau)
    field, target = SCALE[test](model), FIELD[test](gn, moisture_pct)
    e = (lwd_modulus_mpa(field), lwd_modulus_mpa(target)) if test == "lwd" else (None, None)
    return Prediction(test, gn, moisture_pct, mu, tau, model, field, target, *e)
