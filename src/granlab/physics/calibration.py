"""The report's calibration of the model against the field (report section 8.1, steps 1-5; 8.2).

A user's own sweep results (mu, tau, Delta or DPI per member) are fitted with the report's form
(eq. 24 for the LWD, eq. 31 for the DCP), the model is scaled to the field (eq. 25 / 32, the
factor from the overlap region of 8.1 unless given), and the iterative procedure of 8.1 turns the
two fits into the maps GN(mu) and w(tau) (eqs. 26, 28, 33, 35). With the report's own fits it
gives the report's maps back (tests/test_calibration.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granlab.physics.translation import FIELD, FieldFit, Maps, ModelFit, Scale

# report 8.1: the stiffest model member (largest tau and mu) stands for w 6 %, GN 3.3, the softest
# (smallest tau and mu) for w 10 %, GN 4.3
OVERLAP_FIELD = ((3.3, 6.0), (4.3, 10.0))
# report 8.1 step 1 and 2: the starting guess w 6 % with tau 250 kPa, and mu = 0.2
ANCHOR_W, ANCHOR_TAU_KPA, ANCHOR_MU = 6.0, 250.0, 0.2
FORM_POWER = {"lwd": 0, "dcp": 1}   # the 1/mu^2 term has 1/tau^p in it (eq. 24: p = 0, eq. 31: p = 1)
SCALE_KIND = {"lwd": "multiply", "dcp": "add"}


def _r2(y: np.ndarray, fit: np.ndarray) -> float:
    ss = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - float(np.sum((y - fit) ** 2)) / ss if ss > 0 else 1.0


def _check_samples(*cols: np.ndarray, need: int = 3) -> None:
    if len({len(c) for c in cols}) != 1:
        raise ValueError("calibration: the columns have different lengths")
    if len(cols[0]) < need:
        raise ValueError(f"calibration: {len(cols[0])} results given; the fit has 3 coefficients, give at least {need}")


def fit_model(test: str, mu, tau_kpa, value) -> ModelFit:
    """Least-squares fit of the report's form to sweep results (eq. 24 / 31)."""
    mu, tau, y = (np.asarray(v, dtype=float) for v in (mu, tau_kpa, value))
    _check_samples(mu, tau, y)
    if np.any(mu <= 0) or np.any(tau <= 0):
        raise ValueError("calibration: friction mu and suction tau must be > 0 in every member")
    p = FORM_POWER[test]
    basis = np.column_stack([np.ones_like(y), 1.0 / (tau**p * mu**2), np.log(1.0 / tau)])
    if np.linalg.matrix_rank(basis) < 3:
        raise ValueError("calibration: the sweep must vary both mu and tau (at least 2 values each)")
    (a, b, c), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return ModelFit(float(a), float(b), float(c), p, _r2(y, basis @ np.array([a, b, c])))


def fit_field(gn, w, value) -> FieldFit:
    """Least-squares fit of a + b (GN - 3) + c (w - 5) to field data (the form of eqs. 23, 30)."""
    gn, w, y = (np.asarray(v, dtype=float) for v in (gn, w, value))
    _check_samples(gn, w, y)
    (a, b, c), *_ = np.linalg.lstsq(np.column_stack([np.ones_like(y), gn - 3.0, w - 5.0]), y, rcond=None)
    return FieldFit(float(a), float(b), float(c))


def overlap_scale(test: str, model: ModelFit, field: FieldFit, mu, tau_kpa) -> Scale:
    """The model-to-field factor of report 8.1: the mean over the two ends of the overlap region
    (stiffest member <-> w 6 %, GN 3.3; softest <-> w 10 %, GN 4.3) of field/model (LWD, eq. 25)
    or field - model (DCP, eq. 32)."""
    mu, tau = np.asarray(mu, dtype=float), np.asarray(tau_kpa, dtype=float)
    ends = ((mu.max(), tau.max()), (mu.min(), tau.min()))
    pairs = [(model(m, t), field(g, w)) for (m, t), (g, w) in zip(ends, OVERLAP_FIELD)]
    kind = SCALE_KIND[test]
    value = np.mean([f / d if kind == "multiply" else f - d for d, f in pairs])
    return Scale(kind, float(value))


def _affine(scale: Scale) -> tuple[float, float]:
    """scale(x) = k x + s."""
    return (scale.value, 0.0) if scale.kind == "multiply" else (1.0, scale.value)


@dataclass(frozen=True)
class Calibration:
    test: str
    model: ModelFit
    field: FieldFit
    scale: Scale
    maps: Maps
    iterations: int
    anchor_w: float          # the converged w paired with ANCHOR_TAU_KPA


def iterate_maps(model: ModelFit, field: FieldFit, scale: Scale, w_start: float = ANCHOR_W,
                 tau_anchor: float = ANCHOR_TAU_KPA, mu_anchor: float = ANCHOR_MU, tol: float = 1e-6,
                 max_iter: int = 100) -> tuple[Maps, int, float]:
    """Report 8.1 steps 1-5: field(GN, w) = scale(model(mu, tau)) solved in turn for GN(mu) at the
    anchor (w, tau) and for w(tau) at (mu_anchor, GN(mu_anchor)), until w at the anchor suction
    stops changing."""
    k, s = _affine(scale)
    w_a = w_start
    for it in range(1, max_iter + 1):
        # step 1: GN = g0 + g1 / mu^2 at (w_a, tau_anchor)
        g1 = k * model.b / tau_anchor**model.p / field.b
        g0 = 3.0 + (k * (model.a + model.c * math.log(1.0 / tau_anchor)) + s - field.a
                    - field.c * (w_a - 5.0)) / field.b
        gn_star = g0 + g1 / mu_anchor**2                                   # step 2
        # step 3: w = w0 + w1 / tau + w2 ln(1/tau) at (mu_anchor, gn_star)
        inv = k * model.b / mu_anchor**2 / field.c
        w0 = 5.0 + (k * model.a + s - field.a - field.b * (gn_star - 3.0)) / field.c + (inv if model.p == 0 else 0.0)
        maps = Maps(g0, g1, w0, inv if model.p == 1 else 0.0, k * model.c / field.c)
        w_new = maps.w(tau_anchor)                                         # step 4
        if abs(w_new - w_a) < tol:
            return maps, it, w_new
        w_a = w_new                                                        # step 5
    raise ValueError(f"calibration: the procedure of report 8.1 did not converge in {max_iter} iterations")


def calibrate(test: str, mu, tau_kpa, value, field: FieldFit | None = None, scale: Scale | None = None) -> Calibration:
    """A user's sweep results -> the report's fitted form, the scale to the field and the maps.

    mu: particle friction of each member; tau_kpa: its tau_DEM,eq; value: its Delta_DEM (um) or
    DPI (mm/blow). field: the field target (default the report's eq. 23 / 30); scale: the
    model-to-field factor (default from the overlap region, overlap_scale)."""
    model = fit_model(test, mu, tau_kpa, value)
    field = field or FIELD[test]
    scale = scale or overlap_scale(test, model, field, mu, tau_kpa)
    maps, iterations, w = iterate_maps(model, field, scale)
    return Calibration(test, model, field, scale, maps, iterations, w)
